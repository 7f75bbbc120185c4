#!/bin/sh
# test_render_cli.sh UNDULAB TMPDIR -- checks `undulab render` end to end:
# exit codes and messages for bad usage (nothing written), a small render with
# every output (frames at the simulation's sample times, video, strobe, no
# temporary files left), --engine both, and an interrupt (partial outputs removed).
# Exits 77 (skipped) if undulab was built without OSMesa or FreeType.
set -u
U="$1"
T="$2"
rm -rf "$T"
mkdir -p "$T" || exit 1
failures=0

fail() {
  echo "FAIL: $*" >&2
  failures=$((failures + 1))
}

# expect CODE NAME ARGS... : runs undulab render ARGS, checks the exit code and that
# nothing was left in $T.
expect() {
  code="$1"
  name="$2"
  shift 2
  "$U" render "$@" >"$T.out" 2>"$T.err"
  rc=$?
  if [ "$rc" != "$code" ]; then
    fail "$name: exit $rc, expected $code ($(cat "$T.err"))"
  fi
  left=$(ls -A "$T")
  if [ -n "$left" ]; then
    fail "$name: left behind: $left"
    rm -rf "$T"/* "$T"/.[!.]* 2>/dev/null
  fi
}

# expect_msg TEXT NAME : the last command's stderr contains TEXT
expect_msg() {
  if ! grep -q -- "$1" "$T.err"; then
    fail "$2: stderr lacks '$1': $(cat "$T.err")"
  fi
}

# skip if this build cannot render
"$U" render --to 0.05 --fps 20 --size 32x32 --strobe "$T/probe.png" --quiet >/dev/null 2>"$T.err"
if grep -q "built without OSMesa\|built without FreeType" "$T.err"; then
  echo "skipped: undulab built without OSMesa or FreeType"
  rm -rf "$T" "$T.err"
  exit 77
fi
rm -f "$T/probe.png"
video_built=1
"$U" render --to 0.05 --fps 20 --size 32x32 --video "$T/probe.mp4" --quiet >/dev/null 2>"$T.err"
if grep -q "built without FFmpeg" "$T.err"; then video_built=0; fi
rm -rf "$T"/*

# --help describes every option
"$U" render --help >"$T.out" 2>&1 || fail "--help exits non-zero"
for opt in --frames --video --strobe --engine --size --fps --from --to --camera --poses \
           --trail --hud --threads --quiet --bench --set; do
  grep -q -- "$opt" "$T.out" || fail "--help does not mention $opt"
done

# bad usage: exit 2, nothing written
touch "$T.file"
expect 2 "no output"
expect_msg "nothing to write" "no output"
expect 2 "size too small" --size 10x10 --frames "$T/f"
expect_msg "out of range" "size too small"
expect 2 "size garbage" --size 640by480 --strobe "$T/s.png"
expect_msg "WIDTHxHEIGHT" "size garbage"
expect 2 "size too large" --size 9000x100 --strobe "$T/s.png"
if [ "$video_built" = 1 ]; then
  expect 2 "odd video size" --size 641x360 --video "$T/v.mp4"
  expect_msg "even" "odd video size"
fi
expect 2 "video dir missing" --video "$T/no/such/v.mp4"
expect_msg "does not exist" "video dir missing"
expect 2 "video suffix" --video "$T/v.avi"
expect 2 "strobe dir missing" --strobe "$T/no/such/s.png"
expect 2 "strobe is a dir" --strobe "$T"
expect 2 "frames is a file" --frames "$T.file"
expect_msg "not a directory" "frames is a file"
expect 2 "frames parent missing" --frames "$T/no/such"
expect 2 "window reversed" --from 3 --to 1 --strobe "$T/s.png"
expect 2 "negative from" --from -1 --strobe "$T/s.png"
expect 2 "fps zero" --fps 0 --frames "$T/f"
expect 2 "fps garbage" --fps 30x --frames "$T/f"
expect 2 "camera" --camera sideways --frames "$T/f"
expect 2 "engine" --engine warp --frames "$T/f"
expect 2 "poses" --poses 1 --strobe "$T/s.png"
expect 2 "hud" --hud maybe --frames "$T/f"
expect_msg "on or off" "hud"
expect 2 "unknown option" --colour red --strobe "$T/s.png"
expect 2 "missing scene" "$T/missing.ini" --strobe "$T/s.png"
expect 2 "bad --set" --set body.wings=2 --strobe "$T/s.png"
expect 2 "from after the run" --set run.end=1 --from 5 --strobe "$T/s.png" --quiet
expect_msg "after the end" "from after the run"
expect 2 "bench with outputs" --bench --strobe "$T/s.png"

# a small render with every output
"$U" render --to 0.5 --fps 10 --size 64x48 --frames "$T/fr" --video "$T/v.mp4" \
  --strobe "$T/s.png" --poses 4 --quiet >"$T.out" 2>"$T.err" || fail "small render: $(cat "$T.err")"
n=$(ls "$T/fr" | grep -c '^frame_[0-9]\{6\}\.png$')
[ "$n" = 6 ] || fail "small render: $n frames, expected 6 (t = 0, 0.1, ..., 0.5 s)"
[ -f "$T/fr/frame_000005.png" ] || fail "small render: frame_000005.png missing"
[ -f "$T/fr/frames.csv" ] || fail "small render: frames.csv missing"
if [ -f "$T/fr/frames.csv" ]; then
  [ "$(head -1 "$T/fr/frames.csv")" = "frame,t" ] || fail "frames.csv header"
  last=$(tail -1 "$T/fr/frames.csv")
  [ "$last" = "5,0.5" ] || fail "frames.csv: last line '$last', expected '5,0.5'"
  [ "$(wc -l <"$T/fr/frames.csv")" -eq 7 ] || fail "frames.csv: line count"
fi
if [ "$video_built" = 1 ]; then
  [ -s "$T/v.mp4" ] || fail "small render: no video"
  grep -q "wrote $T/v.mp4 (6 frames" "$T.out" || fail "small render: video line: $(cat "$T.out")"
else
  grep -q "built without FFmpeg" "$T.err" || fail "small render: no word about the missing FFmpeg"
fi
[ -s "$T/s.png" ] || fail "small render: no strobe"
odd=$(find "$T" -mindepth 1 \( -name '*tmp*' -o -name '*.part*' \))
[ -z "$odd" ] || fail "small render: temporary files left: $odd"
rm -rf "$T"/*

# the readout switched off for frames, on for the strobe (text set with FreeType)
"$U" render --to 0.3 --fps 10 --size 320x180 --hud off --frames "$T/nohud" --quiet \
  >/dev/null 2>"$T.err" || fail "--hud off: $(cat "$T.err")"
"$U" render --to 0.3 --fps 10 --size 320x180 --hud on --strobe "$T/hud.png" --poses 3 --quiet \
  >/dev/null 2>"$T.err" || fail "--hud on: $(cat "$T.err")"
[ "$(ls "$T/nohud" | grep -c '\.png$')" = 4 ] || fail "--hud off: frame count"
[ -s "$T/hud.png" ] || fail "--hud on: no strobe"
rm -rf "$T"/*

# fixed camera, trails limited, one thread
"$U" render --to 0.3 --fps 10 --size 48x32 --camera fixed --trail 0.1 --threads 1 \
  --frames "$T/fx" --quiet >/dev/null 2>"$T.err" || fail "fixed camera: $(cat "$T.err")"
[ "$(ls "$T/fx" | grep -c '\.png$')" = 4 ] || fail "fixed camera: frame count"
rm -rf "$T"/*

# both engines: an overlay if the twin is built, a clear error if not
"$U" render --engine both --to 0.2 --fps 10 --size 64x48 --frames "$T/both" --strobe "$T/b.png" \
  --quiet >"$T.out" 2>"$T.err"
rc=$?
if [ "$rc" = 0 ]; then
  [ "$(ls "$T/both" | grep -c '\.png$')" = 3 ] || fail "both: frame count"
  [ -s "$T/b.png" ] || fail "both: no strobe"
elif [ "$rc" = 3 ]; then
  grep -q "Bullet twin not built" "$T.err" || fail "both: exit 3 without the reason: $(cat "$T.err")"
  [ -z "$(ls -A "$T")" ] || fail "both: left files after failing"
else
  fail "both: exit $rc ($(cat "$T.err"))"
fi
rm -rf "$T"/*

# an interrupt while frames are being written removes them and the directory made
# for them: wait until some frames exist, then send SIGINT
"$U" render --to 8 --size 1280x720 --frames "$T/int" --quiet >/dev/null 2>"$T.err" &
pid=$!
waited=0
while [ "$waited" -lt 600 ] && ! ls "$T/int" 2>/dev/null | grep -q 'frame_000003'; do
  sleep 0.1
  waited=$((waited + 1))
done
[ "$waited" -lt 600 ] || fail "interrupt: no frames appeared within 60 s"
kill -INT "$pid" 2>/dev/null
wait "$pid"
rc=$?
[ "$rc" = 130 ] || fail "interrupt: exit $rc, expected 130 = 128 + SIGINT ($(cat "$T.err"))"
grep -q "interrupted" "$T.err" || fail "interrupt: no message"
[ ! -e "$T/int" ] || fail "interrupt: $T/int left behind ($(ls "$T/int" | wc -l) files)"
odd=$(find "$T" -mindepth 1 -name '*tmp*')
[ -z "$odd" ] || fail "interrupt: temporary files left: $odd"

rm -rf "$T" "$T.out" "$T.err" "$T.file"
if [ "$failures" != 0 ]; then
  echo "$failures check(s) failed" >&2
  exit 1
fi
echo "render_cli: all checks passed"
exit 0
