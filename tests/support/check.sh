# Sourced by the shell tests: check NAME CONDITION... counts a pass or prints FAIL.
failures=0
passes=0
check() {
  local name="$1"; shift
  if "$@"; then passes=$((passes + 1)); else echo "FAIL: $name"; failures=$((failures + 1)); fi
}
