#!/usr/bin/env bash
# The RSI endpoints over loopback: `twin serve` (the fake robot) and `twin drive`
# (the sensor client) give the same motion as `twin plan` in process, to the last
# digit, in lock-step; and the robot side meets each fault as a KR C4 does.
# Usage: rsi_loopback_test.sh TWIN CONFIG SECTION (one ctest test per section).
set -u
twin="$1"
config="$2"
section="$3"
flood="${4:-}"  # udp_flood, the test-only sender at a measured rate (rsi/tests)
dir="$(mktemp -d)"
trap 'rm -rf "$dir"' EXIT
source "$(dirname "$0")/support/check.sh"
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
motion=(--joint A2 --pose conf1 --payload 76)
# The robot side (serve, and plan as its reference) also takes the seed of its monitor's jitter.
seeded=("${motion[@]}" --seed 3)

section_lockstep() {
"$twin" drive --config "$config" --listen "127.0.0.1:$port" "${motion[@]}" --bounds oracle --json > "$dir/drive.json" &
client=$!
bound "$port"
"$twin" serve --config "$config" --sensor "127.0.0.1:$port" "${seeded[@]}" --lockstep --log "$dir/rob.log" \
  --json > "$dir/serve.json"
wait "$client"
"$twin" plan "${seeded[@]}" --bounds oracle --json > "$dir/plan.json"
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
"$twin" serve --config "$config" --sensor "127.0.0.1:$((port + 7))" "${seeded[@]}" --lockstep --relative \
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
"$twin" serve --config "$config" --sensor "127.0.0.1:$((port + 1))" "${seeded[@]}" --timeout 10 --json > "$dir/silent.json"
check "silent client: exactly Timeout late packets" test "$(field "$dir/silent.json" late_packets)" = 10
check "silent client: an RSI timeout" test "$(field "$dir/silent.json" ended_by)" = timeout
}

section_axiscorrmon() {
# A correction beyond AXISCORRMON ends RSI.
"$twin" drive --config "$config" --listen "127.0.0.1:$((port + 2))" "${motion[@]}" --bounds oracle --json \
  > "$dir/drive2.json" &
client=$!
bound "$((port + 2))"
"$twin" serve --config "$config" --sensor "127.0.0.1:$((port + 2))" "${seeded[@]}" --lockstep --max-correction 5 \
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
"$twin" serve --config "$config" --sensor "127.0.0.1:$((port + 3))" "${seeded[@]}" --lockstep --jitter 0.05 --json \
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
"$twin" serve --config "$config" --sensor "127.0.0.1:$((port + 4))" "${seeded[@]}" --lockstep --json > "$dir/crashed.json"
wait "$client"
check "client crash: the robot stops under control" test "$(field "$dir/crashed.json" ended_by)" = "controlled stop"
check "client crash: ... and says the correction was held" grep -q "HOLDON held the last correction" "$dir/crashed.json"
stopped_at=$(python3 -c "import json; print(json.load(open('$dir/crashed.json'))['final_position']['A2'])")
check "client crash: the robot stands mid-motion" python3 -c "assert -135 < $stopped_at < -20, $stopped_at"
"$twin" drive --config "$config" --listen "127.0.0.1:$((port + 5))" "${motion[@]}" --bounds oracle --json \
  > "$dir/restarted.json" 2> "$dir/restarted.err" &
client=$!
bound "$((port + 5))"
"$twin" serve --config "$config" --sensor "127.0.0.1:$((port + 5))" "${seeded[@]}" --start="$stopped_at" --lockstep \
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
"$twin" serve --config "$config" --sensor "127.0.0.1:$((port + 6))" --joint A2 --pose transp --payload 76 --timeout 30 \
  --json > /dev/null
wait "$client"
check "robot in another pose: the client refuses" test $? -ne 0
check "... in one line naming the pose" bash -c "test \$(wc -l < '$dir/offpose.err') -eq 1 && grep -q 'at RSI start, the pose conf1' '$dir/offpose.err'"
}

# A third sender floods the sensor client (python, on loopback): forged <Rob>s,
# valid XML with random poses and IPOCs, some standing in the motion's pose
# (conf1) with A2 anywhere, and junk, about RATE datagrams a second, until killed.
forger() {  # forger PORT RATE: prints its pid once it is sending
  rm -f "$dir/forger.ready"
  python3 - "$1" "$2" "$dir/forger.ready" > /dev/null 2>&1 << 'PY' &
import random, socket, sys, time
port, rate, ready = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3]
rng = random.Random(7)
s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
def rob(q):
    axes = " ".join('A%d="%.6f"' % (i + 1, q[i]) for i in range(6))
    return ('<Rob Type="KUKA"><RIst X="0" Y="0" Z="0" A="0" B="0" C="0"/><AIPos %s/><EIPos E1="%.6f"/>'
            '<Delay D="0"/><IPOC>%d</IPOC></Rob>' % (axes, q[6], rng.randrange(1 << 40))).encode()
conf1 = [0, -20, 48, -180, -35, 30, -4000]
junk = [b"<Rob><AIPos A1=", b"\x00\xff" * 40, b"", b"<Sen Type=\"TwinKR210\"><Stop>1</Stop><IPOC>5</IPOC></Sen>"]
t0, sent = time.monotonic(), 0
while True:
    time.sleep(0.0005)
    due = int((time.monotonic() - t0) * rate)
    for _ in range(due - sent):
        sent += 1
        k = rng.random()
        if k < 0.4: d = rob([rng.uniform(-180, 180) for _ in range(6)] + [rng.uniform(-4000, 0)])
        elif k < 0.8: d = rob(conf1[:1] + [rng.uniform(-135, -20)] + conf1[2:])
        else: d = rng.choice(junk)
        try: s.sendto(d, ("127.0.0.1", port))
        except OSError: pass
    if sent and ready: open(ready, "w").close(); ready = None
PY
  local pid=$!
  for _ in $(seq 400); do [ -e "$dir/forger.ready" ] && break; sleep 0.05; done
  echo $pid
}

# After a flooded run with drive locked onto serve at 127.0.0.1:ROBOT_PORT: the
# motion twin plan gives, to the last digit, and the forgeries counted.
check_as_planned() {  # check_as_planned LABEL ROBOT_PORT
check "$1: the client reached the target" test "$(field "$dir/drive.json" reached)" = True
check "$1: no late packet, no stop" bash -c "test $(field "$dir/serve.json" late_packets) = 0 && test $(field "$dir/serve.json" stops) = 0"
check "$1: the same final state as twin plan, to the last digit" python3 -c "
import json
a = json.load(open('$dir/serve.json'))['final_position']; b = json.load(open('$dir/plan.json'))['final_position']
c = json.load(open('$dir/drive.json'))['final_position']
assert a == b, (a, b)
assert all(abs(c[k] - b[k]) < 1e-5 for k in b), (c, b)  # the robot's own report (six decimals on the wire)"
check "$1: the forgeries counted and ignored" python3 -c "
import json; d = json.load(open('$dir/drive.json')); i = d['ignored']
assert d['robot'] == '127.0.0.1:$2', d['robot']
assert i['not_allowed'] + i['other_sender'] > 500 and d['ignored_datagrams'] == sum(i.values()), d"
}

section_flood() {
# drive locks onto its robot (serve's fixed address): forged <Rob>s and junk,
# flooding from before the robot starts, never step the plan. The motion is the
# one twin plan gives, to the last digit, and the forgeries are counted.
"$twin" plan "${seeded[@]}" --bounds oracle --json > "$dir/plan.json"
local p=$((port + 12)) robot_port=$((port + 13))
"$twin" drive --config "$config" --listen "127.0.0.1:$p" "${motion[@]}" --bounds oracle \
  --robot "127.0.0.1:$robot_port" --json > "$dir/drive.json" 2> "$dir/drive.err" &
client=$!
bound "$p"
pid=$(forger "$p" 5000)
sleep 0.5
"$twin" serve --config "$config" --sensor "127.0.0.1:$p" --bind "127.0.0.1:$robot_port" "${seeded[@]}" --lockstep \
  --json > "$dir/serve.json"
wait "$client"
kill "$pid" 2> /dev/null
wait "$pid" 2> /dev/null
check_as_planned flood "$robot_port"

# Without --robot, the first <Rob> in the motion's pose is the robot: forgeries
# in other poses and junk, from before the robot starts, are ignored.
p=$((port + 14))
"$twin" drive --config "$config" --listen "127.0.0.1:$p" "${motion[@]}" --bounds oracle --json > "$dir/drive2.json" &
client=$!
bound "$p"
rm -f "$dir/forger.ready"
pid=$(python3 - "$p" "$dir/forger.ready" << 'PY' > /dev/null 2>&1 & echo $!
import random, socket, sys, time
rng = random.Random(11); s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM); port = int(sys.argv[1])
open(sys.argv[2], "w").close()
while True:
    for _ in range(5):
        q = [rng.uniform(-180, 180) for _ in range(6)]
        d = ('<Rob Type="KUKA"><AIPos %s/><EIPos E1="%.3f"/><IPOC>%d</IPOC></Rob>' % (
            " ".join('A%d="%.6f"' % (i + 1, v) for i, v in enumerate(q)), rng.uniform(-4000, 0), rng.randrange(1 << 40)))
        s.sendto(d.encode() if rng.random() < 0.8 else b"<Rob>", ("127.0.0.1", port))
    time.sleep(0.001)
PY
)
for _ in $(seq 400); do [ -e "$dir/forger.ready" ] && break; sleep 0.05; done
sleep 0.5
"$twin" serve --config "$config" --sensor "127.0.0.1:$p" "${seeded[@]}" --lockstep --json > "$dir/serve2.json"
wait "$client"
kill "$pid" 2> /dev/null
wait "$pid" 2> /dev/null
check "flood, first in pose: reached" test "$(field "$dir/drive2.json" reached)" = True
check "flood, first in pose: the same final state as twin plan" python3 -c "
import json
a = json.load(open('$dir/serve2.json'))['final_position']; b = json.load(open('$dir/plan.json'))['final_position']
assert a == b, (a, b)"
check "flood, first in pose: forgeries counted" python3 -c "
import json; i = json.load(open('$dir/drive2.json'))['ignored']; print(i); assert i['not_in_pose'] > 100 and i['other_sender'] > 100, i"
}

# The kernel's count of UDP datagrams dropped from full receive buffers, machine
# wide (other processes' too): reported, not asserted on. Empty if unreadable.
rcvbuf_errors() {
  awk '/^Udp:/ { if (!n++) { for (i = 1; i <= NF; i++) if ($i == "RcvbufErrors") c = i } else if (c) print $c }' \
    /proc/net/snmp 2> /dev/null
}

section_flood20k() {
# Both endpoints flooded at 20,000 datagrams a second each (forged <Rob>s and
# <Sen>s, junk; udp_flood) from before either binds until the motion ends, in
# lock-step: the robot's own answer is never lost in a full receive buffer (a
# flood fills the kernel's default one in about 10 ms while serve loads its models).
test -x "$flood" || { echo "flood20k: needs udp_flood as the 4th argument" >&2; exit 2; }
"$twin" plan "${seeded[@]}" --bounds oracle --json > "$dir/plan.json"
local p=$((port + 12)) robot_port=$((port + 13)) before after t0
before=$(rcvbuf_errors)
"$flood" --to "127.0.0.1:$p" --to "127.0.0.1:$robot_port" --rate 20000 --seed 5 --seconds 120 \
  --ready "$dir/flood.ready" > "$dir/flood.json" &
local flooder=$!
for _ in $(seq 400); do [ -e "$dir/flood.ready" ] && break; sleep 0.05; done
t0=$(date +%s.%N)
"$twin" drive --config "$config" --listen "127.0.0.1:$p" "${motion[@]}" --bounds oracle \
  --robot "127.0.0.1:$robot_port" --json > "$dir/drive.json" &
client=$!
bound "$p"
sleep 0.5
"$twin" serve --config "$config" --sensor "127.0.0.1:$p" --bind "127.0.0.1:$robot_port" "${seeded[@]}" --lockstep \
  --json > "$dir/serve.json"
wait "$client"
kill -TERM "$flooder"
wait "$flooder"
after=$(rcvbuf_errors)
python3 -c "
import json; f = json.load(open('$dir/flood.json')); s = json.load(open('$dir/serve.json')); d = json.load(open('$dir/drive.json'))
print('flood20k: %.1f s from drive start to its end; flood %s; serve %d cycles, %d ignored, buffer %d B; drive %d ignored, buffer %d B'
      % ($(date +%s.%N) - $t0, ', '.join('%d/s to %s' % (t['rate'], t['to']) for t in f['targets']), s['cycles'],
         s['ignored_datagrams'], s['receive_buffer_bytes'], d['ignored_datagrams'], d['receive_buffer_bytes']))"
[ -n "$before" ] && [ -n "$after" ] && echo "flood20k: Udp RcvbufErrors grew by $((after - before)) (machine wide)"
check "flood20k: the flood held at least 15,000 datagrams a second to each endpoint" python3 -c "
import json; t = json.load(open('$dir/flood.json'))['targets']; assert len(t) == 2 and all(x['rate'] >= 15000 for x in t), t"
check_as_planned flood20k "$robot_port"
# serve counts only what it reads: in lock-step it reads until the reply, and what
# is still queued when the run ends is never counted (1,589 to 11,262 seen).
check "flood20k: serve counted the flood it ignored" python3 -c "
import json; s = json.load(open('$dir/serve.json')); assert s['ignored_datagrams'] > 200, s['ignored_datagrams']"
}

section_dead_robot() {
# The robot dies mid-motion (kill -9) while junk keeps arriving: the client
# reports a stop within its silence timeout, with the robot's last pose.
# The forger sends <Rob>s in the motion's pose too: --robot names the robot.
local p=$((port + 15)) robot_port=$((port + 9))
"$twin" drive --config "$config" --listen "127.0.0.1:$p" "${motion[@]}" --bounds oracle --silence 1 \
  --robot "127.0.0.1:$robot_port" --json > "$dir/dead.json" &
client=$!
bound "$p"
pid=$(forger "$p" 1000)
"$twin" serve --config "$config" --sensor "127.0.0.1:$p" --bind "127.0.0.1:$robot_port" "${seeded[@]}" --json \
  > /dev/null &
robot=$!
sleep 1.5
kill -9 "$robot"
killed=$(date +%s.%N)
wait "$client"
ended=$(date +%s.%N)
kill "$pid" 2> /dev/null
wait "$pid" 2> /dev/null
wait "$robot" 2> /dev/null
check "dead robot: not reached" test "$(field "$dir/dead.json" reached)" = False
check "dead robot: a stop reported" test "$(field "$dir/dead.json" stops)" = 1
check "dead robot: within the 1 s silence timeout (+1 s), not kept waiting by junk" \
  python3 -c "assert $ended - $killed < 2.0, $ended - $killed"
check "dead robot: the final position is the robot's, mid-motion" python3 -c "
import json; q = json.load(open('$dir/dead.json'))['final_position']; assert -135 < q['A2'] < -20, q"

# A robot that goes on reporting but never moves (python, in lock-step): the
# client ends with Stop and reports the halt with the robot's pose.
p=$((port + 11))
"$twin" drive --config "$config" --listen "127.0.0.1:$p" "${motion[@]}" --bounds oracle --json > "$dir/held.json" &
client=$!
bound "$p"
python3 - "$p" > "$dir/held_robot.txt" << 'PY'
import re, socket, sys
s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM); s.settimeout(5)
ipoc, answers, ended_by = 1000, 0, "silence"
while True:
    s.sendto(b'<Rob Type="KUKA"><AIPos A1="0" A2="-135" A3="48" A4="-180" A5="-35" A6="30"/><EIPos E1="-4000"/>'
             b'<Delay D="0"/><IPOC>%d</IPOC></Rob>' % ipoc, ("127.0.0.1", int(sys.argv[1])))
    try: data = s.recv(65536)
    except socket.timeout: break
    answers += 1
    if re.search(rb"<Stop>(1|TRUE)</Stop>", data): ended_by = "client stop"; break
    ipoc += 4
print(ended_by, answers)
PY
wait "$client"
check "held robot: the client does not report success" test "$(field "$dir/held.json" reached)" = False
check "held robot: ... but a stop, with the robot's pose" python3 -c "
import json; d = json.load(open('$dir/held.json'))
assert d['stops'] == 1 and 'stopped following' in d['stop_reasons'][0], d
assert d['final_position']['A2'] == -135, d['final_position']"
# From rest, the commands leave the 1 deg tolerance after about 40 cycles, and the
# robot leaves the 50-cycle window's range about 50 cycles later.
check "held robot: Stop within about 100 cycles" python3 -c "
ended_by, answers = open('$dir/held_robot.txt').read().strip().rsplit(' ', 1); assert ended_by == 'client stop' and int(answers) < 120, (ended_by, answers)"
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
    if mode == "empty-first": s.sendto(b"", robot)  # a peer's empty datagram, then the answer
    if mode in ("ramp", "empty-first"):  # A1 slowly to 0.04 deg, within the Limiter's limits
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
  "$twin" serve --config "$config" --sensor "127.0.0.1:$p" "${seeded[@]}" --timeout 10 --json > "$dir/$mode.json"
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

section_empty() {
# An empty datagram before each answer: nothing, neither an answer nor the end of
# the wait, so the answer right after it is in time.
local p=$((port + 11)) pid
pid=$(responder empty-first "$p")
bound "$p"
"$twin" serve --config "$config" --sensor "127.0.0.1:$p" "${seeded[@]}" --lockstep --max-cycles 200 --json \
  > "$dir/empty.json"
kill "$pid" 2> /dev/null
wait "$pid" 2> /dev/null
check "empty datagrams: no late packet" test "$(field "$dir/empty.json" late_packets)" = 0
check "empty datagrams: every cycle answered, none refused" test \
  "$(field "$dir/empty.json" cycles)/$(field "$dir/empty.json" refused_answers)" = 200/0
check "empty datagrams: the answers moved A1" python3 -c "
import json; q = json.load(open('$dir/empty.json'))['final_position']; assert abs(q['A1'] - 0.02) < 2e-3, q"  # conf1 of A2 has A1 = 0
}

section_axiscorr() {
# A correction beyond AXISCORR: clamped, the robot stays at the limit.
pid=$(responder ramp "$((port + 10))")
bound "$((port + 10))"
"$twin" serve --config "$config" --sensor "127.0.0.1:$((port + 10))" "${seeded[@]}" --lockstep --corr-limit 0.02 \
  --max-cycles 600 --json > "$dir/clamp.json"
kill "$pid" 2> /dev/null
wait "$pid" 2> /dev/null
check "AXISCORR: no stop" test "$(field "$dir/clamp.json" stops)" = 0
check "AXISCORR: A1 held at the clamp (0.02 deg), not at the asked 0.04" python3 -c "
import json; q = json.load(open('$dir/clamp.json'))['final_position']; assert abs(q['A1'] - 0.02) < 1e-3, q"
}

section_program() {
# A program over one RSI session, in lock-step: every step reached, its own time
# to the cycle as twin plan --program gives it, and the summary names every
# step and axis.
program="$(dirname "$0")/programs/three_steps.json"
"$twin" drive --config "$config" --listen "127.0.0.1:$port" --program "$program" --json > "$dir/drive_prog.json" &
client=$!
bound "$port"
"$twin" serve --config "$config" --sensor "127.0.0.1:$port" --program "$program" --lockstep --json > "$dir/serve_prog.json"
wait "$client"
"$twin" plan --program "$program" --json > "$dir/plan_prog.json"
check "program: the robot served every step, ended by the client's Stop" python3 -c "
import json; s = json.load(open('$dir/serve_prog.json'))
assert s['ended_by'] == 'client stop' and s['stops'] == 0 and s['late_packets'] == 0 and s['program_steps'] == 3, s"
check "program: every step reached, 0 stops, every step and axis named" python3 -c "
import json; d = json.load(open('$dir/drive_prog.json'))
assert d['reached'] and d['stops'] == 0 and d['ended_by'] == 'program done', d['ended_by']
assert d['axes'] == ['A1', 'A2', 'A3', 'A5'], d['axes']
assert [s['step'] for s in d['steps']] == [1, 2, 3] and all(s['reached'] and s['stops'] == 0 for s in d['steps'])
assert [[a['axis'] for a in s['axes']] for s in d['steps']] == [['A1', 'A3'], ['A2', 'A5'], ['A1', 'A2', 'A3', 'A5']]
assert all(a['error'] < 1e-3 for s in d['steps'] for a in s['axes'])"
check "program: each step's time and the totals as twin plan --program's" python3 -c "
import json; d = json.load(open('$dir/drive_prog.json')); p = json.load(open('$dir/plan_prog.json'))
assert [s['time_to_target'] for s in d['steps']] == [s['time_to_target'] for s in p['steps']], (d['steps'], p['steps'])
assert abs(d['program_time_ratio'] - p['program_time_ratio']) < 1e-9, (d['program_time_ratio'], p['program_time_ratio'])"

# A robot that cannot follow step 2 (AXISCORR clamps A5's 60 deg at 40): the
# program ends there, step 2 NOT reached, step 3 never run, and nothing reached.
"$twin" drive --config "$config" --listen "127.0.0.1:$((port + 1))" --program "$program" --silence 1 --json \
  > "$dir/drive_cut.json" &
client=$!
bound "$((port + 1))"
"$twin" serve --config "$config" --sensor "127.0.0.1:$((port + 1))" --program "$program" --lockstep --corr-limit 40 \
  --json > /dev/null
wait "$client"
check "program cut short: step 1 reached, step 2 not, step 3 not run" python3 -c "
import json; d = json.load(open('$dir/drive_cut.json'))
assert not d['reached'] and d['stops'] == 1, (d['reached'], d['stops'])
assert [(s['run'], s['reached']) for s in d['steps']] == [(True, True), (True, False), (False, False)], d['steps']
assert d['steps'][1]['stops'] == 1 and d['program_time_ratio'] == 0, d['steps'][1]"

# What the program replaces is refused beside it, in one line.
fails_in_one_line "serve --program beside --joint" "--joint" "$twin" serve --sensor "127.0.0.1:$((port + 2))" \
  --program "$program" --joint A2
printf '{"mass": 60, "x": 0, "y": 0, "z": 150, "a": 0, "b": 0, "c": 0, "jx": 1.2, "jy": 1.2, "jz": 0.8}' > "$dir/tool.json"
fails_in_one_line "drive --program beside --tool" "--tool" "$twin" drive --listen "127.0.0.1:$((port + 2))" \
  --program "$program" --tool "$dir/tool.json"
printf '{"start": {"A1": 0}, "steps": []}' > "$dir/bad_prog.json"
fails_in_one_line "drive --program: a bad program named with its field" "bad_prog.json: start" "$twin" drive \
  --listen "127.0.0.1:$((port + 2))" --program "$dir/bad_prog.json"
}

section_silent() {
# Lock-step with no client at all: each cycle waits 5 s for its reply; after 10 s
# without one the run ends, "client silent", instead of waiting out Timeout cycles.
local t0=$SECONDS
"$twin" serve --config "$config" --sensor "127.0.0.1:$((port + 1))" "${seeded[@]}" --lockstep --json > "$dir/silent.json"
check "lock-step, no client: ended as client silent" test "$(field "$dir/silent.json" ended_by)" = "client silent"
check "lock-step, no client: within 20 s" test $((SECONDS - t0)) -lt 20
}

section_log_full() {
# A message log that cannot be written (a full disk: /dev/full) ends both runs
# with one line naming the file and a non-zero exit, not a cut log and exit 0.
"$twin" drive --config "$config" --listen "127.0.0.1:$((port + 3))" "${motion[@]}" --bounds oracle --log /dev/full \
  > /dev/null 2> "$dir/drive.err" &
client=$!
bound "$((port + 3))"
"$twin" serve --config "$config" --sensor "127.0.0.1:$((port + 3))" "${seeded[@]}" --lockstep --timeout 10 \
  --log /dev/full > /dev/null 2> "$dir/serve.err"
local serve_rc=$?
wait "$client"
local drive_rc=$?
for side in serve drive; do
  local rc="${side}_rc"
  check "log on a full disk: $side exits non-zero" test "${!rc}" -ne 0
  check "log on a full disk: $side says so in one line" test "$(wc -l < "$dir/$side.err")" -eq 1
  check "log on a full disk: $side names the log" grep -q -- "/dev/full.*--log" "$dir/$side.err"
done
}

case "$section" in
  wrong-ipoc | junk | oversized | third) section_bad_replies "$section" ;;
  *)
    declare -F "section_${section//-/_}" > /dev/null || { echo "no section \"$section\"" >&2; exit 2; }
    "section_${section//-/_}" ;;
esac
echo "rsi loopback, $section: $passes passed, $failures failed"
test "$failures" -eq 0 && test "$passes" -gt 0
