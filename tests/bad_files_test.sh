#!/usr/bin/env bash
# No bad file ends in a silent wrong result: a corrupt recording, URDF or envelope
# is refused in one line naming the file and the field, with a non-zero exit, and
# nothing is written where the command would have written.
set -u
twin="$1"
shipped="$2"  # the shipped models folder: the URDF and its meshes
dir="$(mktemp -d)"
trap 'rm -rf "$dir"' EXIT
source "$(dirname "$0")/support/check.sh"
refused() {  # refused NAME EXPECTED_WORDS ARGS...
  fails_in_one_line "$1" "$2" "$twin" "${@:3}"
}
nothing_at() {  # nothing_at NAME PATH: the command left no file (or folder with files) there
  check "$1: nothing written" bash -c "! test -e '$2' || test -z \"\$(find '$2' -type f)\""
}

# --- recordings ---
"$twin" record --joint A1 --pose shorter --payload 6 --out "$dir/good.csv" > /dev/null 2>&1
check "the test's recording" test -s "$dir/good.csv"
# A1 = 1e308 on one sample line (the 20th of the file).
awk -F, 'BEGIN{OFS=","} NR==20{$2="1e308"} {print}' "$dir/good.csv" > "$dir/huge.csv"
refused "derive: A1 = 1e308" "huge.csv:20: A1: 1e+308" derive --in "$dir/huge.csv" --out "$dir/huge_profile.csv"
nothing_at "derive: A1 = 1e308" "$dir/huge_profile.csv"
mkdir -p "$dir/grid/A1" && cp "$dir/huge.csv" "$dir/grid/A1/huge.csv"
refused "train: a recording with A1 = 1e308" "huge.csv:20: A1: 1e+308" \
  train --data "$dir/grid" --joint A1 --model "$dir/model_huge"
nothing_at "train: a recording with A1 = 1e308" "$dir/model_huge"

# CRLF line ends are an editor's, not an error: read as the LF file is.
sed 's/$/\r/' "$dir/good.csv" > "$dir/crlf.csv"
"$twin" derive --in "$dir/good.csv" --out "$dir/lf_profile.csv" > /dev/null 2>&1
"$twin" derive --in "$dir/crlf.csv" --out "$dir/crlf_profile.csv" > /dev/null 2> "$dir/err"
check "derive: a CRLF recording is read" test "$(tail -n +3 "$dir/crlf_profile.csv" | md5sum)" = \
  "$(tail -n +3 "$dir/lf_profile.csv" | md5sum)"

# A line longer than 64 KiB is refused as soon as it is seen: 1 MB without a newline.
{ echo "# twin-recording 1"; head -c 1000000 /dev/zero | tr '\0' '0'; } > "$dir/long.csv"
refused "derive: a line over 64 KiB" "long.csv:2: line longer than 64 KiB" \
  derive --in "$dir/long.csv" --out "$dir/long_profile.csv"
nothing_at "derive: a line over 64 KiB" "$dir/long_profile.csv"

# --- the URDF (the models folder a user points the twin at) ---
mkdir -p "$dir/cell" && cp -r "$shipped/assets" "$dir/cell/assets"
sed 's|<mass value="232"/>|<mass value="1e308"/>|' "$shipped/kr210_r2700_extra.urdf" > "$dir/cell/kr210_r2700_extra.urdf"
KR210_TWIN_MODELS="$dir/cell" refused "record: a link mass of 1e308" "kr210_r2700_extra.urdf: link .*mass.*got 1e308" \
  record --joint A1 --out "$dir/heavy.csv"
nothing_at "record: a link mass of 1e308" "$dir/heavy.csv"
sed 's|<mass value="232"/>|<mass value="nan"/>|' "$shipped/kr210_r2700_extra.urdf" > "$dir/cell/kr210_r2700_extra.urdf"
KR210_TWIN_MODELS="$dir/cell" refused "record: a link mass of nan, shown as nan" "link .*mass.*got nan" \
  record --joint A1 --out "$dir/nan.csv"
nothing_at "record: a link mass of nan" "$dir/nan.csv"

# --- envelope files ---
"$twin" record-grid --joint E1 --out "$dir/e1grid" > /dev/null 2>&1
"$twin" train --data "$dir/e1grid" --joint E1 --models linear --model "$dir/m" > /dev/null 2>&1
check "the test's envelope" test -s "$dir/m/envelope/E1.json"
plan() { echo plan --joint E1 --pose shorter --payload 76 --model "$1" --data "$dir/e1grid" --recording "$dir/plan_out"; }
"$twin" $(plan "$dir/m") > /dev/null 2>&1
check "plan on the good envelope" test $? -eq 0
rm -rf "$dir/plan_out"
copy_edited() {  # copy_edited NAME FILE PYTHON: a copy of the model whose FILE (JSON, as d) is changed
  rm -rf "$dir/$1" && cp -r "$dir/m" "$dir/$1"
  python3 -c "
import json, sys; p = sys.argv[1]; d = json.load(open(p)); y = d.get('y')
$3
json.dump(d, open(p, 'w'))" "$dir/$1/$2"
}
edited() { copy_edited "$1" envelope/E1.json "$2"; }  # edited NAME PYTHON_ON_D_OR_Y: the E1 envelope
edited fast "for r in y: r[0] = r[0] * 10 if r[0] is not None else None"
refused "plan: envelope velocity peaks x10" "fast/envelope/E1.json: y\[0\] v: the peak .*rated velocity" $(plan "$dir/fast")
nothing_at "plan: envelope velocity peaks x10" "$dir/plan_out"
edited negative "y[0][1] = -abs(y[0][1] or 1)"
refused "plan: a negative peak" "negative/envelope/E1.json: y\[0\] 1/a_accel: " $(plan "$dir/negative")
edited zero_jerk "y[0][3] = 0"
refused "plan: a jerk of 0" "zero_jerk/envelope/E1.json: y\[0\] 1/j: 0 " $(plan "$dir/zero_jerk")
edited huge_jerk "y[0][3] = 1e308"
refused "plan: a jerk of 1e308" "huge_jerk/envelope/E1.json: y\[0\] 1/j: the peak" $(plan "$dir/huge_jerk")
nothing_at "plan: bad envelopes" "$dir/plan_out"
# An envelope must agree with itself: its distance scales are what its motions give,
# its motions lie in the recording ranges, and an uncalibrated one has no factors.
edited scaled "d['scale'][1] *= 2"
refused "plan: an edited distance scale" "scaled/envelope/E1.json: scale start: .*but its motions (x) give" $(plan "$dir/scaled")
edited far_payload "d['x'][0][0] = 1e6"
refused "plan: a training payload of 1e6 kg" "far_payload/envelope/E1.json: x\[0\] payload_kg: 1000000 is outside \[0, 1000\] kg" \
  $(plan "$dir/far_payload")
edited uncalibrated "d['calibrated'] = False; d['conservative_factor'][0] = 0.9"
refused "plan: factors in an uncalibrated envelope" 'uncalibrated/envelope/E1.json: conservative_factor, geometry_steps v: an envelope with "calibrated": false' \
  $(plan "$dir/uncalibrated")
nothing_at "plan: inconsistent envelopes" "$dir/plan_out"

# --- next-sample model files (twin evaluate and the thesis planners load them) ---
evaluate() { echo evaluate --models linear --joint E1 --model "$1" --data "$dir/e1grid"; }
"$twin" $(evaluate "$dir/m") > /dev/null 2>&1
check "evaluate on the good model" test $? -eq 0
model_edited() { copy_edited "$1" linear/E1.json "$2"; }  # model_edited NAME PYTHON_ON_D: the linear E1 model
model_edited neg_scale "d['target_scale'][2] = -1"
refused "evaluate: a negative target scale" "neg_scale/linear/E1.json: target_scale j: -1, expected a finite scale > 0" \
  $(evaluate "$dir/neg_scale")
model_edited margin "d['margin'][0] = 0.5"
refused "evaluate: a margin on a linear model" 'margin/linear/E1.json: alpha, gamma, margin, margin_scale: not 0 in a model of kind "linear"' \
  $(evaluate "$dir/margin")
model_edited gamma "d['gamma'] = 1e9"
refused "evaluate: gamma 1e9" "gamma/linear/E1.json: alpha, gamma: 0, 1e+09, expected" $(evaluate "$dir/gamma")

# --- cell, tool and program files ---
tool='{"mass": 60, "x": 0, "y": 0, "z": 150, "a": 0, "b": 0, "c": 0, "jx": 1.2, "jy": 1.2, "jz": 0.8}'
# A massless tool escapes the load diagram: its own range holds it.
echo "${tool/\"mass\": 60, \"x\": 0/\"mass\": 0, \"x\": 1e308}" > "$dir/far_tool.json"
refused "record: a tool's x = 1e308" "far_tool.json: x: 1e+308 is outside \[-2000, 2000\] mm" \
  record --joint A1 --tool "$dir/far_tool.json" --out "$dir/far.csv"
nothing_at "record: a tool's x = 1e308" "$dir/far.csv"
echo "${tool/\"jz\": 0.8/\"jz\": 1e6}" > "$dir/heavy_tool.json"
refused "record: a tool's jz = 1e6" "heavy_tool.json: jz: 1000000 is outside \[0, 1000\] kg m^2" \
  record --joint A1 --tool "$dir/heavy_tool.json" --out "$dir/heavy_tool.csv"
nothing_at "record: a tool's jz = 1e6" "$dir/heavy_tool.csv"
program() {  # program FILE STEP: a program of one step from the shipped training program's start
  echo "{\"start\": {\"A1\": -184, \"A2\": -139, \"A3\": 125, \"A4\": -180, \"A5\": -120, \"A6\": 30," \
    "\"E1\": -4000}, \"tool\": $tool, \"steps\": [$2]}" > "$1"
}
program "$dir/slow.json" '{"target": {"A1": -120}, "speed": 0.5}'
refused "record --program: a speed of 0.5 %" "slow.json: steps\[0\].speed: 0.5 is outside \[1, 100\] %" \
  record --program "$dir/slow.json" --out "$dir/slow.csv"
nothing_at "record --program: a speed of 0.5 %" "$dir/slow.csv"
program "$dir/far_target.json" '{"target": {"A1": 1e308}}'
refused "record --program: a target A1 = 1e308" "far_target.json: steps\[0\].target.A1: 1e+308 deg is outside" \
  record --program "$dir/far_target.json" --out "$dir/far_target.csv"
nothing_at "record --program: a target A1 = 1e308" "$dir/far_target.csv"
echo '{"link_mass_scale": {"link_2": 1e308}}' > "$dir/bad_cell.json"
refused "record --truth cell: a mass scale of 1e308" "bad_cell.json: link_mass_scale.link_2: .*1e+308" \
  record --joint A1 --truth "cell:$dir/bad_cell.json" --out "$dir/bad_cell.csv"
nothing_at "record --truth cell: a mass scale of 1e308" "$dir/bad_cell.csv"

# --- long lines and big files ---
# 1 MB without a newline: refused at its first 64 KiB by every reader of lines.
head -c 1000000 /dev/zero | tr '\0' '0' > "$dir/long_line"
refused "plot: a line over 64 KiB" "long_line:1: line longer than 64 KiB" \
  plot prediction --in "$dir/long_line" --out "$dir/long.png"
nothing_at "plot: a line over 64 KiB" "$dir/long.png"
refused "import --log: a line over 64 KiB" "long_line:1: line longer than 64 KiB" \
  import --log "$dir/long_line" --payload 6 --out "$dir/long_import.csv"
nothing_at "import --log: a line over 64 KiB" "$dir/long_import.csv"
# A file read whole is refused by its size: a tool file of 5 MB, and a program of
# 1 GB (sparse: refused before a byte of it is read).
{ echo "$tool"; head -c 5000000 /dev/zero | tr '\0' ' '; } > "$dir/big_tool.json"
refused "record: a tool file of 5 MB" "big_tool.json: larger than 4 MiB: not a tool file" \
  record --joint A1 --tool "$dir/big_tool.json" --out "$dir/big_tool.csv"
nothing_at "record: a tool file of 5 MB" "$dir/big_tool.csv"
truncate -s 1G "$dir/big_program.json"
refused "record --program: a program of 1 GB" "big_program.json: larger than 4 MiB: not a program file" \
  record --program "$dir/big_program.json" --out "$dir/big_program.csv"
nothing_at "record --program: a program of 1 GB" "$dir/big_program.csv"

echo "bad_files_test: $passes passed, $failures failed"
test "$failures" -eq 0
