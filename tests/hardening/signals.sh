#!/bin/sh
# signals.sh UNDULAB SCENES TMPDIR MODE [MPI] -- SIGTERM in the middle of long work:
#   sweep_serial, sweep_threads, sweep_mpi   the sweep stops at a row boundary with every
#                                            finished row in --out (exit 143; under mpirun
#                                            the launcher's code), and --resume completes
#                                            the file to the bytes of an uninterrupted run
#   render                                   no file under the final names (frames folder,
#                                            video, strobe), no temporary file, exit 143
#   figure                                   no figure file, no temporary file, exit 143
# Exit 77 (skipped, with the reason) when MPI, OSMesa or PLplot is not built.
U=$1
S=$2
T=$3/hardening_signals_$4
MODE=$4
MPI=${5:-0}
rm -rf "$T"
mkdir -p "$T"
failures=0
fail() {
  echo "FAIL $MODE: $*" >&2
  failures=$((failures + 1))
}
finish() {
  rm -rf "$T"
  if [ "$failures" != 0 ]; then
    echo "$failures check(s) failed" >&2
    exit 1
  fi
  echo "hardening signals $MODE: all checks passed"
  exit 0
}

# wait_for CMD...: until CMD succeeds (20 s at most); 1 if it never did
wait_for() {
  n=0
  while ! "$@" 2>/dev/null; do
    n=$((n + 1))
    [ "$n" -lt 400 ] || return 1
    sleep 0.05
  done
  return 0
}
# lines of a sweep CSV that are not its comment lines (the provenance preamble): header + rows
data_lines() { grep -vc '^#' "$1"; }
rows_at_least() { [ -f "$1" ] && [ "$(data_lines "$1")" -gt "$2" ]; }

case "$MODE" in
sweep_*)
  # 120 points of about 30 ms each (native base_viscous over [0, 20] s): the signal comes
  # after a few rows (under mpirun the launcher forwards it with a delay; over [0, 5] s,
  # about 7 ms a point, every row of the MPI sweep could finish first). 240 points took
  # the ASan build past the 300 s timeout.
  W="$S/base_viscous.ini --set run.end=20 --vary body.length=0.1:0.5:120 --quiet"
  "$U" sweep $W --threads 1 --out "$T/ref.csv" || fail "the reference sweep failed"
  case "$MODE" in
  sweep_serial) RUN="$U sweep $W --threads 1" ;;
  sweep_threads) RUN="$U sweep $W --threads 2" ;;
  sweep_mpi)
    if [ "$MPI" != 1 ] || ! command -v mpirun >/dev/null 2>&1; then
      echo "skipped: MPI not built or mpirun not found (SIGTERM under mpirun not tested)"
      rm -rf "$T"
      exit 77
    fi
    RUN="mpirun --allow-run-as-root --oversubscribe -np 2 $U sweep $W"
    ;;
  esac
  $RUN --out "$T/int.csv" 2>"$T/err" &
  pid=$!
  wait_for rows_at_least "$T/int.csv" 3 || fail "no rows appeared within 20 s"
  kill -TERM "$pid"
  wait "$pid"
  rc=$?
  total=$(($(data_lines "$T/ref.csv") - 1))
  kept=$(($(data_lines "$T/int.csv") - 1))
  echo "SIGTERM after 3 rows: exit $rc, $kept of $total rows on disk; stderr: $(head -n 2 "$T/err" | tr '\n' ' ')"
  if [ "$MODE" != sweep_mpi ]; then
    [ "$rc" = 143 ] || fail "exit $rc, expected 143 (128 + SIGTERM)"
    grep -q "interrupted by SIGTERM" "$T/err" || fail "no 'interrupted by SIGTERM' message"
  fi
  [ "$kept" -ge 3 ] || fail "only $kept rows kept (at least 3 were on disk before the signal)"
  [ "$kept" -lt "$total" ] || fail "the sweep finished before the signal (make the grid longer)"
  [ -z "$(tail -c 1 "$T/int.csv" | tr -d '\n')" ] || fail "the file ends in half a row"
  $RUN --out "$T/int.csv" --resume 2>"$T/err2" || fail "--resume failed: $(cat "$T/err2")"
  if cmp -s "$T/int.csv" "$T/ref.csv"; then
    echo "--resume after SIGTERM: identical to the uninterrupted run ($total rows)"
  else
    fail "--resume after SIGTERM differs from the uninterrupted run"
  fi
  ;;
render)
  "$U" render "$S/base_viscous.ini" --to 0.1 --fps 10 --size 64x48 --strobe "$T/probe.png" --quiet \
    >/dev/null 2>"$T/err"
  if [ $? != 0 ] && grep -q "built without" "$T/err"; then
    echo "skipped: $(cat "$T/err")"
    rm -rf "$T"
    exit 77
  fi
  rm -f "$T/probe.png"
  video=""
  "$U" render --help | grep -q "H.264" && video="--video $T/v.mp4"
  # 8 s at 30 fps, 640x360: frames, the video and the strobe, stopped after a few frames
  "$U" render "$S/base_viscous.ini" --to 8 --size 640x360 --frames "$T/fr" $video \
    --strobe "$T/s.png" --quiet >/dev/null 2>"$T/err" &
  pid=$!
  wait_for [ -e "$T/fr/frame_000003.png" ] || fail "no frames appeared within 20 s"
  kill -TERM "$pid"
  wait "$pid"
  rc=$?
  echo "SIGTERM mid-render: exit $rc; stderr: $(tr '\n' ' ' <"$T/err")"
  [ "$rc" = 143 ] || fail "exit $rc, expected 143"
  grep -q "interrupted by SIGTERM" "$T/err" || fail "no 'interrupted by SIGTERM' message"
  for f in "$T/fr" "$T/v.mp4" "$T/s.png"; do
    [ ! -e "$f" ] || fail "$f exists after the interrupt"
  done
  left=$(find "$T" -name '*tmp*')
  [ -z "$left" ] || fail "temporary files left: $left"
  ;;
figure)
  # 4 panels of 6 x 3 points, 1 s runs: stopped while the first panel's sweep runs
  F="fig6 --points 6 --set run.end=1 --size 400x300 --threads 1 --data $T/data"
  "$U" figure --list >/dev/null 2>&1 || {
    echo "skipped: no figure command"
    exit 77
  }
  "$U" figure $F --out "$T/f.png" >/dev/null 2>"$T/err" &
  pid=$!
  cached_rows() { [ "$(cat "$T"/data/*.csv 2>/dev/null | wc -l)" -gt 3 ]; }
  wait_for cached_rows || fail "no sweep rows appeared within 20 s"
  kill -TERM "$pid"
  wait "$pid"
  rc=$?
  if [ "$rc" = 3 ] && grep -q "without PLplot" "$T/err"; then
    echo "skipped: built without PLplot"
    rm -rf "$T"
    exit 77
  fi
  echo "SIGTERM mid-figure: exit $rc, $(cat "$T"/data/*.csv | wc -l) cached lines; stderr: $(tr '\n' ' ' <"$T/err")"
  [ "$rc" = 143 ] || fail "exit $rc, expected 143"
  grep -q "interrupted by SIGTERM" "$T/err" || fail "no 'interrupted by SIGTERM' message"
  [ ! -e "$T/f.png" ] || fail "$T/f.png exists after the interrupt"
  left=$(find "$T" -name '*.tmp.*')
  [ -z "$left" ] || fail "temporary files left: $left"
  ;;
*)
  echo "unknown mode $MODE" >&2
  exit 2
  ;;
esac
finish
