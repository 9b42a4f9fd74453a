# Sourced by the shell tests: check NAME CONDITION... counts a pass or prints FAIL.
failures=0
passes=0
check() {
  local name="$1"; shift
  if "$@"; then passes=$((passes + 1)); else echo "FAIL: $name"; failures=$((failures + 1)); fi
}
# fails_in_one_line NAME WORD COMMAND...: COMMAND exits non-zero and says why in
# exactly one line on stderr, naming WORD (the field or file). Uses $dir.
fails_in_one_line() {
  local name="$1" word="$2"; shift 2
  "$@" > /dev/null 2> "$dir/err"
  local rc=$?
  check "$name: non-zero exit" test "$rc" -ne 0
  check "$name: one line" test "$(wc -l < "$dir/err")" -eq 1
  check "$name: names '$word'" grep -q -- "$word" "$dir/err"
}
# field FILE KEY: a top-level JSON value of a summary file.
field() {
  python3 -c "import json,sys; print(json.load(open(sys.argv[1]))[sys.argv[2]])" "$1" "$2"
}
