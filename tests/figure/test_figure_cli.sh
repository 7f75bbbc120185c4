#!/bin/sh
# test_figure_cli.sh UNDULAB TMPDIR -- `undulab figure` end to end on tiny sweeps:
# refusals (exit 2, nothing written: --points 1, an unknown figure lists the presets,
# an unknown extension, --dir without --all), then fig6 at 2 points per curve over a
# 0.5 s window at 400x300 as PNG, SVG and PDF (files of their type, the caption with
# the overrides in the metadata, no PLplot warnings on stderr, the cache reused), and
# fig7 from the same runs. Exits 77 (skipped) if undulab was built without PLplot.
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

# expect CODE TEXT NAME ARGS...: exit code CODE and TEXT in stderr
expect() {
  code="$1"
  text="$2"
  name="$3"
  shift 3
  "$U" figure "$@" >"$T.out" 2>"$T.err"
  rc=$?
  [ "$rc" = "$code" ] || fail "$name: exit $rc, expected $code ($(cat "$T.err"))"
  [ -z "$text" ] || grep -q -- "$text" "$T.err" || fail "$name: stderr lacks '$text': $(cat "$T.err")"
}

# refusals: before any run, nothing written
expect 2 "at least 2 points" "points 1" fig6 --points 1 --out "$T/x.png" --data "$T/d"
expect 2 "expected a positive integer" "points 0" fig6 --points 0 --out "$T/x.png"
expect 2 "available: fig4 fig5 fig6 fig7 fig8 fig9" "unknown figure" fig10 --out "$T/x.png"
expect 2 "unknown format" "svgz" fig4 --out "$T/x.svgz"
expect 2 "expected a positive integer" "threads 0" fig6 --threads 0 --out "$T/x.png"
expect 2 "bad thread count .2x." "bench-threads 2x" fig4 --bench --bench-threads 1,2x
expect 2 "unknown format" "no extension" fig4 --out "$T/x"
expect 2 "unknown format" "jpg" fig4 --out "$T/x.jpg"
expect 2 "goes with --all" "dir alone" fig4 --dir "$T"
expect 2 "no NAME" "all with name" fig4 --all
expect 2 "WIDTHxHEIGHT" "bad size" fig4 --size 10x10 --out "$T/x.png"
left=$(ls -A "$T")
[ -z "$left" ] || fail "refusals left files behind: $left"

"$U" figure --list >"$T.out" 2>&1 || fail "--list exits non-zero"
grep -q "fig4 fig5 fig6 fig7 fig8 fig9" "$T.out" || fail "--list: $(cat "$T.out")"
"$U" figure --help >"$T.out" 2>&1 || fail "--help exits non-zero"
for opt in --out --all --dir --size --points --overlay --set --data --list; do
  grep -q -- "$opt" "$T.out" || fail "--help does not mention $opt"
done

# a tiny fig6 (8 runs per panel, 0.5 s each)
small="--points 2 --set run.end=0.5 --size 400x300 --threads 1 --data $T/data"
"$U" figure fig6 $small --out "$T/f6.png" >"$T.out" 2>"$T.err"
rc=$?
if [ "$rc" = 3 ] && grep -q "built without PLplot" "$T.err"; then
  echo "skipped: undulab built without PLplot"
  rm -rf "$T" "$T.out" "$T.err"
  exit 77
fi
[ "$rc" = 0 ] || fail "fig6 png: exit $rc ($(cat "$T.err"))"
if grep -qi "plplot" "$T.err"; then fail "fig6 png: PLplot wrote to stderr: $(cat "$T.err")"; fi
[ "$(head -c 8 "$T/f6.png" | od -An -c | tr -d ' \n')" = "211PNG\r\n032\n" ] ||
  fail "f6.png is not a PNG"
grep -a -q "Description" "$T/f6.png" || fail "f6.png: no Description chunk"
grep -a -q "Fixed: N = 3" "$T/f6.png" || fail "f6.png: no caption in the metadata"
grep -a -q -- "--points 2 --set run.end=0.5" "$T/f6.png" || fail "f6.png: overrides not named"
grep -a -q "undulab figure fig6 --points 2" "$T/f6.png" || fail "f6.png: no command line"

"$U" figure fig6 $small --out "$T/f6.svg" --quiet >"$T.out" 2>"$T.err" || fail "fig6 svg: $(cat "$T.err")"
[ -s "$T.err" ] && fail "fig6 svg --quiet: stderr: $(cat "$T.err")"
[ "$(head -c 5 "$T/f6.svg")" = "<?xml" ] || fail "f6.svg is not XML"
grep -q "<svg" "$T/f6.svg" && grep -q "<desc>Fixed: N = 3" "$T/f6.svg" || fail "f6.svg: no <svg> or <desc>"
tail -c 10 "$T/f6.svg" | grep -q "</svg>" || fail "f6.svg does not end with </svg>"

"$U" figure fig6 $small --out "$T/f6.pdf" >"$T.out" 2>"$T.err" || fail "fig6 pdf: $(cat "$T.err")"
grep -q "0 run now, 8 resumed" "$T.err" || fail "fig6 pdf: the cache was not reused: $(cat "$T.err")"
[ "$(head -c 5 "$T/f6.pdf")" = "%PDF-" ] || fail "f6.pdf is not a PDF"
tail -c 8 "$T/f6.pdf" | grep -q "%%EOF" || fail "f6.pdf does not end with %%EOF"
grep -a -q "/Subject <FEFF" "$T/f6.pdf" || fail "f6.pdf: no /Subject (caption)"

# fig7 shares fig6's runs
"$U" figure fig7 $small --out "$T/f7.png" >"$T.out" 2>"$T.err" || fail "fig7: $(cat "$T.err")"
grep -q "0 run now, 8 resumed" "$T.err" || fail "fig7 did not reuse fig6's runs: $(cat "$T.err")"
if grep -qi "plplot" "$T.err"; then fail "fig7: PLplot wrote to stderr: $(cat "$T.err")"; fi

# nothing but the outputs and the cache
left=$(ls -A "$T" | tr '\n' ' ')
[ "$left" = "data f6.pdf f6.png f6.svg f7.png " ] || fail "unexpected files: $left"

rm -rf "$T" "$T.out" "$T.err"
if [ "$failures" != 0 ]; then
  echo "$failures failure(s)"
  exit 1
fi
echo "ok"
