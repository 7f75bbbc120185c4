#!/bin/sh
# provenance.sh UNDULAB PROVENANCE_GET WORKDIR (issue 17): the files undulab writes carry
# what made them, read back here: a strobe PNG (tEXt Software, Command), an MP4
# (metadata description, comment), a figure PNG (iTXt Software, Command) when figures
# are built, and a sweep CSV (its comment lines). Exit 77 if the build has no renderer.
set -u
u=$1
get=$2
d=$3
rm -rf "$d" && mkdir -p "$d" || exit 1
cd "$d" || exit 1
fail() { echo "FAIL: $*"; exit 1; }
version=$("$u" --version | sed 's/^undulab //')

# the sweep CSV: plan and version in comment lines before the header
"$u" sweep --set run.end=0.2 --set body.mass=0.5 --vary body.length=0.3,0.5 --quiet --out s.csv ||
  fail "sweep exited $?"
head -1 s.csv | grep -q "^# undulab sweep: undulab $version, revision [0-9a-z-]*$" ||
  fail "sweep CSV: no version line: $(head -1 s.csv)"
grep -q '^# set: body.mass=0.5; run.end=0.2$' s.csv || fail "sweep CSV: no set line"
grep -q '^# vary: body.length = 0.3, 0.5 (2 values)$' s.csv || fail "sweep CSV: no vary line"
grep -q '^# engines: native$' s.csv || fail "sweep CSV: no engines line"
echo "sweep CSV: $(grep -c '^#' s.csv) comment lines, e.g. '$(head -1 s.csv)'"

"$u" render corn_snake --set run.end=0.5 --strobe strobe.png --video v.mp4 --size 160x120 --quiet
rc=$?
[ $rc = 3 ] && "$u" render --help >/dev/null && ! "$get" png /dev/null x 2>/dev/null &&
  { echo "no renderer in this build"; exit 77; }
[ $rc = 0 ] || fail "render exited $rc"
cmd="undulab render corn_snake --set run.end=0.5 --strobe strobe.png --video v.mp4 --size 160x120 --quiet"
sw=$("$get" png strobe.png Software) || fail "strobe.png: no Software chunk"
case $sw in "undulab $version, revision "*) ;; *) fail "strobe.png Software: $sw" ;; esac
[ "$("$get" png strobe.png Command)" = "$cmd" ] || fail "strobe.png Command: $("$get" png strobe.png Command)"
echo "PNG: Software '$sw', Command '$cmd'"
if [ -f v.mp4 ]; then
  [ "$("$get" mp4 v.mp4 description)" = "$sw" ] || fail "v.mp4 description: $("$get" mp4 v.mp4 description)"
  [ "$("$get" mp4 v.mp4 comment)" = "$cmd" ] || fail "v.mp4 comment: $("$get" mp4 v.mp4 comment)"
  echo "MP4: description '$sw', comment '$cmd'"
else
  fail "no v.mp4 (built without FFmpeg?)"
fi
# a figure, if this build draws them
if "$u" figure fig4 --points 2 --set run.end=0.5 --out fig.png --quiet 2>err.txt; then
  fsw=$("$get" png fig.png Software) || fail "fig.png: no Software"
  case $fsw in "undulab $version, revision "*) ;; *) fail "fig.png Software: $fsw" ;; esac
  "$get" png fig.png Command | grep -q -- "--points 2 --set run.end=0.5" || fail "fig.png Command"
  echo "figure PNG: Software '$fsw'"
else
  echo "no figure ($(head -1 err.txt)); skipped"
fi
echo ok
