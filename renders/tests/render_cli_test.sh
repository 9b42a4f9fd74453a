#!/usr/bin/env bash
# `twin render` as a user meets it: the pose stills with their index, an MP4 of a
# short recording, and a one-line error with a non-zero exit for bad input.
#   render_cli_test.sh TWIN CHECK_SH
set -u
twin="$1"
source "$2"
dir="$(mktemp -d)"
trap 'rm -rf "$dir"' EXIT
small=(--width 160 --height 120)

# Every thesis pose of every axis: 7 axes x 4 poses, and an index naming them all.
"$twin" render --poses --out "$dir/poses" "${small[@]}" --json > "$dir/poses.json"
check "poses: exit 0" test $? -eq 0
check "poses: 28 PNGs" test "$(ls "$dir/poses" | grep -c '\.png$')" -eq 28
check "poses: A1_transp.png" test -s "$dir/poses/A1_transp.png"
check "poses: E1_conf2.png" test -s "$dir/poses/E1_conf2.png"
check "poses: index.json lists every still" python3 -c "
import json, os, sys
index = json.load(open('$dir/poses/index.json'))
stills = index['stills']
assert len(stills) == 28, len(stills)
assert index['payload_kg'] == 76 and index['camera'] == 'thesis'
for s in stills:
    assert s['file'] == s['axis'] + '_' + s['pose'] + '.png', s
    assert os.path.getsize(os.path.join('$dir/poses', s['file'])) > 0, s
"
check "poses: PNG has the asked size" python3 -c "
import struct
with open('$dir/poses/A2_conf1.png', 'rb') as f:
    head = f.read(24)
assert head[:8] == b'\x89PNG\r\n\x1a\n'
assert struct.unpack('>II', head[16:24]) == (160, 120)
"
check "poses: --json is one line" test "$(wc -l < "$dir/poses.json")" -eq 1
check "poses: no temporary left" bash -c "! ls -a '$dir/poses' | grep -q tmp"

# A short motion (A6 over 20 deg and back), as frames and as an MP4.
"$twin" record --joint A6 --pose transp --payload 6 --start 0 --target 20 --out "$dir/rec.csv" > /dev/null
check "record: a recording" test -s "$dir/rec.csv"
"$twin" render --recording "$dir/rec.csv" --camera side --path "${small[@]}" --mp4 "$dir/clip.mp4" \
  --out "$dir/frames" --json > "$dir/clip.json"
check "mp4: exit 0" test $? -eq 0
check "mp4: the file exists and is not empty" test -s "$dir/clip.mp4"
check "mp4: no temporary left" bash -c "! ls -a '$dir' | grep -q tmp"
check "mp4: frames written as PNGs" test -s "$dir/frames/frame_00000.png"
check "mp4: as many PNGs as frames" python3 -c "
import json, os
s = json.load(open('$dir/clip.json'))
assert s['every'] == 10 and s['fps'] == 25, s
assert len([f for f in os.listdir('$dir/frames') if f.endswith('.png')]) == s['frames'] > 0, s
"

refused() {  # refused NAME EXPECTED_WORD ARGS...
  fails_in_one_line "$1" "$2" "$twin" "${@:3}"
}
refused "bad camera" "--camera" render --poses --camera front --out "$dir/bad"
check "bad camera: nothing written" test ! -e "$dir/bad"
refused "no input" "--recording" render --out "$dir/bad"
refused "both inputs" "--poses" render --poses --recording "$dir/rec.csv" --out "$dir/bad"
refused "missing recording" "missing.csv" render --recording "$dir/missing.csv" --out "$dir/bad"
printf '# twin-recording 1\ntime_s,A1\n0,x\n' > "$dir/broken.csv"
refused "malformed recording" "broken.csv" render --recording "$dir/broken.csv" --out "$dir/bad"
refused "recording without an output" "--mp4" render --recording "$dir/rec.csv"
refused "odd size for an MP4" "--width" render --recording "$dir/rec.csv" --width 161 --height 120 --mp4 "$dir/odd.mp4"
check "odd size: no MP4" test ! -e "$dir/odd.mp4"
refused "tiny picture" "--width" render --poses --width 4 --out "$dir/bad"
refused "bad --every" "--every" render --recording "$dir/rec.csv" --every -1 --out "$dir/bad"
refused "bad payload" "--payload" render --poses --payload 300 --out "$dir/bad"
mkdir -p "$dir/blocked.mp4"
refused "unwritable MP4" "blocked.mp4" render --recording "$dir/rec.csv" "${small[@]}" --mp4 "$dir/blocked.mp4"

echo "render_cli_test: $passes passed, $failures failed"
test "$failures" -eq 0
