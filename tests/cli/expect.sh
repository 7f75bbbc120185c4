#!/bin/sh
# expect.sh [-o ERE]... [-n] CODE ERE -- CMD [ARG...]
#
# Runs CMD and checks that its exit code is CODE and that its stderr matches the
# extended regular expression ERE (grep -E; an empty ERE skips the check).
#   -o ERE  stdout must match ERE too (repeatable: every pattern must match)
#   -n      stdout must be empty (a failed run prints nothing there)
# On failure prints what differed, the command, and both outputs; exits 1.
set -u
tmp=$(mktemp -d) || exit 1
trap 'rm -rf "$tmp"' EXIT
: >"$tmp/out_res"
empty=0
while [ $# -gt 0 ]; do
  case "$1" in
    -o) printf '%s\n' "$2" >>"$tmp/out_res"; shift 2 ;;
    -n) empty=1; shift ;;
    *) break ;;
  esac
done
if [ $# -lt 3 ]; then
  echo "usage: expect.sh [-o ERE]... [-n] CODE ERE -- CMD [ARG...]" >&2
  exit 2
fi
code=$1
err_re=$2
shift 2
[ "$1" = "--" ] && shift

"$@" >"$tmp/out" 2>"$tmp/err"
rc=$?
fail=0
if [ "$rc" != "$code" ]; then
  echo "FAIL: exit code $rc, expected $code"
  fail=1
fi
if [ -n "$err_re" ] && ! grep -Eq -e "$err_re" "$tmp/err"; then
  echo "FAIL: stderr does not match /$err_re/"
  fail=1
fi
while IFS= read -r re; do
  if ! grep -Eq -e "$re" "$tmp/out"; then
    echo "FAIL: stdout does not match /$re/"
    fail=1
  fi
done <"$tmp/out_res"
if [ "$empty" = 1 ] && [ -s "$tmp/out" ]; then
  echo "FAIL: stdout is not empty"
  fail=1
fi
if [ "$fail" != 0 ]; then
  echo "--- command: $*"
  echo "--- stdout:"; head -c 3000 "$tmp/out"
  echo "--- stderr:"; head -c 3000 "$tmp/err"
else
  echo "ok: exit $rc"; head -c 400 "$tmp/err"
fi
exit "$fail"
