#!/usr/bin/env bash
# The `twin` program as a user meets it: determinism of recordings and a one-line
# error, a non-zero exit and no file for every bad input.
set -u
twin="$1"
dir="$(mktemp -d)"
trap 'rm -rf "$dir"' EXIT
source "$(dirname "$0")/support/check.sh"

# Same seed, same bytes; another seed, other bytes.
"$twin" record --joint A4 --pose shorter --payload 16 --seed 7 --out "$dir/a.csv" --json > "$dir/a.json"
"$twin" record --joint A4 --pose shorter --payload 16 --seed 7 --out "$dir/b.csv" > /dev/null
"$twin" record --joint A4 --pose shorter --payload 16 --seed 8 --out "$dir/c.csv" > /dev/null
check "same seed gives identical bytes" cmp -s "$dir/a.csv" "$dir/b.csv"
check "another seed gives other bytes" bash -c "! cmp -s '$dir/a.csv' '$dir/c.csv'"
for key in file samples dt_s duration_s axis max_abs_v max_abs_a max_abs_j; do
  check "record --json has $key" grep -q "\"$key\"" "$dir/a.json"
done
check "record --json is one line" test "$(wc -l < "$dir/a.json")" -eq 1
# A synchronized motion: the summary covers every moving axis.
"$twin" record --joint A1,A2 --start 0,-90 --target 40,-70 --out "$dir/sync.csv" --json > "$dir/sync.json"
check "record of a synchronized motion: peaks of every moving axis" python3 -c "
import json; s = json.load(open('$dir/sync.json')); assert [a['axis'] for a in s['axes']] == ['A1', 'A2'], s
assert all(a['max_abs_v'] > 0 and a['max_abs_a'] > 0 for a in s['axes']), s"
"$twin" record --joint A1,A2 --start 0,-90 --target 40,-70 --out "$dir/sync2.csv" > "$dir/sync.txt"
check "record of a synchronized motion: a line per moving axis" bash -c "grep -q '^  A1 max' '$dir/sync.txt' && grep -q '^  A2 max' '$dir/sync.txt'"
# A file the user named is never overwritten.
cp "$dir/a.csv" "$dir/kept.csv"
fails_in_one_line "record onto an existing file" "not overwritten" "$twin" record --joint A1 --out "$dir/kept.csv"
check "record onto an existing file: it is left as it was" cmp -s "$dir/a.csv" "$dir/kept.csv"

# Bad inputs: exit code != 0, exactly one line on stderr naming the problem, no file.
bad() {  # bad NAME EXPECTED_WORD ARGS...
  local name="$1" word="$2"; shift 2
  local out="$dir/bad.csv"
  rm -f "$out"
  fails_in_one_line "$name" "$word" "$twin" "$@" --out "$out"
  check "$name: nothing written" test ! -e "$out"
  check "$name: no temporary left" bash -c "! ls '$dir' | grep -q tmp"
}
refused() {  # refused NAME EXPECTED_WORD ARGS...: for commands that write no single file
  fails_in_one_line "$1" "$2" "$twin" "${@:3}"
}
bad "unknown pose" "--pose" record --joint A1 --pose nowhere
bad "unknown joint" "--joint" record --joint A9
bad "payload too heavy" "--payload" record --payload 250
bad "negative payload" "--payload" record --payload -1
bad "target outside the software limits" "software limits" record --joint A2 --target 10
bad "target count" "--target" record --joint A1,A2 --target 10
bad "speed" "--speed" record --speed 0
bad "speed under 1 %, as a program step refuses it" "--speed: 0.5 is outside \[1, 100\] %" record --speed 0.5

# A folder in the way of the output file: the write fails cleanly.
mkdir -p "$dir/blocked.csv"
"$twin" record --out "$dir/blocked.csv" > /dev/null 2> "$dir/err"
check "unwritable output: non-zero exit" test $? -ne 0
check "unwritable output: one line naming the file" bash -c "test \$(wc -l < '$dir/err') -eq 1 && grep -q blocked.csv '$dir/err'"

# A small but real grid: one axis (34 experiments), then resumed after a loss.
"$twin" record-grid --joint E1 --out "$dir/grid" --json > "$dir/grid.json" 2> /dev/null
check "grid: 34 files for one axis" test "$(ls "$dir/grid/E1" | wc -l)" -eq 34
check "grid: summary says 34 recorded" grep -q '"recorded":34' "$dir/grid.json"
rm "$dir/grid/E1/conf1_076kg.csv"
"$twin" record-grid --joint E1 --out "$dir/grid" --json > "$dir/grid2.json" 2> /dev/null
check "grid: resumes, recording only the missing file" grep -q '"recorded":1' "$dir/grid2.json"
check "grid: no temporaries" bash -c "! ls '$dir/grid/E1' | grep -q tmp"

# Time-derivation of a recording.
"$twin" derive --in "$dir/a.csv" --out "$dir/a_profile.csv" --json > "$dir/derive.json"
check "derive: a profile with v, a, j of the moving axis" grep -q "^time_s,A4,A4_v,A4_a,A4_j$" "$dir/a_profile.csv"
check "derive: one row per sample" test "$(grep -c '^[0-9]' "$dir/a_profile.csv")" -eq "$(grep -c '^[0-9]' "$dir/a.csv")"
"$twin" derive --in "$dir/a.csv" --out "$dir/a_kalman.csv" --method kalman > /dev/null
check "derive: the Kalman estimate differs from FFD" bash -c "! cmp -s '$dir/a_profile.csv' '$dir/a_kalman.csv'"
bad "derive: unknown method" "--method" derive --in "$dir/a.csv" --method spline
bad "derive: missing recording" "nothing.csv" derive --in "$dir/nothing.csv"

# Train and evaluate on the E1 grid above (two fast models), then host the learned
# envelope in the twin.
"$twin" train --data "$dir/grid" --model "$dir/models" --joint E1 --models linear,xgb --rounds 50 --json \
  > "$dir/train.json"
check "train: model files per kind and axis" test -s "$dir/models/xgb/E1.json" -a -s "$dir/models/linear/E1.json"
check "train: the envelope" test -s "$dir/models/envelope/E1.json"
"$twin" evaluate --data "$dir/grid" --model "$dir/models" --joint E1 --models linear,xgb --rounds 50 --json \
  > "$dir/eval.json"
check "evaluate: one JSON line" test "$(wc -l < "$dir/eval.json")" -eq 1
check "evaluate: the issue's shape" python3 -c "
import json, sys
d = json.load(open('$dir/eval.json'))['models']
for m in ('linear', 'xgb'):
    for split in ('train', 'test'):
        for q in 'vaj':
            e = d[m]['E1'][split][q]
            assert all(k in e for k in ('max_err', 'max_err_pct', 'mae', 'mae_pct', 'conservative_share')), e
"
"$twin" evaluate --data "$dir/grid" --model "$dir/models" --joint E1 --models linear,xgb --rounds 50 --json \
  > "$dir/eval2.json"
check "evaluate: cached models give identical tables" cmp -s "$dir/eval.json" "$dir/eval2.json"
# Scored on recordings the user names (another tool's), held out whole; the train split stays.
echo '{"mass": 60, "x": 0, "y": 0, "z": 150, "a": 0, "b": 0, "c": 0, "jx": 1.2, "jy": 1.2, "jz": 0.8}' > "$dir/held_tool.json"
"$twin" record-grid --joint E1 --tool "$dir/held_tool.json" --out "$dir/held" > /dev/null 2>&1
"$twin" evaluate --data "$dir/grid" --model "$dir/models" --joint E1 --models linear,xgb --rounds 50 \
  --test-data "$dir/held" --json > "$dir/eval_held.json"
check "evaluate --test-data: scored on the named recordings, the train split unchanged" python3 -c "
import json; a = json.load(open('$dir/eval.json')); b = json.load(open('$dir/eval_held.json'))
assert b['test_data'] == '$dir/held', b.get('test_data')
for kind in ('linear', 'xgb'):
    assert a['models'][kind]['E1']['train'] == b['models'][kind]['E1']['train'], kind
    assert a['models'][kind]['E1']['test'] != b['models'][kind]['E1']['test'], kind
    assert b['models'][kind]['E1']['test']['a']['mae_pct'] > 0, kind
assert a['envelope']['E1']['train'] == b['envelope']['E1']['train']
assert b['envelope']['E1']['test']['v']['motions'] > 0, b['envelope']['E1']['test']"
refused "evaluate --test-data: not a folder" "--test-data: .*nowhere is not a folder" \
  evaluate --data "$dir/grid" --model "$dir/models" --joint E1 --models linear --test-data "$dir/nowhere"
"$twin" record --joint E1 --pose shorter --payload 76 --limiter "learned:$dir/models" --out "$dir/l.csv" --json \
  > "$dir/l.json"
check "record under the learned Limiter" grep -q '"max_abs_v"' "$dir/l.json"
check "the recording names its Limiter" grep -q "^# limiter: learned:" "$dir/l.csv"
bad "unknown limiter" "--limiter" record --limiter physics
bad "a learned Limiter without models" "--limiter" record --limiter "learned:$dir/nowhere"
refused "train: unknown model" "--models" train --data "$dir/grid" --models forest
refused "evaluate: missing data folder" "--data" evaluate --data "$dir/nowhere"
# Every option acts or is refused; a misspelled option or command gets the nearest.
refused "plan --speed (a closed loop streams at the limits)" "option of record" plan --speed 50
refused "plan --limiter (its truth is --truth)" "option of record" plan --limiter learnt:x
refused "model --speed" "option of record" model --speed 50
refused "drive --limiter" "option of record" drive --listen 127.0.0.1:0 --limiter learned:nowhere
refused "a misspelled option" "did you mean --bounds" plan --bouds real
refused "a misspelled command" "did you mean plan" plna
refused "no command" "a command is required"
refused "plan: a motion of length zero" "length zero" plan --joint A1 --start 10 --target 10
refused "plan: a negative latency names its option" "--latency" plan --latency -3
# With --json an error still prints one JSON line (stdout), the one-line error on stderr.
"$twin" record --pose nowhere --out "$dir/j.csv" --json > "$dir/err.json" 2> /dev/null
check "an error with --json: one JSON line naming the error" python3 -c "
import json; lines = open('$dir/err.json').read().splitlines(); assert len(lines) == 1, lines
e = json.loads(lines[0]); assert e['command'] == 'twin record' and '--pose' in e['error'], e"
"$twin" plan --bouds real --json > "$dir/err.json" 2> /dev/null
check "a parse error with --json: one JSON line" python3 -c "
import json; e = json.loads(open('$dir/err.json').read()); assert 'did you mean --bounds' in e['error'], e"
check "twin --version" bash -c "'$twin' --version | grep -q '^twin [0-9]'"
refused "bench: robustness cells" "--robustness-cells" bench --repeat 1 --robustness --robustness-cells 0
refused "bench: robustness options without --robustness" "only with --robustness" bench --repeat 1 --robustness-spread 0.1
# Loading never trains: a missing, stale or broken model is refused in one line
# naming the folder, why, and the twin train that makes it.
printf '{"format": "twin-bounds-model 1", "kind": "xgb", "axis": "A1"}' > "$dir/models/xgb/E1.json"
cp "$dir/models/xgb/E1.json" "$dir/broken.json"
refused "evaluate: a broken model is refused, naming its format and twin train" "format.*twin train" \
  evaluate --data "$dir/grid" --model "$dir/models" --joint E1 --models xgb --rounds 50
check "evaluate: ... and left as it was" cmp -s "$dir/models/xgb/E1.json" "$dir/broken.json"
refused "plan: a missing model names its folder and twin train" "$dir/none.*missing.*twin train" \
  plan --joint A1 --model "$dir/none"
check "plan: ... and trains nothing" test ! -e "$dir/none"
cp -r "$dir/grid" "$dir/fewer" && rm "$dir/fewer/E1/conf1_076kg.csv"
refused "plan: a model of other recordings is stale by its dataset hash" "dataset hash.*twin train --data" \
  plan --joint E1 --model "$dir/models" --data "$dir/fewer"
refused "plan-grid: an unknown planner in the list" "--planners" plan-grid --planners safe-brake,rrt --out "$dir/nopg"
# A truncated, empty or wrong envelope in a folder the user named: refused in one
# line naming the file, never retrained over.
for broken in truncated empty wrong; do
  rm -rf "$dir/m_$broken" && cp -r "$dir/models" "$dir/m_$broken"
  envelope="$dir/m_$broken/envelope/E1.json"
  case $broken in
    truncated) head -c 200 "$dir/models/envelope/E1.json" > "$envelope" ;;
    empty) : > "$envelope" ;;
    wrong) printf '{"format": "something else", "axis": "E1"}\n' > "$envelope" ;;
  esac
  cp "$envelope" "$dir/kept_envelope.json"
  refused "plan --model: a $broken envelope is refused" "E1.json" plan --joint E1 --model "$dir/m_$broken" --data "$dir/grid"
  check "plan --model: the $broken envelope is left as it was" cmp -s "$envelope" "$dir/kept_envelope.json"
done
refused "an unknown command" "unknown command \"frobnicate\"" frobnicate

# plan --trace: every moving axis of a synchronized motion, the first under the
# columns plots/trace.gp draws (the models from data/models, the models fixture).
"$twin" plan --joint A1,A2 --pose transp --payload 76 --target 30,-100 --trace "$dir/sync_trace.csv" --json \
  > "$dir/sync_plan.json"
check "plan --trace: the first axis's columns, then every further moving axis's" grep -q \
  '^t,q,v,a,j,q_measured,v_bound,a_upper,a_lower,j_bound,target,stop,braking,A2_q,A2_v,A2_a,A2_j,A2_q_measured,A2_v_bound,A2_a_upper,A2_a_lower,A2_j_bound,A2_target$' \
  "$dir/sync_trace.csv"
check "plan --trace: 23 fields on every row, both axes moving" python3 -c "
import csv; rows = list(csv.DictReader(l for l in open('$dir/sync_trace.csv') if not l.startswith('#')))
assert len(rows) > 100 and all(len(r) == 23 and None not in r for r in rows), len(rows)
for q in ('q', 'A2_q'): assert abs(float(rows[-1][q]) - float(rows[0][q])) > 5, q"

# Closed loop: one motion, then a small grid (oracle bounds need no models).
"$twin" plan --joint A1 --pose shorter --payload 6 --bounds oracle --recording "$dir/run.csv" --json > "$dir/plan.json"
"$twin" render --recording "$dir/run.csv" --every 50 --width 160 --height 120 --out "$dir/run_frames" > /dev/null
check "plan --recording: a planned motion twin render draws" test "$(ls "$dir/run_frames" | grep -c '\.png$')" -gt 5
for key in reached stops stop_reasons time_ratio final_error max_limit_ratio cycle_us_p50 cycle_us_p99 cycle_us_max; do
  check "plan --json has $key" grep -q "\"$key\"" "$dir/plan.json"
done
check "plan: reached without stops" grep -q '"reached":true.*"stops":0' "$dir/plan.json"
refused "plan: unknown planner" "--planner" plan --planner rrt
refused "plan: unknown bounds" "--bounds" plan --bounds psychic
refused "serve: a bad real-time priority" "--rt-priority" serve --sensor 127.0.0.1:9 --rt-priority 120
refused "drive: a bad real-time priority" "--rt-priority" drive --listen 127.0.0.1:0 --bounds oracle --rt-priority -3
refused "serve: a config file that is not there" "nowhere.xml" serve --sensor 127.0.0.1:9 --config "$dir/nowhere.xml"
refused "drive: a bad listen address" "--listen" drive --listen localhost --bounds oracle
"$twin" plan-grid --joint A2 --planners safe-brake --split offgrid --offgrid 1 --out "$dir/og" --json > "$dir/og.json" 2> /dev/null
check "plan-grid offgrid: every mid-range motion reached without a stop" python3 -c "
import json; r = json.load(open('$dir/og.json'))['planners']['safe-brake']; assert r['runs'] == 8 and r['reached'] == 8 and r['stops'] == 0, r"
"$twin" plan-grid --joint A1,A2,A3 --planners safe-brake --split sync --offgrid 1 --out "$dir/sync" --json > "$dir/sync.json" 2> /dev/null
check "plan-grid sync: every synchronized motion reached without a stop, within 1.10x" python3 -c "
import json; r = json.load(open('$dir/sync.json'))['planners']['safe-brake']
assert r['runs'] == 8 and r['reached'] == 8 and r['stops'] == 0 and r['time_ratio_max'] <= 1.10, r"
check "plan-grid sync: the axes of each motion in its row" grep -q '^safe-brake,0,A[1-3]+A[2-3]' "$dir/sync/runs.csv"
refused "plan-grid sync: one axis" "--joint" plan-grid --joint A1 --split sync --out "$dir/nosync"
"$twin" plan-grid --joint A1 --planners safe-brake --bounds oracle --out "$dir/pg" --json > "$dir/pg.json" 2> /dev/null
check "plan-grid: a CSV row per run (8 motions of the test split)" test "$(grep -c '^safe-brake' "$dir/pg/runs.csv")" -eq 8
check "plan-grid: the tables" grep -q "time ratio to the controller's PTP" "$dir/pg/tables.md"
check "plan-grid: all reached" grep -q '"reached":8' "$dir/pg.json"

# A tool of one's own (KUKA load data) instead of the barbell.
echo '{"mass": 40, "x": 0, "y": 0, "z": 400, "a": 0, "b": 0, "c": 0, "jx": 0.9, "jy": 0.9, "jz": 0.05}' > "$dir/spindle.json"
"$twin" record --joint A1 --pose shorter --tool "$dir/spindle.json" --out "$dir/spindle.csv" --json > "$dir/spindle_rec.json"
check "--tool: the recording carries the load data" grep -q '^# tool_load: 40 0 0 400 0 0 0 0.9 0.9 0.05$' "$dir/spindle.csv"
check "--tool: its mass is the payload" grep -q '^# payload_kg: 40$' "$dir/spindle.csv"
check "--tool: in the summary" python3 -c "
import json; t = json.load(open('$dir/spindle_rec.json'))['tool']; assert t['mass'] == 40 and t['z'] == 400, t"
"$twin" plan --joint A1 --pose shorter --tool "$dir/spindle.json" --bounds oracle --json > "$dir/spindle_plan.json"
check "--tool: plan reaches without stops" grep -q '"reached":true.*"stops":0' "$dir/spindle_plan.json"
"$twin" plan-grid --joint A1 --planners safe-brake --tool "$dir/spindle.json" --out "$dir/pg_tool" --json \
  > "$dir/pg_tool.json" 2> /dev/null
check "plan-grid --tool: every pose of the test split with the tool, reached without a stop" python3 -c "
import json; r = json.load(open('$dir/pg_tool.json'))['planners']['safe-brake']; assert r['runs'] == 4 and r['reached'] == 4 and r['stops'] == 0, r"
check "plan-grid --tool: its mass in the runs" test "$(grep -c '^safe-brake,0,A1,[a-z0-9]*,40,' "$dir/pg_tool/runs.csv")" -eq 4
# One's own tool's grid to learn from: a recording per pose, then planned on its own envelope.
"$twin" record-grid --joint A4 --tool "$dir/spindle.json" --out "$dir/tool_grid" --json > "$dir/tool_grid.json" 2> /dev/null
check "record-grid --tool: a recording per pose, each with the tool" test \
  "$(grep -l '^# tool_load: 40 0 0 400 ' "$dir"/tool_grid/A4/*_040kg.csv | wc -l)" -eq 4
"$twin" train --data "$dir/tool_grid" --joint A4 --models linear --model "$dir/tool_models" > /dev/null 2>&1
"$twin" plan-grid --joint A4 --planners safe-brake --tool "$dir/spindle.json" --model "$dir/tool_models" \
  --data "$dir/tool_grid" --out "$dir/pg_own" --json > "$dir/pg_own.json" 2> /dev/null
check "plan-grid on the tool's own envelope: every pose reached without a stop" python3 -c "
import json; r = json.load(open('$dir/pg_own.json'))['planners']['safe-brake']; assert r['runs'] == 4 and r['reached'] == 4 and r['stops'] == 0, r"
echo '{"mass": 60, "x": 0, "y": 0, "z": 150, "a": 0, "b": 0, "c": 0, "jx": 1.2, "jy": 1.2, "jz": 0.8}' > "$dir/gripper.json"
"$twin" record-grid --joint A4 --tool "$dir/gripper.json" --out "$dir/tool_grid" --json > "$dir/tool_grid2.json" 2> /dev/null
check "record-grid --tool: another tool's grid is its own (named by its mass), the other's kept" test \
  "$(ls "$dir"/tool_grid/A4/*.csv | wc -l)" -eq 8
echo '{"mass": 40, "x": 0, "y": 0, "z": 400, "a": 0, "b": 0, "c": 0, "jx": 0.9, "jy": 0.9}' > "$dir/no_jz.json"
echo '{"mass": 150, "x": 0, "y": 0, "z": 600, "a": 0, "b": 0, "c": 0, "jx": 6, "jy": 6, "jz": 4}' > "$dir/too_far.json"
echo '{"mass_kg": 40}' > "$dir/typo.json"
bad "--tool: a key missing" "jz: missing" record --tool "$dir/no_jz.json"
bad "--tool: outside the load diagram" "load diagram" record --tool "$dir/too_far.json"
bad "--tool: an unknown key, the file named" "typo.json: mass_kg" record --tool "$dir/typo.json"
bad "--tool beside --payload" "both name the tool" record --tool "$dir/spindle.json" --payload 76

# Any start pose.
"$twin" record --joint A1,A3 --start-pose 10,-100,100,0,45,0,-2000 --target 40,80 --out "$dir/custom.csv" > /dev/null
check "--start-pose: the recording starts there, pose custom" bash -c "grep -q '^# pose: custom$' '$dir/custom.csv' &&
  grep -q '^# start: 10.000000 -100.000000 100.000000 0.000000 45.000000 0.000000 -2000.000000$' '$dir/custom.csv'"
bad "--start-pose: six values" "--start-pose: expected 7" record --start-pose 10,-100,100,0,45,0 --target 40
bad "--start-pose: outside the software limits" "--start-pose: A2" record --start-pose 10,-170,100,0,45,0,0 --target 40
bad "--start-pose without --target" "--target" record --start-pose 10,-100,100,0,45,0,0

# The closed loop's --truth acts: the yardstick PTP is the cell's own, not the nominal one's.
"$twin" cell --random 3 --out "$dir/cell3.json" > /dev/null
"$twin" plan --joint A1 --pose shorter --payload 6 --bounds oracle --truth "cell:$dir/cell3.json" --json > "$dir/plan_cell.json"
check "plan --truth: the cell's own PTP is the yardstick" python3 -c "
import json; a = json.load(open('$dir/plan_cell.json'))['ptp_time']; b = json.load(open('$dir/plan.json'))['ptp_time']
assert a != b, (a, b)"

# Motion programs: PTP steps over several axes with one tool, on the emulated controller.
cat > "$dir/prog.json" << 'JSON'
{"start": {"A1": -184, "A2": -139, "A3": 125, "A4": -180, "A5": -120, "A6": 30, "E1": -4000},
 "tool": {"mass": 60, "x": 0, "y": 0, "z": 150, "a": 0, "b": 0, "c": 0, "jx": 1.2, "jy": 1.2, "jz": 0.8},
 "steps": [{"target": {"A1": 0, "A3": 100}, "speed": 50, "wait": 0.5},
           {"target": {"A2": -100, "A5": -60}},
           {"target": {"A1": -90, "E1": -2000}, "speed": 80}]}
JSON
"$twin" record --program "$dir/prog.json" --out "$dir/prog.csv" --json > "$dir/prog_rec.json"
check "record --program: every step, every moving axis in the summary" python3 -c "
import json; s = json.load(open('$dir/prog_rec.json'))
assert [st['step'] for st in s['steps']] == [1, 2, 3], s['steps']
assert all([a['axis'] for a in st['axes']] == ['A1', 'A2', 'A3', 'A5', 'E1'] for st in s['steps']), s['steps']
assert abs(s['steps'][0]['axes'][0]['max_abs_v'] - 0.5 * 123) < 1, s['steps'][0]  # step 1 at 50 %"
check "record --program: the recording says what it is" bash -c "grep -q '^# program_steps: 3$' '$dir/prog.csv' &&
  grep -q '^# joints: A1,A2,A3,A5,E1$' '$dir/prog.csv' && grep -q '^# tool_load: 60 ' '$dir/prog.csv'"
mkdir -p "$dir/prog_data/A1" && cp "$dir/prog.csv" "$dir/prog_data/A1/prog.csv"
refused "train: a program's recording is not a single PTP" "program" train --data "$dir/prog_data" --joint A1 \
  --models linear --model "$dir/prog_models"
# The same in closed loop: a 10-step program over six axes with a gripper, 5 seeds.
program="$(dirname "$0")/programs/ten_steps.json"
for seed in 1 2 3 4 5; do "$twin" plan --program "$program" --seed "$seed" --json > "$dir/prog_plan_$seed.json"; done
check "plan --program: every step reached, 0 stops over 5 seeds, within 1.05x the controller's own program" python3 -c "
import json
for seed in range(1, 6):
    s = json.load(open('$dir/prog_plan_%d.json' % seed))
    assert s['reached'] and s['stops'] == 0 and len(s['steps']) == 10, (seed, s['reached'], s['stops'], len(s['steps']))
    assert s['program_time_ratio'] <= 1.05 and all(st['reached'] for st in s['steps']), (seed, s['program_time_ratio'])"
refused "plan --program beside --joint" "--joint" plan --program "$program" --joint A1
# A program's trace and recording cover every step and axis; render labels its steps.
short="$(dirname "$0")/programs/three_steps.json"
"$twin" plan --program "$short" --trace "$dir/prog_trace.csv" --recording "$dir/prog_run.csv" --json > "$dir/prog_out.json"
check "plan --program --trace: a step column, every step, every axis, t running on" python3 -c "
import csv
rows = list(csv.reader(l for l in open('$dir/prog_trace.csv') if not l.startswith('#')))
head, body = rows[0], rows[1:]
assert head[:3] == ['t', 'step', 'q'] and all(a + '_q' in head for a in ['A2', 'A3', 'A5']), head
assert sorted({int(r[1]) for r in body}) == [1, 2, 3], 'steps'
t = [float(r[0]) for r in body]; assert all(b > a for a, b in zip(t, t[1:])), 'time goes back'
assert all(len(r) == len(head) for r in body), 'ragged rows'"
check "plan --program --recording: its steps and their ends in the header" bash -c "grep -q '^# program_steps: 3$' '$dir/prog_run.csv' &&
  grep -Eq '^# program_step_end_s: [0-9.]+ [0-9.]+ [0-9.]+$' '$dir/prog_run.csv' && grep -q '^# joints: A1,A2,A3,A5$' '$dir/prog_run.csv'"
"$twin" render --recording "$dir/prog_run.csv" --every 50 --width 160 --height 120 --out "$dir/prog_frames" --json > "$dir/prog_render.json"
check "render: a program's frames labelled by step, every step" python3 -c "
import json; f = json.load(open('$dir/prog_render.json'))['step_frames']; assert len(f) == 3 and min(f) > 0, f"
cp "$dir/prog_trace.csv" "$dir/prog_trace_kept.csv"
refused "plan --program --trace: an existing file is not overwritten" "prog_trace.csv" plan --program "$short" --trace "$dir/prog_trace.csv"
check "plan --program --trace: the existing file unchanged" cmp -s "$dir/prog_trace.csv" "$dir/prog_trace_kept.csv"

bad_program() {  # bad_program NAME WORD JSON
  printf '%s' "$3" > "$dir/bad_prog.json"
  bad "$1" "$2" record --program "$dir/bad_prog.json"
}
start='"start": {"A1": -184, "A2": -139, "A3": 125, "A4": -180, "A5": -120, "A6": 30, "E1": -4000}'
bad_program "program: an unknown key" "bad_prog.json: steps\[0\].velocity" "{$start, \"steps\": [{\"target\": {\"A1\": 0}, \"velocity\": 5}]}"
bad_program "program: an unknown axis" "steps\[0\].target.A7" "{$start, \"steps\": [{\"target\": {\"A7\": 0}}]}"
bad_program "program: a target past the limits" "steps\[1\].target.A2" "{$start, \"steps\": [{\"target\": {\"A1\": 0}}, {\"target\": {\"A2\": -150}}]}"
bad_program "program: a start axis missing" "start.E1" '{"start": {"A1": 0, "A2": -90, "A3": 90, "A4": 0, "A5": 45, "A6": 0}, "steps": [{"target": {"A1": 10}}]}'
bad_program "program: speed 0" "steps\[0\].speed" "{$start, \"steps\": [{\"target\": {\"A1\": 0}, \"speed\": 0}]}"
bad_program "program: not JSON" "not JSON" "{$start"
bad "program beside --joint" "--joint" record --program "$dir/prog.json" --joint A2

echo "cli: $passes passed, $failures failed"
test "$failures" -eq 0
