#!/usr/bin/env bash
# --robot URDF as a user meets it: the learner's rigid-body model is theirs (the
# dataset's dynamics, the envelope, the planner's learned Limiter), remembered by
# the models it trained and never mixed with another; the twin's truth keeps its
# own. Bad URDFs get one line naming the file and the field.
set -u
twin="$1"
shipped="$2"  # the shipped models folder: the URDF and its meshes
dir="$(mktemp -d)"
trap 'rm -rf "$dir"' EXIT
source "$(dirname "$0")/support/check.sh"
refused() {  # refused NAME EXPECTED_WORD ARGS...
  fails_in_one_line "$1" "$2" "$twin" "${@:3}"
}

# The user's model: ours with link_2 (the arm) 1.7 times as heavy, meshes beside it.
mkdir -p "$dir/cell" && cp -r "$shipped/assets" "$dir/cell/assets"
heavy="$dir/cell/heavy_arm.urdf"
sed 's|<mass value="232"/>|<mass value="400"/>|' "$shipped/kr210_r2700_extra.urdf" > "$heavy"
check "the test's URDF differs from ours" bash -c "! cmp -s '$heavy' '$shipped/kr210_r2700_extra.urdf'"

"$twin" record-grid --joint E1 --out "$dir/grid" > /dev/null 2>&1
"$twin" train --data "$dir/grid" --joint E1 --models linear --model "$dir/ours" > /dev/null 2>&1
"$twin" train --data "$dir/grid" --joint E1 --models linear --model "$dir/theirs" --robot "$heavy" > /dev/null 2>&1
check "train --robot: the envelope remembers the URDF it was trained with, and differs from ours" python3 -c "
import json
theirs = json.load(open('$dir/theirs/envelope/E1.json')); ours = json.load(open('$dir/ours/envelope/E1.json'))
assert theirs['robot']['urdf'] == 'heavy_arm.urdf' and ours['robot']['urdf'] == 'kr210_r2700_extra.urdf', (theirs['robot'], ours['robot'])
assert theirs['robot']['hash'] != ours['robot']['hash']
assert theirs['dataset_hash'] == ours['dataset_hash'], 'the same recordings'
assert all(a[0] > 1.02 * b[0] for a, b in zip(theirs['drive'], ours['drive'])), 'E1 carries a heavier arm'"

# Planned with the model it was trained with: the truth (ours) is reached.
"$twin" plan --joint E1 --pose shorter --payload 76 --model "$dir/theirs" --data "$dir/grid" --robot "$heavy" --json \
  > "$dir/plan.json" 2> /dev/null
check "plan --robot: reached without a stop on the user's model" grep -q '"reached":true.*"stops":0' "$dir/plan.json"
refused "plan: the user's models without their URDF, both named" "robot model.*heavy_arm.urdf.*kr210_r2700_extra.urdf" \
  plan --joint E1 --model "$dir/theirs" --data "$dir/grid"
refused "plan --robot: our models with the user's URDF, both named" "kr210_r2700_extra.urdf.*heavy_arm.urdf" \
  plan --joint E1 --model "$dir/ours" --data "$dir/grid" --robot "$heavy"
refused "plan --robot: ... and the command that trains it" "twin train --data .* --robot .*heavy_arm.urdf" \
  plan --joint E1 --model "$dir/ours" --data "$dir/grid" --robot "$heavy"
refused "plan-grid --robot-urdf: a named folder of another model is not retrained over" "heavy_arm.urdf" \
  plan-grid --joint E1 --planners safe-brake --model "$dir/ours" --data "$dir/grid" --robot-urdf "$heavy" \
  --out "$dir/pg"
refused "drive --robot-urdf (its --robot is the address): our models with the user's URDF" "heavy_arm.urdf" \
  drive --listen 127.0.0.1:0 --joint E1 --model "$dir/ours" --data "$dir/grid" --robot-urdf "$heavy"
refused "evaluate --robot: our models with the user's URDF" "robot model.*heavy_arm.urdf" \
  evaluate --data "$dir/grid" --model "$dir/ours" --joint E1 --models linear --robot "$heavy"
"$twin" evaluate --data "$dir/grid" --model "$dir/theirs" --joint E1 --models linear --robot "$heavy" --json \
  > "$dir/eval.json" 2> /dev/null
check "evaluate --robot: the user's models with their URDF" grep -q '"envelope"' "$dir/eval.json"

# A learned Limiter replayed by the twin takes the URDF its envelopes were trained with.
"$twin" model --joint E1 --pose shorter --payload 76 --limiter "learned:$dir/theirs" --robot "$heavy" --json \
  > "$dir/model.json"
check "model --limiter learned: --robot: the replayed limits" python3 -c "
import json; m = json.load(open('$dir/model.json'))['motion']['E1']['limiter']; assert m['a_pos'] > 0, m"
refused "model --limiter learned: without its URDF, both named" "heavy_arm.urdf.*kr210_r2700_extra.urdf" \
  model --joint E1 --limiter "learned:$dir/theirs"
refused "record --robot beside the reference Limiter (the physics keep ours)" "learned:DIR Limiter.*the Limiter here is reference" \
  record --joint E1 --robot "$heavy" --out "$dir/r.csv"
check "record --robot refused: nothing written" test ! -e "$dir/r.csv"

# Bad URDFs: one line naming the file and the field; nothing trained.
sed 's|<mass value="232"/>|<mass value="1e308"/>|' "$shipped/kr210_r2700_extra.urdf" > "$dir/cell/huge_mass.urdf"
sed 's|<mass value="400"/>|<mass value="nan"/>|' "$heavy" > "$dir/cell/nan_mass.urdf"
sed 's|ixx="6.836"|ixx="1e308"|' "$heavy" > "$dir/cell/huge_inertia.urdf"
refused "train --robot: a missing file" "none.urdf: cannot open" \
  train --data "$dir/grid" --joint E1 --models linear --model "$dir/bad" --robot "$dir/cell/none.urdf"
refused "train --robot: a link mass of 1e308" "huge_mass.urdf: link link_2: inertial mass" \
  train --data "$dir/grid" --joint E1 --models linear --model "$dir/bad" --robot "$dir/cell/huge_mass.urdf"
refused "train --robot: a link mass of NaN" "nan_mass.urdf: .*mass" \
  train --data "$dir/grid" --joint E1 --models linear --model "$dir/bad" --robot "$dir/cell/nan_mass.urdf"
refused "plan --robot: an inertia of 1e308" "huge_inertia.urdf: link link_2: inertia ixx" \
  plan --joint E1 --model "$dir/theirs" --data "$dir/grid" --robot "$dir/cell/huge_inertia.urdf"
check "bad URDFs: nothing trained" test ! -e "$dir/bad"

echo "robot_model: $passes passed, $failures failed"
test "$failures" -eq 0
