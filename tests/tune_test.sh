#!/usr/bin/env bash
# twin tune as a user meets it: a small sweep, the same sweep in three shards run
# by GNU parallel through the shipped recipe and merged (exactly the unsharded
# files), a resumed sweep that runs nothing again, and one-line errors.
set -u
twin="$1"
recipe="$2"
dir="$(mktemp -d)"
trap 'rm -rf "$dir"' EXIT
source "$(dirname "$0")/support/check.sh"

sweep=(--alpha 0,0.02 --gamma 1.5 --joint A1 --pose transp,conf1 --payload 6,76 --seeds 2 --models "$dir/models")
"$twin" tune "${sweep[@]}" --out "$dir/full" --json > "$dir/full.json" 2> /dev/null
check "tune: 16 runs, a row each" test "$(grep -c '^[0-9]' "$dir/full/runs.csv")" -eq 16
check "tune: a row per pair" test "$(grep -c '^0' "$dir/full/pairs.csv")" -eq 2
check "tune: the front plotted" test -s "$dir/full/front.png"
check "tune --json: the recommended pair" python3 -c "
import json; d = json.load(open('$dir/full.json')); r = d['recommended']
assert set(['alpha', 'gamma', 'stop_rate', 'time_ratio']) <= set(r), r
assert r['stop_rate'] == 0 and 1 <= r['time_ratio'] < 1.1, r
assert d['front'] and all('alpha' in p for p in d['front'])"

TWIN="$twin" bash "$recipe" 3 "$dir/sharded" "${sweep[@]}" > /dev/null 2>&1
check "GNU parallel recipe: three shards" test -s "$dir/sharded/shard2/runs.csv"
for f in runs.csv pairs.csv front.csv summary.json tune.json; do
  check "sharded and merged $f is the unsharded one" cmp -s "$dir/full/$f" "$dir/sharded/$f"
done

"$twin" tune --alpha 0 --gamma 0.22 --joint A1 --pose transp --payload 6 --models "$dir/models" --out "$dir/one" > /dev/null 2>&1
check "tune: one pair, none of the thesis's, still plotted" test -s "$dir/one/front.png"

"$twin" tune "${sweep[@]}" --out "$dir/full" > /dev/null 2> "$dir/resume.err"
check "resumed: nothing run again" bash -c "! grep -q 'runs' '$dir/resume.err'"
check "resumed: the same runs" cmp -s "$dir/full/runs.csv" "$dir/sharded/runs.csv"

fails_in_one_line "tune: a bad alpha" "--alpha" "$twin" tune --alpha 0,x --out "$dir/bad"
fails_in_one_line "tune: a bad range" "--gamma" "$twin" tune --gamma 1:0:0.1 --out "$dir/bad"
fails_in_one_line "tune: a bad shard" "--shard" "$twin" tune --shard 3/3 --out "$dir/bad"
fails_in_one_line "tune --merge: a shard missing" "in no shard given" "$twin" tune --merge "$dir/sharded/shard0" "$dir/sharded/shard1" --out "$dir/bad"
fails_in_one_line "tune --merge: a shard twice" "two shards" "$twin" tune --merge "$dir/sharded/shard0" "$dir/sharded/shard0" "$dir/sharded/shard1" "$dir/sharded/shard2" --out "$dir/bad"
fails_in_one_line "tune --merge: not a tune folder" "tune.json" "$twin" tune --merge "$dir/models" --out "$dir/bad"
check "no output for bad inputs" test ! -e "$dir/bad/runs.csv"

echo "tune_test: $passes passed, $failures failed"
[ "$failures" -eq 0 ]
