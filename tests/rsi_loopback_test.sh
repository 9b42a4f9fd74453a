#!/usr/bin/env bash
# The RSI endpoints over loopback: `twin serve` (the fake robot) and `twin drive`
# (the sensor client) give the same motion as `twin plan` in process, to the last
# digit, in lock-step; and the robot side meets each fault as a KR C4 does.
# Usage: rsi_loopback_test.sh TWIN CONFIG SECTION (one ctest test per section).
set -u
twin="$1"
config="$2"
section="$3"
dir="$(mktemp -d)"
trap 'rm -rf "$dir"' EXIT
source "$(dirname "$0")/support/check.sh"
field() {  # field FILE KEY: a top-level JSON value
  python3 -c "import json,sys; print(json.load(open(sys.argv[1]))[sys.argv[2]])" "$1" "$2"
}
port=$((20000 + $$ % 2000 * 16))  # 16 ports per run: sections run in parallel
bound() {  # bound PORT: waits (up to 20 s) until something listens on that UDP port of loopback
  local hex
  hex=$(printf ':%04X ' "$1")
  for _ in $(seq 200); do
    grep -q "0100007F$hex" /proc/net/udp && return 0
    sleep 0.1
  done
  echo "nothing listens on UDP port $1" >&2
  return 1
}
motion=(--joint A2 --pose conf1 --payload 76 --seed 3)

section_lockstep() {
"$twin" drive --config "$config" --listen "127.0.0.1:$port" "${motion[@]}" --bounds oracle --json > "$dir/drive.json" &
client=$!
bound "$port"
"$twin" serve --config "$config" --sensor "127.0.0.1:$port" "${motion[@]}" --lockstep --log "$dir/rob.log" \
  --json > "$dir/serve.json"
wait "$client"
"$twin" plan "${motion[@]}" --bounds oracle --json > "$dir/plan.json"
check "lock-step: no late packets" test "$(field "$dir/serve.json" late_packets)" = 0
check "lock-step: ended by the client's Stop" test "$(field "$dir/serve.json" ended_by)" = "client stop"
check "lock-step: the client reached the target" test "$(field "$dir/drive.json" reached)" = True
check "lock-step: the same final state as twin plan, to the last digit" python3 -c "
import json
a = json.load(open('$dir/serve.json'))['final_position']; b = json.load(open('$dir/plan.json'))['final_position']
assert a == b, (a, b)"

# #RELATIVE corrections (each adds to the previous): the same motion, no drift.
"$twin" drive --config "$config" --listen "127.0.0.1:$((port + 7))" "${motion[@]}" --bounds oracle --relative --json \
  > "$dir/drive_rel.json" &
client=$!
bound "$((port + 7))"
"$twin" serve --config "$config" --sensor "127.0.0.1:$((port + 7))" "${motion[@]}" --lockstep --relative \
  --json > "$dir/serve_rel.json"
wait "$client"
check "relative: the client reached the target" test "$(field "$dir/drive_rel.json" reached)" = True
check "relative: the final state of the absolute run, to 1e-5 deg" python3 -c "
import json
a = json.load(open('$dir/serve_rel.json'))['final_position']; b = json.load(open('$dir/serve.json'))['final_position']
assert all(abs(a[k] - b[k]) < 1e-5 for k in a), (a, b)"

# The robot's message log becomes a recording (and so does a pcap capture of it).
"$twin" import --log "$dir/rob.log" --payload 76 --pose conf1 --out "$dir/imported.csv" --json > "$dir/import.json"
check "import: one sample per <Rob>" test "$(field "$dir/import.json" samples)" -eq "$(grep -c ' rob> ' "$dir/rob.log")"
check "import: the moving axis found" test "$(field "$dir/import.json" joints)" = A2
"$twin" derive --in "$dir/imported.csv" --out "$dir/imported_profile.csv" > /dev/null
check "import: a recording the pipeline reads" test -s "$dir/imported_profile.csv"
python3 - "$dir/rob.log" "$dir/rob" "$port" << 'PY'
import struct, sys
log, out, port = sys.argv[1], sys.argv[2], int(sys.argv[3])
payloads = [l.split(" ", 2)[2].rstrip("\n").encode() for l in open(log) if " rob> " in l][:50]
frames = []
for k, p in enumerate(payloads):
    udp = struct.pack("!HHHH", 50000, port, 8 + len(p), 0) + p
    ip = struct.pack("!BBHHHBBH4s4s", 0x45, 0, 20 + len(udp), k, 0, 64, 17, 0, bytes([127, 0, 0, 1]), bytes([127, 0, 0, 1]))
    frames.append(b"\x00" * 12 + b"\x08\x00" + ip + udp)  # Ethernet
with open(out + ".pcap", "wb") as f:
    f.write(struct.pack("<IHHiIII", 0xa1b2c3d4, 2, 4, 0, 0, 65535, 1))
    for k, frame in enumerate(frames):
        f.write(struct.pack("<IIII", k, 4000 * k, len(frame), len(frame)) + frame)
def block(kind, body):  # pcapng: type, total length, body (padded to 4), total length
    body += b"\x00" * (-len(body) % 4)
    return struct.pack("<II", kind, 12 + len(body)) + body + struct.pack("<I", 12 + len(body))
with open(out + ".pcapng", "wb") as f:
    f.write(block(0x0A0D0D0A, struct.pack("<IHHq", 0x1A2B3C4D, 1, 0, -1)))  # section header
    f.write(block(1, struct.pack("<HHI", 1, 0, 65535)))                      # interface: Ethernet
    for k, frame in enumerate(frames):
        t = 4000 * k
        f.write(block(6, struct.pack("<IIIII", 0, t >> 32, t & 0xffffffff, len(frame), len(frame)) + frame))
PY
"$twin" import --pcap "$dir/rob.pcap" --port "$port" --payload 76 --out "$dir/captured.csv" --json > "$dir/pcap.json"
check "import: a pcap capture's <Rob> messages" test "$(field "$dir/pcap.json" samples)" -eq 50
"$twin" import --pcap "$dir/rob.pcapng" --port "$port" --payload 76 --out "$dir/captured_ng.csv" --json > "$dir/pcapng.json"
check "import: a pcapng capture's, the same recording" cmp "$dir/captured.csv" "$dir/captured_ng.csv"
"$twin" import --pcap "$dir/rob.log" --payload 76 --out "$dir/bad.csv" > /dev/null 2> "$dir/err"
check "import: a file that is not pcap is refused" test $? -ne 0
check "import: ... in one line naming it" bash -c "test \$(wc -l < '$dir/err') -eq 1 && grep -q rob.log '$dir/err'"
check "import: ... and nothing written" test ! -e "$dir/bad.csv"
}

section_timeout() {
# Nobody answers: after exactly --timeout late packets the robot stops (RSI timeout).
"$twin" serve --config "$config" --sensor "127.0.0.1:$((port + 1))" "${motion[@]}" --timeout 10 --json > "$dir/silent.json"
check "silent client: exactly Timeout late packets" test "$(field "$dir/silent.json" late_packets)" = 10
check "silent client: an RSI timeout" test "$(field "$dir/silent.json" ended_by)" = timeout
}

section_axiscorrmon() {
# A correction beyond AXISCORRMON ends RSI.
"$twin" drive --config "$config" --listen "127.0.0.1:$((port + 2))" "${motion[@]}" --bounds oracle --json \
  > "$dir/drive2.json" &
client=$!
bound "$((port + 2))"
"$twin" serve --config "$config" --sensor "127.0.0.1:$((port + 2))" "${motion[@]}" --lockstep --max-correction 5 \
  --json > "$dir/mon.json"
kill "$client" 2> /dev/null
wait "$client" 2> /dev/null
check "AXISCORRMON: RSI stopped" test "$(field "$dir/mon.json" ended_by)" = AXISCORRMON
}

section_limiter_violation() {
# A planner at 100 % of the limits against a monitor with 5 % jitter: a controlled stop.
"$twin" drive --config "$config" --listen "127.0.0.1:$((port + 3))" "${motion[@]}" --bounds oracle --margin 1 --json \
  > "$dir/drive3.json" &
client=$!
bound "$((port + 3))"
"$twin" serve --config "$config" --sensor "127.0.0.1:$((port + 3))" "${motion[@]}" --lockstep --jitter 0.05 --json \
  > "$dir/stop.json"
kill "$client" 2> /dev/null
wait "$client" 2> /dev/null
check "Limiter violation: a controlled stop" test "$(field "$dir/stop.json" ended_by)" = "controlled stop"
check "Limiter violation: the reason is reported" grep -q "the limit at" "$dir/stop.json"
}

section_restart() {
# A client that dies mid-motion: the robot holds its last correction (HOLDON), a
# halt at speed, and stops under control. RSI restarted where it stands, the
# client restarted with the same options plans from the robot's pose and finishes.
"$twin" drive --config "$config" --listen "127.0.0.1:$((port + 4))" "${motion[@]}" --bounds oracle --quit-after 200 \
  --json > "$dir/crash.json" &
client=$!
bound "$((port + 4))"
"$twin" serve --config "$config" --sensor "127.0.0.1:$((port + 4))" "${motion[@]}" --lockstep --json > "$dir/crashed.json"
wait "$client"
check "client crash: the robot stops under control" test "$(field "$dir/crashed.json" ended_by)" = "controlled stop"
check "client crash: ... and says the correction was held" grep -q "HOLDON held the last correction" "$dir/crashed.json"
stopped_at=$(python3 -c "import json; print(json.load(open('$dir/crashed.json'))['final_position']['A2'])")
check "client crash: the robot stands mid-motion" python3 -c "assert -135 < $stopped_at < -20, $stopped_at"
"$twin" drive --config "$config" --listen "127.0.0.1:$((port + 5))" "${motion[@]}" --bounds oracle --json \
  > "$dir/restarted.json" 2> "$dir/restarted.err" &
client=$!
bound "$((port + 5))"
"$twin" serve --config "$config" --sensor "127.0.0.1:$((port + 5))" "${motion[@]}" --start="$stopped_at" --lockstep \
  --json > "$dir/resumed.json"
wait "$client"
check "client restart: planned from the robot's pose" grep -q "robot's pose at RSI start" "$dir/restarted.err"
check "client restart: the motion finished" test "$(field "$dir/restarted.json" reached)" = True
check "client restart: no stop" test "$(field "$dir/resumed.json" stops)" = 0
check "client restart: at the target" python3 -c "
import json; q = json.load(open('$dir/resumed.json'))['final_position']; assert abs(q['A2'] + 20) < 1e-3, q"

# The same client against a robot standing in another pose: refused, in one line.
"$twin" drive --config "$config" --listen "127.0.0.1:$((port + 6))" "${motion[@]}" --bounds oracle --json \
  > /dev/null 2> "$dir/offpose.err" &
client=$!
bound "$((port + 6))"
"$twin" serve --config "$config" --sensor "127.0.0.1:$((port + 6))" --joint A2 --pose transp --payload 76 --timeout 3 \
  --json > /dev/null
wait "$client"
check "robot in another pose: the client refuses" test $? -ne 0
check "... in one line naming the pose" bash -c "test \$(wc -l < '$dir/offpose.err') -eq 1 && grep -q 'at RSI start, the pose conf1' '$dir/offpose.err'"
}

# A misbehaving client (python, on loopback): each reply is late in its own way,
# so the robot stops after exactly Timeout of them and never moves.
responder() {  # responder MODE PORT: answers every <Rob> badly until killed
  python3 - "$1" "$2" > /dev/null 2>&1 << 'PY' &
import re, socket, sys
mode, port = sys.argv[1], int(sys.argv[2])
s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM); s.bind(("127.0.0.1", port))
other = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
k = 0
while True:
    data, robot = s.recvfrom(65536)
    ipoc = int(re.search(rb"<IPOC>(\d+)</IPOC>", data).group(1))
    good = b'<Sen Type="TwinKR210"><AK A1="1.0"/><Stop>0</Stop><IPOC>%d</IPOC></Sen>' % ipoc
    k += 1
    if mode == "ramp":  # A1 slowly to 0.04 deg, within the Limiter's limits
        s.sendto(b'<Sen Type="TwinKR210"><AK A1="%.6f"/><Stop>0</Stop><IPOC>%d</IPOC></Sen>' % (min(k, 400) * 1e-4, ipoc), robot)
    if mode == "wrong-ipoc": s.sendto(good.replace(b"%d<" % ipoc, b"%d<" % (ipoc + 1)), robot)
    elif mode == "junk": s.sendto(b"<Sen Type=\"TwinKR210\"><AK A1=\"1.0\"", robot)
    elif mode == "oversized": s.sendto(b"<Sen>" + b" " * 9000 + b"</Sen>", robot)
    elif mode == "third": other.sendto(good, robot)
PY
  echo $!
}

section_bad_replies() {  # MODE: wrong-ipoc, junk, oversized or third
  local mode="$1" p=$((port + 10))
  local pid
  pid=$(responder "$mode" "$p")
  bound "$p"
  "$twin" serve --config "$config" --sensor "127.0.0.1:$p" "${motion[@]}" --timeout 10 --json > "$dir/$mode.json"
  kill "$pid" 2> /dev/null
  wait "$pid" 2> /dev/null
  check "$mode replies: exactly Timeout late packets" test "$(field "$dir/$mode.json" late_packets)" = 10
  check "$mode replies: an RSI timeout" test "$(field "$dir/$mode.json" ended_by)" = timeout
  # The bad replies carried A1 = +1 deg: it must never have been applied.
  check "$mode replies: the robot did not move" python3 -c "
import json; q = json.load(open('$dir/$mode.json'))['final_position']; assert abs(q['A1']) < 1e-3, q"
  if [ "$mode" = third ]; then
    check "third address: its datagrams ignored and counted" test "$(field "$dir/third.json" ignored_datagrams)" -ge 10
  fi
}

section_axiscorr() {
# A correction beyond AXISCORR: clamped, the robot stays at the limit.
pid=$(responder ramp "$((port + 10))")
bound "$((port + 10))"
"$twin" serve --config "$config" --sensor "127.0.0.1:$((port + 10))" "${motion[@]}" --lockstep --corr-limit 0.02 \
  --max-cycles 600 --json > "$dir/clamp.json"
kill "$pid" 2> /dev/null
wait "$pid" 2> /dev/null
check "AXISCORR: no stop" test "$(field "$dir/clamp.json" stops)" = 0
check "AXISCORR: A1 held at the clamp (0.02 deg), not at the asked 0.04" python3 -c "
import json; q = json.load(open('$dir/clamp.json'))['final_position']; assert abs(q['A1'] - 0.02) < 1e-3, q"
}

case "$section" in
  wrong-ipoc | junk | oversized | third) section_bad_replies "$section" ;;
  *)
    declare -F "section_${section//-/_}" > /dev/null || { echo "no section \"$section\"" >&2; exit 2; }
    "section_${section//-/_}" ;;
esac
echo "rsi loopback, $section: $passes passed, $failures failed"
test "$failures" -eq 0 && test "$passes" -gt 0
