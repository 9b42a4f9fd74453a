#!/usr/bin/env bash
# A cell the learner was not built from: one random cell at spread 0.15 (masses,
# inertias, armature, effort share, gravity credit, counterbalance, torque-speed
# derating and tool-data errors all off nominal), its grid recorded under it, the
# envelope trained with the nominal model, safe-brake on learned bounds over the
# test split: no controlled stop, and no command over the true limits.
set -u
twin="$1"
dir="$(mktemp -d)"
trap 'rm -rf "$dir"' EXIT
source "$(dirname "$0")/support/check.sh"
"$twin" robustness --cells 1 --seed 1 --spread 0.15 --splits test --out "$dir/rb" --json > "$dir/rb.json" 2> /dev/null
check "mismatched truth: the sweep ran" test -s "$dir/rb.json"
check "mismatched truth: every run reached, 0 controlled stops, within the true limits" python3 -c "
import json; s = json.load(open('$dir/rb.json'))
print('runs', s['runs'], 'reached', s['reached'], 'stops', s['stops'], 'time ratio mean', s['time_ratio_mean'],
      'worst limit ratio', s['worst_limit_ratio'])
assert s['runs'] == 56 and s['reached'] == 56 and s['stops'] == 0 and s['worst_limit_ratio'] < 1, s"
echo "mismatched truth: $passes passed, $failures failed"
test "$failures" -eq 0
