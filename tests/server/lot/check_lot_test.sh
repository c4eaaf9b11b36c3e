#!/usr/bin/env bash
# Runs valet-server the way an operator would. Usage: check_lot_test.sh SERVER LOTS_DIR CASE
set -euo pipefail
server=$1 lots=$2 case=$3
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; echo "--- stdout"; cat "$tmp/out"; echo "--- stderr"; cat "$tmp/err"; exit 1; }
run() { set +e; "$server" "$@" >"$tmp/out" 2>"$tmp/err"; rc=$?; set -e; }

case $case in
  bundled)
    run --check-lot --lot "$lots/seed-16.toml"
    [ "$rc" -eq 0 ] || fail "exit $rc, expected 0"
    grep -q "16 vertices" "$tmp/out" || fail "summary does not mention 16 vertices"
    ;;
  default-lot)
    run --check-lot
    [ "$rc" -eq 0 ] || fail "exit $rc, expected 0"
    grep -q "lot seed-16: 16 vertices" "$tmp/out" || fail "default lot is not seed-16"
    ;;
  broken-graph)
    printf 'graph = "broken.graph"\n' >"$tmp/broken.toml"
    printf '2\n10;10\n20;oops\n1;2\n2;1\n' >"$tmp/broken.graph"
    run --check-lot --lot "$tmp/broken.toml"
    [ "$rc" -eq 1 ] || fail "exit $rc, expected 1"
    grep -qF "$tmp/broken.graph:3: expected a number for Y, found 'oops'" "$tmp/err" || fail "error does not name file and line"
    ;;
  broken-toml)
    cp "$lots/seed-16.graph" "$tmp/"
    printf 'graph = "seed-16.graph"\n[policy]\nbattery_low = 2\n' >"$tmp/broken.toml"
    run --check-lot --lot "$tmp/broken.toml"
    [ "$rc" -eq 1 ] || fail "exit $rc, expected 1"
    grep -qF "$tmp/broken.toml:3: [policy] battery_low must be in 0..1, found 2" "$tmp/err" || fail "error does not name file and line"
    ;;
  *) echo "unknown case $case"; exit 2 ;;
esac
