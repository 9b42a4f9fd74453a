#!/usr/bin/env bash
# `twin demo`, the main job, end to end into a temporary report folder: the run
# over RSI reached its target without a stop, the same as in process, and every
# file index.html points at is there.
set -u
twin="$1"
dir="$(mktemp -d)"
trap 'rm -rf "$dir"' EXIT
source "$(dirname "$0")/support/check.sh"

"$twin" demo --out "$dir/report" --model "$dir/models" --json > "$dir/demo.json" 2> "$dir/demo.err"
check "demo: exit 0" test $? -eq 0
summary() { python3 -c "import json,sys; d=json.load(open('$dir/demo.json')); print($1)"; }
check "demo: reached over RSI" test "$(summary "d['rsi']['reached']")" = True
check "demo: no controlled stop" test "$(summary "d['robot']['stops']")" = 0
check "demo: no late packet in lock-step" test "$(summary "d['robot']['late_packets']")" = 0
check "demo: the same final state as in process" test "$(summary "d['identical_in_process']")" = True
check "demo: time ratio within 1.05 of the controller's PTP" python3 -c "
import json; r = json.load(open('$dir/demo.json'))['rsi']['time_ratio']; assert 1 <= r <= 1.05, r"
check "demo: some playbacks at the limits stopped, not all" python3 -c "
import json; p = json.load(open('$dir/demo.json'))['playbacks']; assert 0 < p['stopped'] < p['runs'], p"
check "demo: prints the report's path" grep -q "index.html" "$dir/demo.json"
check "demo: shows its progress" grep -q "demo \[7/7\]" "$dir/demo.err"
check "demo: every file index.html links to exists" python3 -c "
import os, re
d = '$dir/report'; html = open(os.path.join(d, 'index.html')).read()
links = re.findall(r'(?:src|href)=\"([^\"]+)\"', html)
missing = [l for l in links if not os.path.isfile(os.path.join(d, l))]
assert len(links) > 30 and not missing, (len(links), missing)"
check "demo: the report says how it was made (command, commit, date)" python3 -c "
import re; h = open('$dir/report/index.html').read()
assert 'twin demo --out' in h and re.search(r'20[0-9][0-9]-[0-9][0-9]-[0-9][0-9] [0-9:]+ UTC', h), 'no command or date'"
check "demo: the absolute times beside the ratio, the measured final error beside the command's" python3 -c "
h = open('$dir/report/index.html').read(); assert ' s against ' in h and 'measured at rest' in h and \"the last command's\" in h"
check "demo: every pose still captioned with its joint values" python3 -c "
import re; h = open('$dir/report/index.html').read()
assert len(re.findall(r'figcaption>A[1-6E] [a-z0-9]+: A1 [-0-9.]+ A2', h)) == 28 or len(re.findall(r'figcaption>[AE][1-6] [a-z0-9]+: A1 ', h)) == 28"
check "demo: an MP4" test -s "$dir/report/motion.mp4"
check "demo: a still of every thesis pose" test "$(ls "$dir/report/poses" | grep -c '\.png$')" -eq 28
check "demo: the plots" test "$(ls "$dir/report/plots" | grep -c '\.png$')" -ge 5

echo "demo: $passes passed, $failures failed"
test "$failures" -eq 0 && test "$passes" -gt 0
