#!/bin/sh
# outputs.sh UNDULAB SCENES TMPDIR [COMMAND] -- every output of undulab (or of COMMAND: run,
# sweep, compare, optimize, render, figure), failed on purpose:
#   /dev/full            a full disk (writes fail with ENOSPC; the target is a device, written
#                        in place, never replaced)
#   DIR/file/out         an unwritable folder that stays unwritable for root (its "parent" is a
#                        regular file: ENOTDIR)
#   >&-                  a closed stdout
#   ulimit -f            a file-size limit (SIGXFSZ ignored: writes fail with EFBIG), so a
#                        regular file fills up mid-write: the final name must keep its old bytes
# Each must exit non-zero (2: cannot create, 3: write failed) with a message naming the file,
# and leave no file (and no temporary file) under the final name.
U=$1
S=$2
ONLY=${4:-}
T=$3/hardening_outputs${ONLY:+_$ONLY}
want() { [ -z "$ONLY" ] || [ "$ONLY" = "$1" ]; }
rm -rf "$T"
mkdir -p "$T"
# temporary files for device targets (/dev/full) go to $TMPDIR: here, to be checked
export TMPDIR="$T/tmpdir"
mkdir -p "$TMPDIR"
: >"$T/file" # a regular file: "$T/file/x" can never be created, not even by root
# /dev/full under the names the commands want (.png, .mp4, ...): written in place, not replaced
for ext in png svg pdf mp4; do ln -s /dev/full "$T/full.$ext"; done
failures=0
fail() {
  echo "FAIL $*" >&2
  failures=$((failures + 1))
}

# expect NAME CODE ERE CMD...: exit CODE, stderr matching ERE, no temporary file left in $T
expect() {
  name=$1 code=$2 ere=$3
  shift 3
  "$@" >"$T.out" 2>"$T.err"
  rc=$?
  if [ "$rc" != "$code" ]; then
    fail "$name: exit $rc, expected $code ($(head -c 400 "$T.err"))"
  elif ! grep -E -q -- "$ere" "$T.err"; then
    fail "$name: stderr does not match '$ere': $(head -c 400 "$T.err")"
  else
    echo "ok   $name: exit $rc: $(head -n 1 "$T.err")"
  fi
  left=$(find "$T" -name '*.tmp.*' 2>/dev/null)
  [ -z "$left" ] || fail "$name: temporary files left: $left"
  rm -f $left
}

# the same with stdout closed
closed() {
  name=$1 code=$2 ere=$3
  shift 3
  "$@" >&- 2>"$T.err"
  rc=$?
  if [ "$rc" != "$code" ] || ! grep -E -q -- "$ere" "$T.err"; then
    fail "$name: exit $rc (expected $code), stderr: $(head -c 400 "$T.err")"
  else
    echo "ok   $name: exit $rc: $(head -n 1 "$T.err")"
  fi
}

# limited NAME BLOCKS CMD...: the command run under `ulimit -f BLOCKS` (512-byte blocks)
limited() {
  blocks=$1
  shift
  (
    trap '' XFSZ
    ulimit -f "$blocks"
    exec "$@" >/dev/null # (stdout, a file, would be limited too)
  )
}

# old FILE: puts known bytes in FILE; same_old FILE NAME: they are still there
old() { echo "old bytes" >"$1"; }
same_old() {
  [ "$(cat "$1" 2>/dev/null)" = "old bytes" ] || fail "$2: $1 lost its old bytes (a truncated file under the final name)"
}

R="$S/base_viscous.ini --set run.end=0.5"

# ---- run: stdout (table, JSON), --trajectory -----------------------------------------------------
if want run; then
expect run_table_full 3 "undulab run: cannot write to stdout: No space left" sh -c "exec \"$U\" run $R >/dev/full"
expect run_json_full 3 "undulab run: cannot write to stdout: No space left" sh -c "exec \"$U\" run $R --json >/dev/full"
closed run_table_closed 3 "undulab run: cannot write to stdout: Bad file descriptor" "$U" run $R
closed run_json_closed 3 "undulab run: cannot write to stdout" "$U" run $R --json
expect run_trajectory_full 3 "cannot write trajectory '/dev/full': .*No space left" "$U" run $R --trajectory /dev/full
expect run_trajectory_unwritable 2 "cannot write trajectory '$T/file/t.csv': Not a directory" \
  "$U" run $R --trajectory "$T/file/t.csv"
old "$T/t.csv"
expect run_trajectory_limit 3 "cannot write trajectory '$T/t.csv'.*File too large" \
  limited 4 "$U" run $R --trajectory "$T/t.csv"
same_old "$T/t.csv" run_trajectory_limit
# closed stdout with a trajectory: the trajectory must not receive the table
closed run_trajectory_closed_stdout 3 "cannot write to stdout" "$U" run $R --trajectory "$T/t2.csv"
head -n 1 "$T/t2.csv" | grep -q '^t,u1,u2,' || fail "run_trajectory_closed_stdout: $T/t2.csv is not a trajectory"
rm -f "$T/t.csv" "$T/t2.csv"
fi

# ---- sweep: --out, stdout ----------------------------------------------------------------------------
if want sweep; then
W="$S/base_viscous.ini --set run.end=0.5 --vary body.length=0.1:0.5:4 --threads 1 --quiet"
"$U" sweep $W --out "$T/ref.csv" || fail "sweep: reference run"
expect sweep_out_full 3 "undulab sweep: /dev/full: write error: No space left" "$U" sweep $W --out /dev/full
expect sweep_out_unwritable 2 "undulab sweep: $T/file/s.csv: cannot create: Not a directory" \
  "$U" sweep $W --out "$T/file/s.csv"
expect sweep_stdout_full 3 "undulab sweep: stdout: write error: No space left" sh -c "exec \"$U\" sweep $W >/dev/full"
closed sweep_stdout_closed 3 "undulab sweep: stdout: write error: Bad file descriptor" "$U" sweep $W
# the journal fills up: only whole rows stay, and --resume completes it to the same bytes
expect sweep_out_limit 3 "undulab sweep: $T/s.csv: write error: File too large" \
  limited 2 "$U" sweep $W --out "$T/s.csv"
[ -z "$(tail -c 1 "$T/s.csv" | tr -d '\n')" ] || fail "sweep_out_limit: $T/s.csv ends in half a row"
n1=$(wc -l <"$T/s.csv")
# a resumed journal that fills up again keeps the rows it had and those it added, whole
expect sweep_resume_limit 3 "undulab sweep: $T/s.csv: write error: File too large" \
  limited 3 "$U" sweep $W --out "$T/s.csv" --resume
n2=$(wc -l <"$T/s.csv")
[ "$n2" -gt "$n1" ] || fail "sweep_resume_limit: $n2 lines after resuming, $n1 before"
[ -z "$(tail -c 1 "$T/s.csv" | tr -d '\n')" ] || fail "sweep_resume_limit: $T/s.csv ends in half a row"
"$U" sweep $W --out "$T/s.csv" --resume && cmp -s "$T/s.csv" "$T/ref.csv" ||
  fail "sweep_out_limit: --resume did not complete to the reference bytes"
old "$T/r.csv"
"$U" sweep $W --out "$T/r.csv" --resume 2>/dev/null # not a sweep file: refused, kept
same_old "$T/r.csv" sweep_resume_foreign
rm -f "$T/s.csv" "$T/r.csv"
fi

# ---- compare: --report, stdout ---------------------------------------------------------------------
if want compare; then
C="$S/base_viscous.ini --engines native --no-gates --set run.end=0.5"
expect compare_report_full 3 "undulab compare: cannot write the report: /dev/full: write error: No space left" \
  "$U" compare $C --report /dev/full
expect compare_report_unwritable 2 "cannot write report '$T/file/r.md'" "$U" compare $C --report "$T/file/r.md"
old "$T/r.md"
expect compare_report_limit 3 "cannot write the report.*$T/r\.md" \
  limited 1 "$U" compare $C --report "$T/r.md" --format json
same_old "$T/r.md" compare_report_limit
expect compare_stdout_full 3 "undulab compare: cannot write to stdout: No space left" sh -c "exec \"$U\" compare $C >/dev/full"
closed compare_stdout_closed 3 "undulab compare: cannot write to stdout" "$U" compare $C
rm -f "$T/r.md"
fi

# ---- optimize: --history, stdout -------------------------------------------------------------------
if want optimize; then
O="$S/base_viscous.ini --vary body.mass=0.1:1 --minimize cot --set run.end=0.5 --starts 1 --max-evals 6 --quiet"
expect optimize_history_full 3 "undulab optimize: --history: /dev/full: write error: No space left" \
  "$U" optimize $O --history /dev/full
expect optimize_history_unwritable 2 "undulab optimize: --history $T/file/h.csv: cannot create: Not a directory" \
  "$U" optimize $O --history "$T/file/h.csv"
old "$T/h.csv"
expect optimize_history_limit 3 "--history: $T/h.csv: write error: File too large" \
  limited 1 "$U" optimize $O --history "$T/h.csv"
same_old "$T/h.csv" optimize_history_limit
expect optimize_stdout_full 3 "undulab optimize: cannot write to stdout: No space left" sh -c "exec \"$U\" optimize $O >/dev/full"
closed optimize_stdout_closed 3 "undulab optimize: cannot write to stdout" "$U" optimize $O --json
rm -f "$T/h.csv"
fi

# ---- render: PNG frames, strobe, MP4 ---------------------------------------------------------------
if want render; then
D="$S/base_viscous.ini --to 0.2 --fps 10 --size 64x48 --quiet"
"$U" render $D --strobe "$T/probe.png" >/dev/null 2>"$T.err"
rc=$?
if [ "$rc" = 3 ] && grep -q "built without" "$T.err"; then
  echo "skip render: $(cat "$T.err")"
else
  rm -f "$T/probe.png"
  expect render_strobe_full 3 "undulab render: --strobe $T/full.png: write error: No space left" \
    "$U" render $D --strobe "$T/full.png"
  expect render_strobe_unwritable 2 "--strobe $T/file/s.png" "$U" render $D --strobe "$T/file/s.png"
  old "$T/s.png"
  expect render_strobe_limit 3 "--strobe $T/s.png: write (error|failed)" limited 4 "$U" render $D --strobe "$T/s.png"
  same_old "$T/s.png" render_strobe_limit
  expect render_frames_unwritable 2 "--frames $T/file/fr" "$U" render $D --frames "$T/file/fr"
  expect render_frames_limit 3 "frame_0000.*\\.png: write (error|failed)" \
    limited 8 "$U" render $D --size 320x240 --frames "$T/fr"
  [ ! -e "$T/fr" ] || fail "render_frames_limit: $T/fr left behind"
  closed render_stdout_closed 3 "undulab render: cannot write to stdout" "$U" render $D --strobe "$T/s2.png"
  if "$U" render --help | grep -q "H.264" && ! grep -q "without FFmpeg" "$T.err"; then
    expect render_video_full 3 "undulab render: --video $T/full.mp4: write error: No space left" \
      "$U" render $D --video "$T/full.mp4"
    expect render_video_unwritable 2 "--video $T/file/v.mp4" "$U" render $D --video "$T/file/v.mp4"
    old "$T/v.mp4"
    expect render_video_limit 3 "--video $T/v.mp4" limited 4 "$U" render $D --video "$T/v.mp4"
    same_old "$T/v.mp4" render_video_limit
  fi
  rm -f "$T/s.png" "$T/s2.png" "$T/v.mp4"
fi
fi

# ---- figure: PNG, SVG, PDF ------------------------------------------------------------------------
if want figure; then
F="fig6 --points 2 --set run.end=0.5 --size 400x300 --threads 1 --quiet --data $T/data"
"$U" figure $F --out "$T/f.png" >/dev/null 2>"$T.err"
rc=$?
if [ "$rc" = 3 ] && grep -q "without PLplot" "$T.err"; then
  echo "skip figure: built without PLplot"
elif [ "$rc" != 0 ]; then
  fail "figure: reference run exit $rc: $(cat "$T.err")"
else
  rm -f "$T/f.png"
  for ext in png svg pdf; do
    expect figure_${ext}_full 3 "$T/full.$ext: write error: No space left" "$U" figure $F --out "$T/full.$ext"
  done
  expect figure_unwritable 2 "$T/file" "$U" figure $F --out "$T/file/f.png"
  for ext in png svg pdf; do
    old "$T/f.$ext"
    expect figure_${ext}_limit 3 "undulab figure: $T/f\\.$ext: " limited 2 "$U" figure $F --out "$T/f.$ext"
    same_old "$T/f.$ext" figure_${ext}_limit
    rm -f "$T/f.$ext"
  done
fi
fi

rm -rf "$T" "$T.out" "$T.err"
if [ "$failures" != 0 ]; then
  echo "$failures check(s) failed" >&2
  exit 1
fi
echo "hardening outputs: all checks passed"
exit 0
