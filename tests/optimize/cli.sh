#!/bin/sh
# cli.sh UNDULAB JSON_CHECK EXPECT_SH SCENES_DIR
#
# `undulab optimize` as a user runs it: bad input exits 2 with a message naming the
# option (nothing on stdout), an unreachable target or constraint exits 1 with the best
# misfit, every run failing exits 3, and --threads 1 and 2 give byte-identical stdout
# (table and JSON) and history files. Short windows (run.end = 2 s, rtol 1e-5) keep it fast.
set -u
U=$1
JC=$2
EXPECT="sh $3"
SCENES=$4
tmp=$(mktemp -d) || exit 1
trap 'rm -rf "$tmp"' EXIT
fails=0
fast="--set run.end=2 --set run.rtol=1e-5 --set body.damping=0"
k="--vary body.stiffness=0.1:8:log"

check() { # NAME CODE ERE ARGS...
  name=$1
  shift
  if out=$($EXPECT "$@" 2>&1); then
    echo "ok   $name"
  else
    echo "FAIL $name"
    echo "$out" | sed 's/^/    /'
    fails=$((fails + 1))
  fi
}

# ---- bad usage and input: exit 2, the option named, nothing on stdout ------------------------
check lo_ge_hi -n 2 "--vary body.mass=1:0.5: LO = 1 must be < HI = 0.5" -- $U optimize --vary body.mass=1:0.5 --minimize cot
check lo_eq_hi -n 2 "--vary body.mass=1:1: LO" -- $U optimize --vary body.mass=1:1 --minimize cot
check log_lo_zero -n 2 "--vary body.mass=0:1:log: a log scale needs LO > 0" -- $U optimize --vary body.mass=0:1:log --minimize cot
check bad_scale -n 2 "--vary body.mass=0.1:1:cube" -- $U optimize --vary body.mass=0.1:1:cube --minimize cot
check unknown_key -n 2 "--vary body.lenght=0.1:1: .*unknown key" -- $U optimize --vary body.lenght=0.1:1 --minimize cot
check integer_key -n 2 "--vary body.links=2:10: body.links does not take a number" -- $U optimize --vary body.links=2:10 --minimize cot
check word_key -n 2 "--vary environment.kind=1:2" -- $U optimize --vary environment.kind=1:2 --minimize cot
check varied_twice -n 2 "--vary body.mass=0.2:1: body.mass is varied twice" -- $U optimize --vary body.mass=0.1:1 --vary body.mass=0.2:1 --minimize cot
check vary_and_set -n 2 "--vary body.mass=0.1:1: .*given twice with --set" -- $U optimize --vary body.mass=0.1:1 --set body.mass=2 --minimize cot
check unknown_metric -n 2 "--minimize spede: unknown metric" -- $U optimize --vary body.mass=0.1:1 --minimize spede
check text_metric -n 2 "--maximize mode: unknown metric" -- $U optimize --vary body.mass=0.1:1 --maximize mode
check target_metric -n 2 "--target sped=1: 'sped' is not a metric" -- $U optimize --vary body.mass=0.1:1 --target sped=1
check target_value -n 2 "--target speed=fast" -- $U optimize --vary body.mass=0.1:1 --target speed=fast
check target_zero -n 2 "--target speed=0: a relative misfit needs a target other than 0" -- $U optimize --vary body.mass=0.1:1 --target speed=0
check target_expect -n 2 "--target speed: the built-in scene has no \[expect\] speed" -- $U optimize --vary body.mass=0.1:1 --target speed
check constraint_op -n 2 "--constraint speed>0.5: expected METRIC>=VALUE" -- $U optimize --vary body.mass=0.1:1 --minimize cot --constraint "speed>0.5"
check constraint_metric -n 2 "--constraint sped>=1" -- $U optimize --vary body.mass=0.1:1 --minimize cot --constraint "sped>=1"
check no_goal -n 2 "give one goal" -- $U optimize --vary body.mass=0.1:1
check two_goals -n 2 "give one goal" -- $U optimize --vary body.mass=0.1:1 --minimize cot --maximize speed
check goal_and_target -n 2 "give one goal" -- $U optimize --vary body.mass=0.1:1 --minimize cot --target speed=1
check no_vary -n 2 "--vary: give at least one" -- $U optimize --minimize cot
check starts -n 2 "--starts: expected an integer" -- $U optimize --vary body.mass=0.1:1 --minimize cot --starts 0
check threads -n 2 "--threads: expected an integer" -- $U optimize --vary body.mass=0.1:1 --minimize cot --threads x
check max_evals -n 2 "--max-evals 4: 2 starts need at least 5 evaluations each" -- $U optimize --vary body.mass=0.1:1 --minimize cot --starts 2 --max-evals 4
check xtol -n 2 "--xtol: expected a fraction" -- $U optimize --vary body.mass=0.1:1 --minimize cot --xtol 2
check seed -n 2 "--seed: expected a non-negative integer" -- $U optimize --vary body.mass=0.1:1 --minimize cot --seed -1
check target_tol -n 2 "--target-tol: expected a relative tolerance" -- $U optimize --vary body.mass=0.1:1 --target speed=1 --target-tol 0
check from_outside -n 2 "--from body.mass=5: VALUE must be a number in \[0.1, 1\]" -- $U optimize --vary body.mass=0.1:1 --minimize cot --from body.mass=5
check from_key -n 2 "--from body.length=1: expected KEY=VALUE with KEY one of the --vary keys" -- $U optimize --vary body.mass=0.1:1 --minimize cot --from body.length=1
check engine -n 2 "--engine nosuch" -- $U optimize --vary body.mass=0.1:1 --minimize cot --engine nosuch
check scene_missing -n 2 "no/such.ini: cannot open" -- $U optimize no/such.ini --vary body.mass=0.1:1 --minimize cot
check scene_set -n 2 "--set: body.mass = -1" -- $U optimize --vary body.length=0.1:1 --minimize cot --set body.mass=-1
check unknown_option -n 2 "unknown option '--minimise'" -- $U optimize --vary body.mass=0.1:1 --minimise cot
check help -o "usage: undulab optimize" -o "--target-tol" -o "exit codes" 0 "" -- $U optimize --help

# ---- a target that cannot be met: exit 1, the best misfit printed ------------------------------
check unreachable_target -o "speed +[0-9.e-]+ +target 100 +-9[0-9.]+% +MISSED" 1 "a target is missed" \
  -- $U optimize $k $fast --target speed=100 --starts 2 --quiet
check unreachable_target_json -o '"misfit": -0\.9[0-9]+' -o '"met": false' -o '"feasible": true' 1 "" \
  -- $U optimize $k $fast --target speed=100 --starts 2 --quiet --json
check unmet_constraint -o "INFEASIBLE" -o "speed +[0-9.e-]+ +>= 100 +NOT MET" 1 "a constraint is not met" \
  -- $U optimize $k $fast --minimize cot --constraint "speed>=100" --starts 2 --quiet
check met_target -o "speed +[0-9.e-]+ +target 0.8 +[-+]0\.[0-9]+% +met" 0 "" \
  -- $U optimize $k $fast --target speed=0.8 --starts 2 --quiet

# ---- every run failing: exit 3 -----------------------------------------------------------------
check all_failed -n 3 "every run failed \([0-9]+ runs\); the first: .*max_steps" \
  -- $U optimize $k $fast --set run.max_steps=5 --minimize cot --starts 2 --quiet

# ---- several scenes, [expect] targets ----------------------------------------------------------
check scenes_expect -o "celegans_e.ini +speed" -o "celegans_f.ini +energy_per_cycle .* target 1.186e-11" 1 "" \
  -- $U optimize $SCENES/celegans_e.ini $SCENES/celegans_f.ini --set run.end=1 --set body.inertia=off \
     --set environment.ratio=4.1 --vary environment.c_t=1e-3:1:log --target speed \
     --target energy_per_cycle=expect.power --starts 2 --max-evals 20 --quiet

# ---- the same bytes at any thread count -----------------------------------------------------------
prob="$k --vary body.damping=0:1 --set run.end=2 --set run.rtol=1e-5 --minimize cot --constraint speed>=0.5 --starts 4 --max-evals 100 --quiet"
for t in 1 2; do
  $U optimize $prob --threads $t --json --history "$tmp/h$t.csv" >"$tmp/j$t.json" 2>"$tmp/e$t" || {
    echo "FAIL threads_$t: exit $?"; cat "$tmp/e$t"; fails=$((fails + 1)); }
  $U optimize $prob --threads $t >"$tmp/t$t.txt" 2>>"$tmp/e$t" || {
    echo "FAIL threads_table_$t: exit $?"; fails=$((fails + 1)); }
done
for f in j:json t:txt; do
  a=${f%%:*}
  e=${f#*:}
  if [ -s "$tmp/${a}1.$e" ] && cmp -s "$tmp/${a}1.$e" "$tmp/${a}2.$e"; then
    echo "ok   same_bytes_$e ($(wc -c <"$tmp/${a}1.$e") bytes)"
  else
    echo "FAIL same_bytes_$e: --threads 1 and 2 differ"
    diff "$tmp/${a}1.$e" "$tmp/${a}2.$e" | head -10
    fails=$((fails + 1))
  fi
done
if [ -s "$tmp/h1.csv" ] && cmp -s "$tmp/h1.csv" "$tmp/h2.csv" && [ ! -e "$tmp/h1.csv.tmp" ]; then
  echo "ok   same_history ($(wc -l <"$tmp/h1.csv") lines)"
else
  echo "FAIL same_history: the history files differ (or a .tmp is left)"
  fails=$((fails + 1))
fi
if "$JC" "$tmp/j1.json" best metrics objective evaluations starts converged algorithm failed_runs \
     constraints feasible local >"$tmp/jc" 2>&1; then
  echo "ok   json_keys"
else
  echo "FAIL json_keys"
  cat "$tmp/jc"
  fails=$((fails + 1))
fi
# the history has one row per evaluation, and the JSON says how many
n=$(sed -n 's/^  "evaluations": \([0-9]*\),$/\1/p' "$tmp/j1.json")
rows=$(($(wc -l <"$tmp/h1.csv") - 1))
if [ -n "$n" ] && [ "$n" = "$rows" ]; then
  echo "ok   history_rows ($rows)"
else
  echo "FAIL history_rows: $rows rows, evaluations '$n'"
  fails=$((fails + 1))
fi

[ "$fails" = 0 ] && echo "all passed" || echo "$fails failed"
[ "$fails" = 0 ]
