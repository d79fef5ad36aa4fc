#!/usr/bin/env bash
# The commit-msg hook (.githooks/commit-msg) against messages with known verdicts.
set -uo pipefail
hook="$1/.githooks/commit-msg"
dir="$(mktemp -d)"
trap 'rm -rf "$dir"' EXIT
failures=0
check() {  # check EXPECTED_EXIT MESSAGE
  printf '%b' "$2" > "$dir/msg"
  bash "$hook" "$dir/msg" > /dev/null 2>&1
  local rc=$?
  if [ "$rc" -ne "$1" ]; then
    echo "FAIL: expected exit $1, got $rc for: $2"
    failures=$((failures + 1))
  fi
}
check 0 'world: log each clock restart with its cause\n\nWhy and what was measured.\n'
check 0 'world, planner: pause the reference\n'
check 0 'bridge/dynamixel: read every servo in one sync read\n\nbody\n'
check 0 '# a comment git drops\ndocs: add the install page\n'
check 1 'Log each clock restart with its cause\n'
check 1 'world: the realtime clock restarts are logged with their causes and the missing fingers\n'
check 1 'world: log each restart\nno blank line before this body\n'
check 1 '\n'
check 1 'world:no space after the colon\n'
if [ "$failures" -ne 0 ]; then
  echo "$failures failed"
  exit 1
fi
echo "9 passed, 0 failed"
