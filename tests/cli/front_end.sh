#!/bin/sh
# front_end.sh UNDULAB FULL SCENES STATIC: the two programs (README "Start-up and modules").
# UNDULAB is the front end (build/undulab), FULL the full program (build/lib/undulab-full),
# STATIC 1 if the front end is linked statically (not under the sanitizers).
#   1. the front end is a static executable (no PT_INTERP; ldd: not a dynamic executable);
#   2. the help texts are the full program's, byte for byte;
#   3. (strace) the commands that need no module run in the front end (one execve); a
#      Bullet run, render --help, figure --help, optimize --help hand over to FULL (a second
#      execve, of FULL, with the same argv) and print what FULL prints run directly;
#   4. a front end without its full program: the native commands work, the others exit 3
#      naming the file looked for, nothing on stdout.
# Exits 1 after the first failed check, saying which.
set -u
U=$1
FULL=$2
S=$3
STATIC=$4
LIB=$(dirname "$FULL")
D=$(mktemp -d)
trap 'rm -rf "$D"' EXIT
fail=0
bad() { echo "FAIL: $*"; fail=1; }

# ---- 1. static -----------------------------------------------------------------------------
if [ "$STATIC" = 1 ]; then
  if readelf -l "$U" | grep -q INTERP; then bad "$U has a PT_INTERP (not static)"; else echo "ok: no PT_INTERP"; fi
  case "$(ldd "$U" 2>&1)" in
    *"not a dynamic executable"*) echo "ok: ldd: not a dynamic executable" ;;
    *) bad "ldd $U: $(ldd "$U" 2>&1 | head -3)" ;;
  esac
else
  echo "(front end linked dynamically in this build: the static checks are skipped)"
fi

# ---- 2. the same help texts ------------------------------------------------------------------
for c in "--help" "run --help" "sweep --help" "compare --help" "bench --help"; do
  # shellcheck disable=SC2086
  "$U" $c >"$D/front" 2>&1
  # shellcheck disable=SC2086
  "$FULL" $c >"$D/full" 2>&1
  if cmp -s "$D/front" "$D/full"; then echo "ok: undulab $c = undulab-full $c"; else bad "undulab $c differs from undulab-full's"; fi
done

# ---- 3. who runs what --------------------------------------------------------------------------
# the programs a command execve's after the first, one a line
execs() {
  strace -f -qq -e trace=execve -o "$D/trace" "$@" >/dev/null 2>&1
  sed -n 's/^[0-9]* *execve("\([^"]*\)".*= 0$/\1/p' "$D/trace" | sed 1d
}
full_canon=$(readlink -f "$FULL")
if command -v strace >/dev/null 2>&1 && strace -f -qq -o /dev/null true 2>/dev/null; then
  while read -r c; do
    # shellcheck disable=SC2086
    got=$(execs "$U" $c)
    if [ -n "$got" ]; then bad "undulab $c executed $got"; else echo "ok: undulab $c: one execve"; fi
  done <<EOF
run --set run.end=0.01 --quiet
--help
run --help
run $S/base_viscous.ini --json --quiet --set run.end=0.1
sweep --set environment.kind=viscous --set run.end=0.1 --vary body.length=0.3,0.5 --quiet
compare $S/base_viscous.ini --engines native --set run.end=0.1 --no-gates
bench --help
EOF
  hand="render --help|figure --help|optimize --help"
  [ -e "$LIB/undulab-render.so" ] || hand=$(echo "$hand" | sed 's/render --help|//')
  [ -e "$LIB/undulab-figure.so" ] || hand=$(echo "$hand" | sed 's/figure --help|//')
  if [ -e "$LIB/libul_bullet.so.0" ]; then
    hand="$hand|run $S/base_dry.ini --engine bullet --json --quiet --set run.end=0.1"
    hand="$hand|compare $S/base_viscous.ini --set run.end=0.2 --format json"
  fi
  echo "$hand" | tr '|' '\n' >"$D/hand"
  while read -r c; do
    # shellcheck disable=SC2086
    got=$(execs "$U" $c)
    if [ "$got" != "$full_canon" ]; then
      bad "undulab $c: executed '$got', not $full_canon"
      continue
    fi
    # the same argv, argv[0] included
    argv=$(sed -n '2s/^[0-9]* *execve("[^"]*", \(\[[^]]*\]\).*/\1/p' "$D/trace")
    argv1=$(sed -n '1s/^[0-9]* *execve("[^"]*", \(\[[^]]*\]\).*/\1/p' "$D/trace")
    [ "$argv" = "$argv1" ] || bad "undulab $c: argv $argv1 became $argv"
    # shellcheck disable=SC2086
    "$U" $c >"$D/front" 2>&1
    r1=$?
    # shellcheck disable=SC2086
    "$FULL" $c >"$D/full" 2>&1
    r2=$?
    if [ "$r1" = "$r2" ] && cmp -s "$D/front" "$D/full"; then
      echo "ok: undulab $c: handed over, same output and exit code ($r1)"
    else
      bad "undulab $c: exit $r1 and output differ from undulab-full's (exit $r2)"
    fi
  done <"$D/hand"
else
  echo "(strace not usable here: the execve checks are skipped)"
fi

# ---- 4. no full program --------------------------------------------------------------------
mkdir "$D/alone"
cp "$U" "$D/alone/undulab"
A=$D/alone/undulab
expect() { # CODE ERE CMD...
  code=$1
  ere=$2
  shift 2
  "$@" >"$D/out" 2>"$D/err"
  rc=$?
  if [ "$rc" != "$code" ] || ! grep -Eq -e "$ere" "$D/err" "$D/out"; then
    bad "$* -> exit $rc (expected $code), stderr: $(head -3 "$D/err")"
  elif [ "$code" = 3 ] && [ -s "$D/out" ]; then
    bad "$* printed on stdout"
  else
    echo "ok: $* -> $rc"
  fi
}
missing="full program that does is missing: no $D/alone/lib/undulab-full nor .*/undulab-full"
expect 0 "speed" "$A" run --set run.end=0.01
expect 0 "commands:" "$A" --help
expect 0 "native" "$A" run --help
expect 0 "index" "$A" sweep --set environment.kind=viscous --set run.end=0.1 --vary body.length=0.3,0.5 --quiet
expect 3 "undulab render: this command is not available: module undulab-render.so: .*$missing" "$A" render --help
expect 3 "undulab optimize: this command is not available: .*$missing" "$A" optimize --help
expect 3 "MPI is not available: .*$missing" env OMPI_COMM_WORLD_SIZE=1 "$A" sweep --vary body.length=0.3,0.5 --quiet
if [ -e "$LIB/libul_bullet.so.0" ]; then
  expect 3 "engine 'bullet' is not available: module libul_bullet.so.0: .*$missing" "$A" run --engine bullet --set run.end=0.1
  expect 3 "$missing" "$A" sweep --engines native,bullet --vary body.length=0.3,0.5 --quiet
  expect 3 "$missing" "$A" compare "$S/base_viscous.ini" --set run.end=0.1 --report "$D/alone/report.md"
  [ ! -e "$D/alone/report.md" ] || bad "compare without the full program created its report"
fi
exit $fail
