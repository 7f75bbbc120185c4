#!/bin/sh
# json_keys.sh JSON_CHECK "KEY..." -- CMD [ARG...]
#
# Runs CMD (which must exit 0 and print one JSON object on stdout), then checks the
# object with JSON_CHECK: strict syntax, every KEY present at top level, and every
# top-level key documented in the output of `CMD --help` (CMD's first two words, e.g.
# "undulab run", are reused for the help).
set -u
check=$1
keys=$2
shift 2
[ "$1" = "--" ] && shift
tmp=$(mktemp -d) || exit 1
trap 'rm -rf "$tmp"' EXIT
"$@" >"$tmp/out" 2>"$tmp/err"
rc=$?
if [ "$rc" != 0 ]; then
  echo "FAIL: exit code $rc"; cat "$tmp/err"; exit 1
fi
"$1" "$2" --help >"$tmp/help" 2>&1 || { echo "FAIL: $1 $2 --help"; exit 1; }
# shellcheck disable=SC2086 # keys is a word list on purpose
"$check" "$tmp/out" --doc "$tmp/help" $keys || { cat "$tmp/out"; exit 1; }
