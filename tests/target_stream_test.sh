#!/usr/bin/env bash
# twin plan --target-stream: the three shipped streams (a sine that stops where
# it is fastest, a step that reverses mid-motion, a ramp that stops) in closed
# loop against the twin, one seed each (README: ten); the trace follows the
# stream; ceres-horizon on follow the same, in process and over RSI; bad stream
# files and options are refused in one line, nothing written.
set -u
twin="$1"
streams="$2"
dir="$(mktemp -d)"
trap 'rm -rf "$dir"' EXIT
source "$(dirname "$0")/support/check.sh"
pose=0,-90,90,0,-90,0,-4000

for stream in sine reversing_step stopping; do
  "$twin" plan --target-stream "$streams/$stream.csv" --start-pose $pose --seed 2 --json --trace "$dir/$stream.trace.csv" \
    > "$dir/$stream.json"
  check "$stream: settled, no stop, within the limits, every axis settles no sooner than the time-optimal bound" python3 -c "
import json; s = json.load(open('$dir/$stream.json'))
assert s['settled'] and s['stops'] == 0 and s['max_limit_ratio'] < 1, s
assert s['final_error'] < 1e-3, s
for a in s['axes']:
    # Settling is read at the 4 ms cycles, the bound in continuous time: a cycle's leeway.
    assert 0 < a['settle_bound_s'] <= a['settle_command_s'] + 0.004 and a['settle_command_s'] <= a['settle_measured_s'] + 1e-9, a
    assert a['settle_command_s'] < 1.5 * a['settle_bound_s'] + 0.05, a
    assert a['command_error_rms'] <= a['command_error_max'], a"
  # The trace's target column is the stream's at each row: it moves.
  check "$stream: the trace's target moves with the stream" python3 -c "
import csv
rows = [r for r in csv.DictReader(l for l in open('$dir/$stream.trace.csv') if not l.startswith('#'))]
targets = {round(float(r['target']), 3) for r in rows}
assert len(targets) >= 2, targets"
done
check "sine: two axes in the summary" python3 -c "
import json; s = json.load(open('$dir/sine.json')); assert [a['axis'] for a in s['axes']] == ['A1', 'A3'], s"
# ceres-horizon on follow: the same judgement, and follow's jerk refused on fewer than 1 % of the cycles.
for stream in reversing_step stopping; do
  "$twin" plan --target-stream "$streams/$stream.csv" --start-pose $pose --seed 2 --planner ceres-horizon --json \
    > "$dir/$stream.horizon.json"
  check "$stream, ceres-horizon: settled, no stop, within the limits, under 1 % fallbacks" python3 -c "
import json; s = json.load(open('$dir/$stream.horizon.json'))
assert s['planner'] == 'ceres-horizon' and s['settled'] and s['stops'] == 0 and s['max_limit_ratio'] < 1, s
assert s['final_error'] < 1e-3 and 0 <= s['fallbacks'] < 0.01 * s['cycles'], s
for a in s['axes']:
    assert 0 < a['settle_bound_s'] <= a['settle_command_s'] + 0.004 and a['settle_command_s'] < 1.5 * a['settle_bound_s'] + 0.05, a
    assert a['jerk_rms'] > 0, a"
done
"$twin" plan --target-stream "$streams/stopping.csv" --start-pose $pose > "$dir/stopping.txt"
check "a terminal line per axis" bash -c "grep -q '^  A1: error while it moves' '$dir/stopping.txt' && grep -q '^  A6:' '$dir/stopping.txt'"

# Over RSI: drive follows the stream as a sensor's target (its callback), serve
# plays the robot at the start pose, in lock-step.
port=$((22000 + $$ % 2000))
"$twin" drive --listen "127.0.0.1:$port" --target-stream "$streams/stopping.csv" --start-pose $pose --json > "$dir/drive.json" &
client=$!
for _ in $(seq 200); do grep -q "0100007F$(printf ':%04X ' $port)" /proc/net/udp && break; sleep 0.1; done
"$twin" serve --sensor "127.0.0.1:$port" --joint A1,A6 --start-pose $pose --target 80,180 --lockstep --json > "$dir/serve.json"
wait "$client"
check "over RSI: the robot at the stream's final target, 0 stops, ended by the client's Stop" python3 -c "
import json; d = json.load(open('$dir/drive.json')); s = json.load(open('$dir/serve.json'))
assert d['reached'] and d['stops'] == 0 and d['final_error'] < 1e-3, d
assert abs(d['final_position']['A1'] - 80) < 1e-3 and abs(d['final_position']['A6'] - 180) < 1e-3, d
assert s['ended_by'] == 'client stop' and s['stops'] == 0 and s['late_packets'] == 0, s"
"$twin" drive --listen "127.0.0.1:$((port + 1))" --target-stream "$streams/stopping.csv" --start-pose $pose \
  --planner ceres-horizon --json > "$dir/drive.horizon.json" &
client=$!
for _ in $(seq 200); do grep -q "0100007F$(printf ':%04X ' $((port + 1)))" /proc/net/udp && break; sleep 0.1; done
"$twin" serve --sensor "127.0.0.1:$((port + 1))" --joint A1,A6 --start-pose $pose --target 80,180 --lockstep --json \
  > "$dir/serve.horizon.json"
wait "$client"
check "over RSI with ceres-horizon: the robot at the stream's final target, 0 stops" python3 -c "
import json; d = json.load(open('$dir/drive.horizon.json')); s = json.load(open('$dir/serve.horizon.json'))
assert d['reached'] and d['stops'] == 0 and d['final_error'] < 1e-3, d
assert abs(d['final_position']['A1'] - 80) < 1e-3 and abs(d['final_position']['A6'] - 180) < 1e-3, d
assert s['ended_by'] == 'client stop' and s['stops'] == 0, s"
fails_in_one_line "drive: --planner safe-brake beside a stream" "not with --target-stream" \
  "$twin" drive --listen 127.0.0.1:1 --target-stream "$streams/stopping.csv" --planner safe-brake
fails_in_one_line "drive: --joint beside a stream" "not with --target-stream" \
  "$twin" drive --listen 127.0.0.1:1 --target-stream "$streams/stopping.csv" --joint A2

# Bad stream files: the file and line named, exit != 0, no trace written.
bad_stream() {  # bad_stream NAME EXPECTED TEXT
  printf '%b' "$3" > "$dir/bad.csv"
  rm -f "$dir/t.csv"
  fails_in_one_line "$1" "$2" "$twin" plan --target-stream "$dir/bad.csv" --start-pose $pose --trace "$dir/t.csv"
  check "$1: no trace" test ! -e "$dir/t.csv"
}
bad_stream "no header" "bad.csv line 1: expected the header" "0,1\n"
bad_stream "unknown axis" "unknown axis \"A9\"" "t,A9\n0,1\n"
bad_stream "short row" "bad.csv line 3: expected 2 fields, got 1" "t,A1\n0,1\n1\n"
bad_stream "time going back" "bad.csv line 4, t: 0.5 s is before the row above (1 s)" "t,A1\n0,1\n1,2\n0.5,3\n"
bad_stream "not a number" "bad.csv line 2, A1: expected a finite number" "t,A1\n0,inf\n"
bad_stream "past the software limits" "bad.csv line 2, A1: 200 deg is outside the software limits" "t,A1\n0,200\n"
bad_stream "no rows" "the header is not followed by any row" "t,A1\n"
fails_in_one_line "a missing stream file" "nothing.csv" "$twin" plan --target-stream "$dir/nothing.csv"
fails_in_one_line "--jerk-weight with follow" "--jerk-weight: only with --planner ceres-horizon" \
  "$twin" plan --target-stream "$streams/stopping.csv" --jerk-weight 0.1
for option in "--joint A2" "--target 10" "--planner thesis-horizon" "--planner safe-brake" "--recording $dir/r.csv" \
  "--program x.json"; do
  fails_in_one_line "$option beside a stream" "not with --target-stream" \
    "$twin" plan --target-stream "$streams/stopping.csv" $option
done

echo "target_stream_test: $passes passed, $failures failed"
test "$failures" -eq 0
