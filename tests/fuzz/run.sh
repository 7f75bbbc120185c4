#!/usr/bin/env bash
# Fuzzes every parser of outside text for a fixed time (the CI step; README.md here).
#
#   bash tests/fuzz/run.sh                 every harness, UL_FUZZ_SECONDS each (default 12)
#   bash tests/fuzz/run.sh scene vary      only these harnesses
#   UL_FUZZ_SECONDS=600 bash tests/fuzz/run.sh resume     a longer session of one
#
# Configures build-fuzz/ once (clang, -DUL_FUZZ=ON: coverage + ASan + UBSan everywhere,
# no Bullet, no ctest suite) and builds the fuzz_* binaries. For each harness it first
# replays the saved findings of tests/fuzz/regress/<harness>/, then fuzzes one process
# (-jobs=1, with the dictionary tests/fuzz/dict/<harness>.dict if there is one) from the
# committed seeds tests/fuzz/corpus/<harness>/ plus the inputs earlier
# runs kept in build-fuzz/fuzz-corpus/<harness>/ (new inputs go there, never into the
# source tree). Fails (exit 1) on any crash, leak, timeout, out-of-memory or UBSan
# report, or a broken harness rule (ULZ_CHECK); the input is saved as
# build-fuzz/fuzz-artifacts/<harness>/crash-* (or leak-*, timeout-*, oom-*) and the log
# tail printed with the command that reproduces it. Logs: build-fuzz/fuzz-logs/.
set -euo pipefail
cd "$(dirname "$0")/../.."

secs=${UL_FUZZ_SECONDS:-12}
build=${UL_FUZZ_BUILD:-build-fuzz}
all=(scene set vary tolerance resume figure png)
if [ $# -gt 0 ]; then harnesses=("$@"); else harnesses=("${all[@]}"); fi

# Longest input per harness: a few times the longest real one (scenes are < 3 kB, a sweep
# row ~400 B), short enough that each run stays fast.
declare -A max_len=([scene]=4096 [set]=2048 [vary]=1024 [tolerance]=160 [resume]=8192
                    [figure]=4096 [png]=4096)
timeout_s=10 # per input; the slowest legitimate input takes well under 1 s

if ! command -v clang >/dev/null; then
  echo "fuzz: clang not found (apt-get install clang)" >&2
  exit 2
fi

log=$(mktemp)
trap 'rm -f "$log"' EXIT
if [ ! -f "$build/CMakeCache.txt" ]; then
  if ! CC=clang CXX=clang++ cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
      -DUL_FUZZ=ON -DUL_WITH_BULLET=OFF -DUL_BUILD_TESTS=OFF >"$log" 2>&1; then
    cat "$log" >&2
    exit 1
  fi
fi
if ! cmake --build "$build" --target fuzz_harnesses --parallel "$(nproc)" >"$log" 2>&1; then
  tail -60 "$log" >&2
  exit 1
fi

export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}

failed=()
mkdir -p "$build/fuzz-logs"
for h in "${harnesses[@]}"; do
  bin="$build/fuzz_$h"
  if [ ! -x "$bin" ]; then
    echo "fuzz: $bin was not built (unknown harness '$h'? known: ${all[*]})" >&2
    failed+=("$h")
    continue
  fi
  corpus="$build/fuzz-corpus/$h"
  artifacts="$build/fuzz-artifacts/$h"
  hlog="$build/fuzz-logs/$h.log"
  mkdir -p "$corpus" "$artifacts"
  opts=(-timeout="$timeout_s" -max_len="${max_len[$h]:-4096}" -rss_limit_mb=2048
        -artifact_prefix="$artifacts/")
  dict="tests/fuzz/dict/$h.dict"
  [ -f "$dict" ] && opts+=(-dict="$dict")
  : >"$hlog"

  # 1. the saved findings: each must now pass through the harness
  if [ -d "tests/fuzz/regress/$h" ] && [ -n "$(ls -A "tests/fuzz/regress/$h")" ]; then
    if ! "$bin" "${opts[@]}" "tests/fuzz/regress/$h"/* >>"$hlog" 2>&1; then
      echo "fuzz: $h: a saved finding fails again (tests/fuzz/regress/$h/)" >&2
      tail -40 "$hlog" >&2
      failed+=("$h")
      continue
    fi
  fi

  # 2. fuzz for a fixed time
  start=$(date +%s)
  if "$bin" "${opts[@]}" -max_total_time="$secs" -print_final_stats=1 \
      "$corpus" "tests/fuzz/corpus/$h" >>"$hlog" 2>&1; then
    runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$hlog" | tail -1 | grep -o '[0-9]*$' || true)
    cov=$(grep -o 'cov: [0-9]*' "$hlog" | tail -1 || true)
    echo "fuzz: $h: ok, ${runs:-?} inputs in $(( $(date +%s) - start )) s (${cov:-cov: ?})"
  else
    echo "fuzz: $h: FAILED (log $hlog)" >&2
    grep -E '^(==[0-9]+==ERROR|SUMMARY|.*ULZ_CHECK|.*runtime error)' "$hlog" | head -5 >&2 || true
    tail -40 "$hlog" >&2
    art=$(ls -t "$artifacts"/ 2>/dev/null | head -1 || true)
    if [ -n "$art" ]; then
      echo "fuzz: $h: input saved as $artifacts/$art; reproduce with: $bin $artifacts/$art" >&2
    fi
    failed+=("$h")
  fi
done

if [ ${#failed[@]} -gt 0 ]; then
  echo "fuzz: FAILED: ${failed[*]}" >&2
  exit 1
fi
echo "fuzz: all ${#harnesses[@]} harnesses ok (${secs} s each)"
