#!/bin/sh
# lean_start.sh UNDULAB SCENES [FULL]: the commands that run the native engine load none of
# Bullet, OSMesa/LLVM, FFmpeg, PLplot, Cairo or MPI (the dynamic loader's list of the
# libraries it opens, LD_DEBUG=libs). The static front end UNDULAB loads nothing at all
# (and does not hand these over: tests/cli/front_end.sh); FULL, the full program, is
# checked the same way when given. Exits 1 naming the command and the library.
set -u
S=$2
heavy='libBullet|libLinearMath|libOSMesa|libLLVM|libgallium|libav(codec|format|util)|libswscale|libplplot|libcairo|libmpi|libopen-pal|libpng|undulab-render|undulab-figure|libul_(bullet|render|figure|mpi)'
fail=0
check() {
  out=$(LD_DEBUG=libs "$@" 2>&1 >/dev/null | grep -E 'calling init: ' | sed 's/.*calling init: //')
  bad=$(printf '%s\n' "$out" | grep -E "$heavy")
  n=$(printf '%s\n' "$out" | grep -c .)
  if [ -n "$bad" ]; then
    echo "FAIL: $* loads: $bad"
    fail=1
  else
    echo "ok: $* ($n libraries)"
  fi
}
for U in "$1" ${3:+"$3"}; do
  check "$U" run --set run.end=0.01 --quiet
  check "$U" --help
  check "$U" run --help
  check "$U" run --json --quiet --set run.end=0.01 "$S/base_viscous.ini"
  check "$U" sweep --set environment.kind=viscous --set run.end=0.1 --vary body.length=0.3,0.5 --quiet
  check "$U" compare "$S/base_viscous.ini" --engines native --set run.end=0.1
  check "$U" bench --help
done
exit $fail
