#!/usr/bin/env bash
# The README's "Your own cell", end to end on the twin: a training program with
# one's own tool recorded whole, imported (cut into one recording per out-and-back
# pair, with the tool), trained with --data, checked with twin model --limiter,
# planned in closed loop with 0 stops; import's refusals in one line.
set -u
twin="$1"
examples="$2"
dir="$(mktemp -d)"
trap 'rm -rf "$dir"' EXIT
source "$(dirname "$0")/support/check.sh"
program="$examples/programs/training_gripper.json"
tool="$examples/tools/gripper_60kg.json"
start=-184,-139,125,-180,-120,30,-4000

"$twin" record --program "$program" --out "$dir/whole.csv" > /dev/null
"$twin" import --recording "$dir/whole.csv" --program "$program" --out "$dir/data" --json > "$dir/import.json"
check "import: one recording per out-and-back pair, laid out per axis" python3 -c "
import json; s = json.load(open('$dir/import.json')); f = s['files']
assert len(f) == 8 and sum('/A1/' in x for x in f) == 4 and sum('/A4/' in x for x in f) == 4, f"
check "import: each part is one single-axis PTP with the tool's load data" bash -c "
grep -q '^# joints: A1' '$dir/data/A1/training_gripper_01.csv' &&
grep -q '^# tool_load: 60 ' '$dir/data/A1/training_gripper_01.csv' &&
! grep -q '^# program_steps' '$dir/data/A1/training_gripper_01.csv'"
"$twin" train --data "$dir/data" --joint A1 --model "$dir/models" --models linear > /dev/null 2> "$dir/train.err"
check "train --data on the imported recordings" test -s "$dir/models/envelope/A1.json"
"$twin" model --joint A1 --start-pose $start --target 100 --tool "$tool" --limiter "learned:$dir/models" > "$dir/model.txt"
check "model --limiter learned: the learned A1 beside the reference's" grep -q "A1 learned:" "$dir/model.txt"
for target in 100 -50; do
  "$twin" plan --joint A1 --start-pose $start --target $target --tool "$tool" --model "$dir/models" --data "$dir/data" \
    --json > "$dir/plan.json"
  check "plan A1 to $target on the cell's own envelope: reached, 0 stops" python3 -c "
import json; s = json.load(open('$dir/plan.json')); assert s['reached'] and s['stops'] == 0 and s['time_ratio'] < 1.05, s"
done

# Refusals: one line naming what is wrong, nothing written.
odd="$dir/odd.json"
python3 -c "
import json; p = json.load(open('$program')); p['steps'] = p['steps'][:3]; json.dump(p, open('$odd', 'w'))"
fails_in_one_line "an odd number of steps" "3 steps: a training program is pairs" \
  "$twin" import --recording "$dir/whole.csv" --program "$odd" --out "$dir/odd"
check "an odd number of steps: nothing written" test ! -e "$dir/odd"
fails_in_one_line "a program the recording does not run" "the recording never" \
  "$twin" import --recording "$dir/data/A1/training_gripper_01.csv" --program "$program" --out "$dir/other"
check "a program the recording does not run: nothing written" test ! -e "$dir/other"
fails_in_one_line "a part that exists" "exists; not overwritten" \
  "$twin" import --recording "$dir/whole.csv" --program "$program" --out "$dir/data"
fails_in_one_line "--payload beside --tool" "--payload: not with --tool" \
  "$twin" import --log "$dir/none.log" --tool "$tool" --payload 60 --out "$dir/x.csv"
fails_in_one_line "no source" "--log, --pcap or --recording" "$twin" import --payload 6 --out "$dir/x.csv"
fails_in_one_line "a program's recording is no training data" "a program's recording" \
  bash -c "mkdir -p '$dir/whole_data/A1' && cp '$dir/whole.csv' '$dir/whole_data/A1/' && \
  '$twin' train --data '$dir/whole_data' --joint A1 --model '$dir/m2' --models linear"

echo "own_cell_test: $passes passed, $failures failed"
test "$failures" -eq 0
