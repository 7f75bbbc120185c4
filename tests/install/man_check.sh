#!/bin/sh
# man_check.sh UNDULAB MANPAGE: the man page lists every command of `undulab --help` and,
# in that command's section, every option `undulab COMMAND --help` prints; it carries
# the program's version; groff (where installed) formats it without a warning.
# Exits 1 naming what is missing.
set -u
U=$1
M=$2
fail=0
[ -f "$M" ] || { echo "FAIL: no man page $M"; exit 1; }
ASAN_OPTIONS=detect_leaks=0
export ASAN_OPTIONS
# the page as text: roff escapes of the generator undone
page=$(sed -e 's/\\-/-/g' -e 's/\\e/\\/g' -e 's/\\&//g' "$M")
version=$("$U" --version | sed 's/^undulab //')
printf '%s\n' "$page" | grep -q "^\.TH UNDULAB 1 .*undulab $version" || { echo "FAIL: the page is not of version $version"; fail=1; }
for o in --help --version; do
  printf '%s\n' "$page" | grep -q -- "$o" || { echo "FAIL: the page does not mention undulab $o"; fail=1; }
done
cmds=$("$U" --help | sed -n '/^commands:/,/^$/p' | sed -n 's/^  \([a-z][a-z0-9_-]*\)  *.*/\1/p')
[ -n "$cmds" ] || { echo "FAIL: no commands in undulab --help"; exit 1; }
n=0
for c in $cmds; do
  section=$(printf '%s\n' "$page" | awk -v c="$c" '
    /^\.S[HS] / { on = ($0 == ".SS \"undulab " c "\"") ; next } on')
  if [ -z "$section" ]; then
    echo "FAIL: no section for 'undulab $c'"
    fail=1
    continue
  fi
  opts=$("$U" "$c" --help | grep -o -- '--[a-z][a-z0-9-]*' | sort -u)
  for o in $opts; do
    n=$((n + 1))
    printf '%s\n' "$section" | grep -q -- "$o" || { echo "FAIL: undulab $c $o is not in the page"; fail=1; }
  done
done
if command -v groff >/dev/null 2>&1; then
  warn=$(groff -man -Tutf8 -ww -z "$M" 2>&1)
  [ -z "$warn" ] || { echo "FAIL: groff: $warn"; fail=1; }
fi
[ $fail = 0 ] && echo "ok: $(echo $cmds | wc -w) commands, $n options, version $version"
exit $fail
