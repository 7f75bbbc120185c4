#!/bin/sh
# install_test.sh BUILD SRC WORK PYTHON PYDIR BULLET SANITIZE STATIC
#
# A fresh install and everything built against it, as a user gets them (CI runs this
# through ctest, and .ci/run shows it):
#   1. cmake --install BUILD --prefix WORK/stage, then moved to WORK/prefix (nothing may
#      depend on where it was installed); the layout: program, libraries with SONAMEs,
#      headers, pkg-config, CMake package, scenes, man page, Python module;
#   2. the installed program from an empty directory in a clean environment: --version,
#      a shipped scene by name, the Bullet twin and the command modules found next to it,
#      and (strace, where it works) no file of the source or build tree opened; the front
#      end bin/undulab runs a native run itself (one execve) and hands a Bullet run and
#      `render --help` over to LIBDIR/undulab/undulab-full (two), with the same output as
#      the full program run directly;
#   3. the examples of src/examples built both ways, pkg-config (Makefile) and
#      find_package(undulab) (CMakeLists.txt), -Wall -Wextra -Werror, and run: their
#      numbers are the program's;
#   4. Debian's python3 with the installed module: `import undulab;
#      print(undulab.run()['speed'])` prints the number `undulab run --json` prints.
# WORK "" uses a fresh temporary directory (removed if the test passes).
# PYTHON is the interpreter ("" skips 4), PYDIR the module's directory under the prefix,
# BULLET 1 if the twin is built, SANITIZE 1 for an ASan/UBSan build (the examples get the
# same flags, the interpreter the ASan runtime first; leak checking off: this test is
# about the layout), STATIC 1 if the front end is linked statically. Exits 1 at the first
# failure, saying what.
set -eu
B=$(cd "$1" && pwd)
S=$(cd "$2" && pwd)
W=$3
PY=$4
PYDIR=$5
BULLET=$6
SAN=$7
STATIC=${8:-0}

step() { echo "== $*"; }
fail() { echo "FAIL: $*"; exit 1; }

# WORK "": a temporary directory outside both trees, removed when the test passes
if [ -z "$W" ]; then
  W=$(mktemp -d "${TMPDIR:-/tmp}/undulab-install.XXXXXX")
  trap 'echo "(left for inspection: $W)"' EXIT
  cleanup=1
else
  rm -rf "$W"
  cleanup=0
fi
mkdir -p "$W/elsewhere"
W=$(cd "$W" && pwd)
P=$W/prefix

SANFLAGS=""
SANENV=""
if [ "$SAN" = 1 ]; then
  SANFLAGS="-fsanitize=address,undefined"
  SANENV="ASAN_OPTIONS=detect_leaks=0"
fi
# a clean environment: no PATH into the trees, no UL_* variables, no LD_LIBRARY_PATH
run_clean() { env -i PATH=/usr/bin:/bin HOME="$W" $SANENV "$@"; }

# ---- 1. install ------------------------------------------------------------------------
step "cmake --install $B --prefix $W/stage (then moved to $P)"
cmake --install "$B" --prefix "$W/stage" >"$W/install.log" || { cat "$W/install.log"; fail "cmake --install"; }
mv "$W/stage" "$P"
for f in bin/undulab lib/undulab/undulab-full include/ul/core.h include/ul/metrics.h include/ul/engine.h include/ul/scene.h \
         include/ul/compare.h include/ul/sweep.h include/ul/version.h lib/pkgconfig/undulab.pc \
         lib/cmake/undulab/undulabConfig.cmake lib/cmake/undulab/undulabConfigVersion.cmake \
         lib/cmake/undulab/undulabTargets.cmake share/undulab/scenes/corn_snake.ini \
         share/undulab/scenes/README.md share/undulab/scenes/figures/fig4.ini share/man/man1/undulab.1; do
  [ -e "$P/$f" ] || fail "the install has no $f"
done
[ ! -e "$P/include/ul/sweep_mpi.h" ] || fail "an internal header is installed"
libs="core engine scene compare sweep"
for opt in optimize bullet render figure; do
  [ -e "$B/lib/libul_$opt.so.0" ] && libs="$libs $opt"
done
for l in $libs; do
  so=$P/lib/libul_$l.so
  [ -L "$so" ] && [ -e "$so.0" ] || fail "libul_$l.so / .so.0 missing"
  readelf -d "$so.0" | grep -q "SONAME.*\[libul_$l\.so\.0\]" || fail "libul_$l.so.0 has no SONAME libul_$l.so.0"
  readelf -d "$so.0" | grep -q 'R.*PATH.*\[\$ORIGIN' || fail "libul_$l.so.0: RUNPATH not \$ORIGIN"
done
readelf -d "$P/lib/undulab/undulab-full" | grep -q 'R.*PATH.*\[\$ORIGIN/\.\.' ||
  fail "undulab-full: RUNPATH not \$ORIGIN/.."
if [ "$STATIC" = 1 ] && readelf -l "$P/bin/undulab" | grep -q INTERP; then
  fail "bin/undulab is not a static executable (it has a PT_INTERP)"
fi
if grep -r -l -e "$S" -e "$B" "$P/lib/pkgconfig" "$P/lib/cmake" >/dev/null 2>&1; then
  fail "pkg-config or CMake files name the source or build tree"
fi
VERSION=$(sed -n 's/^#define UL_VERSION_STRING "\(.*\)"$/\1/p' "$P/include/ul/version.h")
echo "ok: undulab $VERSION, libraries: $libs"

# ---- 2. the installed program --------------------------------------------------------------
cd "$W/elsewhere"
step "the installed program, from $PWD, in a clean environment"
v=$(run_clean "$P/bin/undulab" --version)
[ "$v" = "undulab $VERSION" ] || fail "--version printed '$v'"
run_clean "$P/bin/undulab" run corn_snake --json --quiet --set run.end=1 >run.json
grep -q "\"scene\": \"$P/share/undulab/scenes/corn_snake.ini\"" run.json ||
  fail "undulab run corn_snake did not run the installed scene: $(grep '"scene"' run.json)"
run_clean "$P/bin/undulab" figure --list | grep -q "$P/share/undulab/scenes/figures" || fail "figure --list"
run_clean "$P/bin/undulab" render --help >/dev/null || fail "the render module"
cmds="run corn_snake --json --quiet --set run.end=0.5"
if [ "$BULLET" = 1 ]; then
  run_clean "$P/bin/undulab" run base_viscous --engine bullet --json --quiet --set run.end=0.2 |
    grep -q '"engine": "bullet"' || fail "the Bullet twin from the install"
  cmds="run corn_snake --engine bullet --json --quiet --set run.end=0.2"
fi
if command -v strace >/dev/null 2>&1 && strace -f -qq -o /dev/null true 2>/dev/null; then
  for c in "$cmds" "render --help" "sweep base_viscous --vary body.length=0.3,0.5 --set run.end=0.2 --quiet"; do
    # shellcheck disable=SC2086
    run_clean strace -f -qq -e trace=%file,execve -o trace.log "$P/bin/undulab" $c >/dev/null
    if grep -o '"/[^"]*"' trace.log | grep -e "^\"$S" -e "^\"$B" | grep -v "^\"$W" >bad.log; then
      head -5 bad.log
      fail "undulab $c opens files of the source or build tree"
    fi
  done
  echo "ok: no file of the source or build tree opened (strace)"
  # the hand-over: native in the front end, a module's command in the full program
  execs() { # CMD...: the programs execve'd (after the first), one a line
    run_clean strace -f -qq -e trace=execve -o exec.log "$@" >/dev/null
    sed -n 's/^[0-9]* *execve("\([^"]*\)".*= 0$/\1/p' exec.log | sed 1d
  }
  got=$(execs "$P/bin/undulab" run corn_snake --quiet --set run.end=0.2)
  [ -z "$got" ] || fail "a native run handed over to: $got"
  hand="render --help"
  [ "$BULLET" = 1 ] && hand="$hand|run base_viscous --engine bullet --json --quiet --set run.end=0.2"
  echo "$hand" | tr '|' '\n' | while read -r c; do
    # shellcheck disable=SC2086
    got=$(execs "$P/bin/undulab" $c)
    [ "$got" = "$P/lib/undulab/undulab-full" ] || fail "undulab $c: handed over to '$got', not $P/lib/undulab/undulab-full"
    # shellcheck disable=SC2086
    run_clean "$P/bin/undulab" $c >front.out && run_clean "$P/lib/undulab/undulab-full" $c >full.out &&
      cmp -s front.out full.out || fail "undulab $c: the front end's output differs from undulab-full's"
  done
  echo "ok: the front end runs a native run itself, hands render and the Bullet twin over to lib/undulab/undulab-full"
else
  echo "(strace not usable here: the file check is skipped)"
fi

# ---- 3. the examples, both ways -------------------------------------------------------------
step "src/examples with pkg-config (Makefile)"
PKG_CONFIG_PATH=$P/lib/pkgconfig make -s -C "$S/src/examples" O="$W/ex-pc" \
  CFLAGS="-O2 -Wall -Wextra -Wpedantic -Werror $SANFLAGS" 2>&1 || fail "make (pkg-config)"
step "src/examples with find_package(undulab) (CMakeLists.txt)"
cmake -S "$S/src/examples" -B "$W/ex-cmake" -DCMAKE_PREFIX_PATH="$P" \
  -DCMAKE_C_FLAGS="-Wall -Wextra -Wpedantic -Werror $SANFLAGS" >"$W/ex-cmake.log" 2>&1 ||
  { cat "$W/ex-cmake.log"; fail "cmake (find_package)"; }
cmake --build "$W/ex-cmake" >>"$W/ex-cmake.log" 2>&1 || { cat "$W/ex-cmake.log"; fail "cmake --build (examples)"; }
grep "undulab $VERSION" "$W/ex-cmake.log" | head -1

speed_of() { sed -n 's/^  "speed": \(.*\),$/\1/p' "$1"; }
run_clean "$P/bin/undulab" run corn_snake --json --quiet --set run.end=1 >cli_run.json
run_clean "$P/bin/undulab" sweep base_viscous --vary body.length=0.2:0.6:3 --set run.end=1 --quiet >cli_sweep.csv
for d in ex-pc ex-cmake; do
  step "running the $d examples"
  run_clean "$W/$d/run_scene" corn_snake run.end=1 >"$d.run" || fail "$d/run_scene"
  cat "$d.run"
  [ "$(sed -n 's/^speed  *\([^ ]*\) .*/\1/p' "$d.run")" = "$(speed_of cli_run.json)" ] ||
    fail "$d/run_scene: speed differs from undulab run --json ($(speed_of cli_run.json))"
  run_clean "$W/$d/sweep_key" base_viscous body.length=0.2:0.6:3 run.end=1 2 >"$d.sweep" || fail "$d/sweep_key"
  cat "$d.sweep"
  # the speeds of the sweep are the program's native.speed column (the 5th)
  [ "$(sed 1d "$d.sweep" | awk '{print $2}')" = "$(grep -v '^#' cli_sweep.csv | sed 1d | cut -d, -f5)" ] ||
    fail "$d/sweep_key: speeds differ from undulab sweep"
  if [ "$BULLET" = 1 ]; then
    run_clean "$W/$d/two_engines" base_viscous run.end=1 >"$d.two" || fail "$d/two_engines"
    cat "$d.two"
    [ "$(grep -c . "$d.two")" = 7 ] || fail "$d/two_engines: not 6 metrics"
  fi
done
cmp -s ex-pc.run ex-cmake.run && cmp -s ex-pc.sweep ex-cmake.sweep || fail "the two builds differ"

# ---- 4. Python ------------------------------------------------------------------------------
if [ -n "$PY" ]; then
  step "$PY with the installed module ($P/$PYDIR)"
  pyenv="PYTHONPATH=$P/$PYDIR PYTHONDONTWRITEBYTECODE=1"
  if [ "$SAN" = 1 ]; then
    pyenv="$pyenv LD_PRELOAD=${UL_ASAN_RUNTIME:?the ASan runtime to preload}"
  fi
  [ -d "$P/$PYDIR/undulab" ] || fail "no Python module in $P/$PYDIR"
  # shellcheck disable=SC2086
  py=$(run_clean $pyenv "$PY" -c "import undulab; print(undulab.run()['speed'])") || fail "python3 -c 'import undulab ...'"
  prog=$(run_clean "$P/bin/undulab" run --json --quiet | "$PY" -c "import json, sys; print(json.load(sys.stdin)['speed'])")
  echo "$PY -c \"import undulab; print(undulab.run()['speed'])\": $py"
  echo "undulab run --json: speed $prog"
  [ "$py" = "$prog" ] || fail "Python and the program disagree"
  # shellcheck disable=SC2086
  where=$(run_clean $pyenv "$PY" -c "import undulab; print(undulab.__file__); print(undulab.run('corn_snake', overrides={'run.end': 0.2})['scene'])")
  case "$where" in
    "$P/"*"$P/share/undulab/scenes/corn_snake.ini") echo "ok: the module and its scenes from the install" ;;
    *) fail "the module or its scenes not from the install: $where" ;;
  esac
fi
trap - EXIT
cd /
if [ "$cleanup" = 1 ]; then
  rm -rf "$W"
fi
echo "install test: ok"
