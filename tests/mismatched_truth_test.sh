#!/usr/bin/env bash
# Cells the learner was not built from: random cells (masses, inertias, armature,
# effort share, gravity credit, counterbalance, torque-speed derating and
# tool-data errors all off nominal), each one's grid recorded under it, the
# envelope trained with the nominal model, safe-brake on learned bounds over the
# test split: no controlled stop, and no command over the true limits.
# - seed 1 at spread 0.15: A1 accelerating 0.1-0.4 % over its true limit at speed
#   (11 of 56 stopped with the learner that did not fit the torque lost at speed);
# - seed 5 at spread 0.05: an effort share of 0.95 leaves A1's motor less headroom
#   than its friction takes at speed, so the recorded jerk spikes where the axis
#   catches up (4 of 56 stopped, in A1's first cycles, with the learner that read
#   the jerk peak anywhere in the motion).
set -u
twin="$1"
dir="$(mktemp -d)"
trap 'rm -rf "$dir"' EXIT
source "$(dirname "$0")/support/check.sh"
for cell in "1 0.15" "5 0.05"; do
  read -r seed spread <<< "$cell"
  name="mismatched truth, cell seed $seed spread $spread"
  "$twin" robustness --cells 1 --seed "$seed" --spread "$spread" --splits test --out "$dir/rb$seed" --json \
    > "$dir/rb$seed.json" 2> /dev/null
  check "$name: the sweep ran" test -s "$dir/rb$seed.json"
  check "$name: every run reached, 0 controlled stops, within the true limits" python3 -c "
import json; s = json.load(open('$dir/rb$seed.json'))
print('runs', s['runs'], 'reached', s['reached'], 'stops', s['stops'], 'time ratio mean', s['time_ratio_mean'],
      'worst limit ratio', s['worst_limit_ratio'])
assert s['runs'] == 56 and s['reached'] == 56 and s['stops'] == 0 and s['worst_limit_ratio'] < 1, s"
done
echo "mismatched truth: $passes passed, $failures failed"
test "$failures" -eq 0
