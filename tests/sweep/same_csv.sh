#!/bin/sh
# same_csv.sh UNDULAB HAVE_MPI: one small grid written by a serial run, a threaded run,
# a resumed run (from a truncated file with a half-written last line) and, if built
# with MPI, `mpirun -np 2`: every file must be byte-identical to the serial one.
# Exits 77 (skip) at the MPI step if MPI was not built, after the other checks pass.
set -eu
U=$1
MPI=$2
D=$(mktemp -d)
trap 'rm -rf "$D"' EXIT
A="--set environment.kind=viscous --vary body.length=0.1:1:5 --vary body.damping=0,0.5 --vary run.max_steps=2,50000000 --quiet"
"$U" sweep $A --threads 1 --out "$D/serial.csv"
# the comment lines of the plan and version (issue 17), then the header and 20 rows
c=$(grep -c '^#' "$D/serial.csv")
[ "$c" -ge 5 ] && head -1 "$D/serial.csv" | grep -q '^# undulab sweep: undulab ' ||
  { echo "no provenance comment lines"; head -3 "$D/serial.csv"; exit 1; }
grep -q '^# vary: body.length = 0.1, ' "$D/serial.csv" || { echo "no vary line"; exit 1; }
n=$(wc -l < "$D/serial.csv")
[ "$n" -eq $((21 + c)) ] || { echo "expected $((21 + c)) lines, got $n"; exit 1; }
grep -q ',failed,' "$D/serial.csv" || { echo "no failed point recorded"; exit 1; }
"$U" sweep $A --threads 2 --out "$D/threads.csv"
cmp "$D/serial.csv" "$D/threads.csv"
"$U" sweep $A --threads 2 > "$D/stdout.csv"
cmp "$D/serial.csv" "$D/stdout.csv"
# resume: header + rows 1-3 and 9, then half of a row
head -$((4 + c)) "$D/serial.csv" > "$D/resume.csv"
sed -n $((10 + c))p "$D/serial.csv" >> "$D/resume.csv"
sed -n $((11 + c))p "$D/serial.csv" | cut -c1-30 | tr -d '\n' >> "$D/resume.csv"
"$U" sweep $A --threads 2 --out "$D/resume.csv" --resume
cmp "$D/serial.csv" "$D/resume.csv"
# a file of another sweep is not resumed
if "$U" sweep --set environment.kind=viscous --vary body.mass=1,2 --quiet --out "$D/resume.csv" --resume 2>/dev/null; then
  echo "resumed a file of another sweep"; exit 1
fi
if [ "$MPI" != 1 ]; then echo "MPI not built: skipping the mpirun check"; exit 77; fi
mpirun --allow-run-as-root --oversubscribe -np 2 "$U" sweep $A --out "$D/mpi.csv"
cmp "$D/serial.csv" "$D/mpi.csv"
mpirun --allow-run-as-root --oversubscribe -np 2 "$U" sweep $A > "$D/mpi_stdout.csv"
cmp "$D/serial.csv" "$D/mpi_stdout.csv"
echo "serial, threads, stdout, resume and mpirun -np 2 CSVs are identical"
