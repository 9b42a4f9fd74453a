#!/usr/bin/env bash
# `twin render` as a user meets it: the pose stills with their index, an MP4 of a
# short recording with its progress on stderr, labels naming every moving axis,
# nothing left behind when stopped or failing mid-way, and a one-line error with
# a non-zero exit for bad input.
#   render_cli_test.sh TWIN CHECK_SH
set -u
twin="$1"
source "$2"
dir="$(mktemp -d)"
trap 'rm -rf "$dir"' EXIT
small=(--width 160 --height 120)

# Every thesis pose of every axis: 7 axes x 4 poses, and an index naming them all.
"$twin" render --poses --out "$dir/poses" "${small[@]}" --json > "$dir/poses.json" 2> "$dir/poses.err"
check "poses: exit 0" test $? -eq 0
check "poses: progress on stderr" grep -q "28/28 pictures into $dir/poses" "$dir/poses.err"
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
  --out "$dir/frames" --json > "$dir/clip.json" 2> "$dir/clip.err"
check "mp4: exit 0" test $? -eq 0
check "mp4: --json is the one line on stdout" test "$(wc -l < "$dir/clip.json")" -eq 1
check "mp4: progress on stderr, frames of total and where" python3 -c "
import json
s = json.load(open('$dir/clip.json'))
err = open('$dir/clip.err').read()
n = s['frames']
assert '1/%d pictures into $dir/frames, $dir/clip.mp4' % n in err, err
assert err.endswith('%d/%d pictures into $dir/frames, $dir/clip.mp4\\n' % (n, n)), err
"
check "mp4: the file exists and is not empty" test -s "$dir/clip.mp4"
check "mp4: no temporary left" bash -c "! ls -a '$dir' | grep -q tmp"
check "mp4: frames written as PNGs" test -s "$dir/frames/frame_00000.png"
check "mp4: as many PNGs as frames" python3 -c "
import json, os
s = json.load(open('$dir/clip.json'))
assert s['every'] == 10 and s['fps'] == 25, s
assert len([f for f in os.listdir('$dir/frames') if f.endswith('.png')]) == s['frames'] > 0, s
"

# A synchronized motion is labelled by every axis that moves, even where the
# recording's header names only the first (as a planned run's does).
"$twin" record --joint A5,A6 --pose transp --payload 6 --start 0,0 --target 30,40 --out "$dir/sync.csv" > /dev/null
sed 's/^# joints: A5,A6$/# joints: A5/' "$dir/sync.csv" > "$dir/sync_first.csv"
for rec in sync sync_first; do
  "$twin" render --recording "$dir/$rec.csv" --every 50 "${small[@]}" --out "$dir/${rec}_frames" --json \
    > "$dir/$rec.json" 2> /dev/null
  check "labels of $rec.csv: both moving axes" python3 -c "
import json
assert json.load(open('$dir/$rec.json'))['axes'] == ['A5', 'A6']
"
done
check "labels of a one-axis motion: that axis" python3 -c "
import json
assert json.load(open('$dir/clip.json'))['axes'] == ['A6']
"

# Stopped mid-way by SIGINT or SIGTERM: a non-zero exit, and nothing the render
# wrote is left (frames, the MP4's temporaries, the folder it made); a folder
# that was there keeps what it held.
set -m  # jobs of a script ignore SIGINT otherwise
mkdir -p "$dir/kept"
echo mine > "$dir/kept/notes.txt"
for run in INT:stopped_int TERM:stopped_term INT:kept; do
  sig=${run%%:*} out="$dir/${run#*:}"
  "$twin" render --recording "$dir/sync.csv" --every 1 "${small[@]}" --out "$out" --mp4 "$out/clip.mp4" \
    > /dev/null 2> "$dir/stopped.err" &
  pid=$!
  for _ in $(seq 600); do [ -e "$out/frame_00002.png" ] && break; sleep 0.05; done
  kill -s "$sig" "$pid"
  wait "$pid" 2> /dev/null  # (job control reports the signal otherwise)
  rc=$?
  check "SIG$sig into ${run#*:}: non-zero exit" test "$rc" -ne 0
  check "SIG$sig into ${run#*:}: says so" grep -q "interrupted after" "$dir/stopped.err"
  if [ "${run#*:}" = kept ]; then
    check "SIG$sig into a folder that was there: only its own file left" test "$(ls -A "$out")" = notes.txt
  else
    check "SIG$sig into ${run#*:}: no folder left" test ! -e "$out"
  fi
done
set +m

# An error mid-way (ffmpeg quits after a few frames) leaves nothing either.
mkdir -p "$dir/bin"
printf '#!/bin/sh\nhead -c 200000 > /dev/null\nexit 1\n' > "$dir/bin/ffmpeg"
chmod +x "$dir/bin/ffmpeg"
PATH="$dir/bin:$PATH" "$twin" render --recording "$dir/sync.csv" --every 1 "${small[@]}" --out "$dir/failed/frames" \
  --mp4 "$dir/failed/clip.mp4" > /dev/null 2> "$dir/failed.err"
check "ffmpeg failing mid-way: non-zero exit" test $? -ne 0
check "ffmpeg failing mid-way: says so" grep -q "ffmpeg" "$dir/failed.err"
check "ffmpeg failing mid-way: no frames, no temporaries, no folder" test ! -e "$dir/failed"
# Its message is the last line of its log, which ends its progress lines in '\r'
# only: 200 KB of them in one "line" still give the message, read from the tail.
printf '#!/bin/sh\nhead -c 200000 > /dev/null\nfor i in $(seq 8000); do printf "frame=%%6d fps=25 q=28.0\\r" $i >&2; done\necho "Conversion failed!" >&2\nexit 1\n' \
  > "$dir/bin/ffmpeg"
PATH="$dir/bin:$PATH" "$twin" render --recording "$dir/sync.csv" --every 1 "${small[@]}" --out "$dir/failed/frames" \
  --mp4 "$dir/failed/clip.mp4" > /dev/null 2> "$dir/failed.err"
check "ffmpeg failing after a long log: its last line quoted" grep -q "Conversion failed!" "$dir/failed.err"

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
