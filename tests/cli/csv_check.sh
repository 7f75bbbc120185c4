#!/bin/sh
# csv_check.sh NLINK [stick] -- CMD [ARG...] --trajectory FILE
#
# Runs CMD, which must exit 0 and write the trajectory CSV FILE (the argument after
# --trajectory). Checks the header (t, u1, u2, com_x, com_y, theta_1..theta_N,
# x0,y0..xN,yN, work, diss_friction, diss_damping, energy), that there are at least
# two data rows, that every row has as many fields as the header, that every field
# is a finite number, and that t increases. With "stick": the header ends with
# stick_t_i,stick_n_i per link, those fields are 0 or 1, and both values occur.
set -u
n=$1
shift
stick=0
[ "$1" = "stick" ] && { stick=1; shift; }
[ "$1" = "--" ] && shift
traj=
prev=
for a in "$@"; do
  [ "$prev" = "--trajectory" ] && traj=$a
  prev=$a
done
[ -n "$traj" ] || { echo "usage: no --trajectory FILE in the command"; exit 2; }
rm -f "$traj"
"$@" >/dev/null || { echo "FAIL: command exited $?"; exit 1; }
[ -s "$traj" ] || { echo "FAIL: $traj not written"; exit 1; }
want="t,u1,u2,com_x,com_y"
i=1; while [ "$i" -le "$n" ]; do want="$want,theta_$i"; i=$((i + 1)); done
i=0; while [ "$i" -le "$n" ]; do want="$want,x$i,y$i"; i=$((i + 1)); done
want="$want,work,diss_friction,diss_damping,energy"
if [ "$stick" = 1 ]; then
  i=1; while [ "$i" -le "$n" ]; do want="$want,stick_t_$i,stick_n_$i"; i=$((i + 1)); done
fi
got=$(head -n 1 "$traj")
[ "$got" = "$want" ] || { echo "FAIL: header"; echo " got: $got"; echo "want: $want"; exit 1; }
awk -F, -v stick="$stick" -v n="$n" 'NR == 1 { nf = NF; next }
  NF != nf { printf "FAIL: line %d has %d fields, header %d\n", NR, NF, nf; bad = 1; exit }
  {
    for (i = 1; i <= NF; i++)
      if ($i !~ /^-?[0-9]+(\.[0-9]+)?([eE][-+]?[0-9]+)?$/) { printf "FAIL: line %d field %d: %s\n", NR, i, $i; bad = 1; exit }
    if (NR > 2 && $1 + 0 <= t + 0) { printf "FAIL: line %d: t does not increase\n", NR; bad = 1; exit }
    t = $1; rows++
    if (stick) for (i = NF - 2 * n + 1; i <= NF; i++) {
      if ($i != "0" && $i != "1") { printf "FAIL: line %d stick field %d: %s\n", NR, i, $i; bad = 1; exit }
      seen[$i] = 1
    }
  }
  END { if (bad) exit 1; if (rows < 2) { print "FAIL: fewer than 2 rows"; exit 1 }
        if (stick && !(seen["0"] && seen["1"])) { print "FAIL: stick columns never change"; exit 1 }
        printf "ok: %d rows of %d fields\n", rows, nf }' "$traj"
rc=$?
rm -f "$traj"
exit $rc
