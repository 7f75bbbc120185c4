#!/bin/sh
# readme_numbers.sh [BUILD_DIR] [SECTION...]
#
# Reproduces every number of the README section "Optimisation": runs the commands it
# shows and prints the tables (markdown) on stdout, the commands on stderr. Sections:
#   inertia   body.inertia = off against on at the fitted c_t, rows a-f
#   fit       table 1: c_t fitted per row and for rows together, both readings
#   rows      rows b and d at the scenes' (fitted) c_t
#   optima    tables 2-4: the optimiser's optimum against the grid's (as test_conclusions)
#   design    the design example (stiffness and damping, COT, speed >= 0.5 m/s) and its grid
# Default: all of them (about 25 min on 2 cores). Run from the repository root:
#   sh tests/optimize/readme_numbers.sh build > numbers.md
#   KEEP=/tmp/n sh tests/optimize/readme_numbers.sh build optima   (keep the JSON and CSV files)
# Needs Debian's /usr/bin/python3 (JSON and CSV parsing only).
set -u
B=${1:-build}
[ $# -gt 0 ] && shift
U="$B/undulab"
PY=/usr/bin/python3
[ -x "$U" ] || { echo "readme_numbers.sh: $U not found (build first)" >&2; exit 2; }
sections=${*:-inertia fit rows optima design}
if [ -n "${KEEP:-}" ]; then # KEEP=DIR keeps every output there
  tmp=$KEEP
  mkdir -p "$tmp" || exit 1
else
  tmp=$(mktemp -d) || exit 1
  trap 'rm -rf "$tmp"' EXIT
fi

# run NAME CMD...: runs CMD (an undulab command), stdout to $tmp/NAME, echoes it on stderr.
# Exit 1 (a target missed, a constraint not met) is an answer, not an error.
run() {
  name=$1
  shift
  echo "+ $*" >&2
  nice "$@" >"$tmp/$name"
  rc=$?
  [ $rc -le 1 ] || { echo "readme_numbers.sh: '$*' exited $rc" >&2; exit 3; }
}

ROWS="a b c d e f"
CE="--set body.inertia=off --vary environment.c_t=1e-3:1:log --threads 2 --quiet --json"
W="--target speed --target power"
J="--target speed --target energy_per_cycle"

# ---- table 1 -------------------------------------------------------------------------------
fit() {
  for r in $ROWS; do
    run "fit_${r}_W" "$U" optimize scenes/celegans_$r.ini $CE $W
    run "fit_${r}_J" "$U" optimize scenes/celegans_$r.ini $CE $J
  done
  run fit_all_W "$U" optimize scenes/celegans_[a-f].ini $CE $W
  run fit_all_J "$U" optimize scenes/celegans_[a-f].ini $CE $J
  run fit_acef_J "$U" optimize scenes/celegans_a.ini scenes/celegans_c.ini scenes/celegans_e.ini \
    scenes/celegans_f.ini $CE $J
  $PY - "$tmp" <<'EOF'
import json, sys, os
d = sys.argv[1]
def load(n): return json.load(open(os.path.join(d, n)))
print("\n### Table 1: c_t per row (ratio 4.1, window [0, 20] s, body.inertia = off)\n")
print("| row | reading | fitted c_t [N s/m²] | speed misfit | power / energy misfit | evaluations |")
print("|---|---|---|---|---|---|")
for r in "abcdef":
    for rd, what in (("W", "mean power (W)"), ("J", "energy per cycle (J)")):
        j = load("fit_%s_%s" % (r, rd))
        m = {x["metric"]: x["misfit"] for x in j["misfits"]}
        other = m.get("power", m.get("energy_per_cycle"))
        print("| %s | %s | %.4g | %+.2f%% | %+.2f%% | %d |" % (r, what, j["best"]["environment.c_t"],
              100 * m["speed"], 100 * other, j["evaluations"]))
print("\n### Table 1: one c_t for several rows\n")
print("| rows | reading | fitted c_t [N s/m²] | misfits (speed, power or energy) per row | evaluations |")
print("|---|---|---|---|---|")
for n, rows, rd in (("fit_all_W", "a-f", "mean power"), ("fit_all_J", "a-f", "energy per cycle"),
                    ("fit_acef_J", "a, c, e, f", "energy per cycle")):
    j = load(n)
    per = {}
    for x in j["misfits"]:
        row = os.path.basename(x["scene"])[9]
        per.setdefault(row, []).append("%+.1f%%" % (100 * x["misfit"]))
    cells = "; ".join("%s %s" % (k, " ".join(v)) for k, v in per.items())
    print("| %s | %s | %.4g | %s | %d |" % (rows, rd, j["best"]["environment.c_t"], cells, j["evaluations"]))
EOF
}

# ---- inertia off against on at the fitted value (the scenes' c_t) ---------------------------------
inertia() {
  for r in $ROWS; do
    for i in on off; do
      run "in_${r}_$i" "$U" run scenes/celegans_$r.ini --set body.inertia=$i --json --quiet
    done
  done
  $PY - "$tmp" <<'EOF'
import json, sys, os
d = sys.argv[1]
print("\n### body.inertia = off against on (scenes' c_t, window [0, 20] s)\n")
print("| row | speed (on) [m/s] | speed: off vs on | energy per cycle: off vs on | steps on / off |")
print("|---|---|---|---|---|")
for r in "abcdef":
    a = json.load(open(os.path.join(d, "in_%s_on" % r)))
    b = json.load(open(os.path.join(d, "in_%s_off" % r)))
    print("| %s | %.5g | %+.3f%% | %+.4f%% | %d / %d |" % (r, a["speed"],
          100 * (b["speed"] / a["speed"] - 1), 100 * (b["energy_per_cycle"] / a["energy_per_cycle"] - 1),
          a["steps"], b["steps"]))
EOF
}

# ---- rows b and d at the scenes' value -----------------------------------------------------------
rows() {
  for r in $ROWS; do run "row_$r" "$U" run scenes/celegans_$r.ini --json --quiet; done
  # the rigid-body limit of the energy per cycle: row a with a joint stiffness 400x row d's
  run rigid "$U" run scenes/celegans_a.ini --set body.stiffness=1e-5 --set body.inertia=off --json --quiet
  $PY - "$tmp" <<'EOF'
import json, sys, os
d = sys.argv[1]
print("\n### Every row at the scenes' c_t (inertia on, window [0, 20] s)\n")
print("| row | k [N m/rad] | speed | paper | Δ | energy per cycle | paper | Δ | power | Δ (as W) |")
print("|---|---|---|---|---|---|---|---|---|---|")
k = {"a": 2.45e-10, "b": 2.45e-9, "c": 1.92e-10, "d": 2.27e-8, "e": 5.96e-13, "f": 4.42e-13}
for r in "abcdef":
    j = json.load(open(os.path.join(d, "row_%s" % r)))
    e = j["expect"]
    print("| %s | %.3g | %.4g | %.4g | %+.1f%% | %.4g | %.4g | %+.1f%% | %.4g | %+.0f%% |" % (
        r, k[r], j["speed"], e["speed"], 100 * (j["speed"] / e["speed"] - 1),
        j["energy_per_cycle"], e["energy_per_cycle"], 100 * (j["energy_per_cycle"] / e["energy_per_cycle"] - 1),
        j["power"], 100 * (j["power"] / e["power"] - 1)))
j = json.load(open(os.path.join(d, "rigid")))
print("\nrigid body (row a, k = 1e-5 N m/rad, inertia off): speed %.3g m/s, energy per cycle %.5g J" % (
      j["speed"], j["energy_per_cycle"]))
EOF
}

# ---- tables 2-4: the optimiser against the grid of tests/sweep/test_conclusions.c --------------------
# grid NAME SETS... -- AXES...: `undulab sweep` into $tmp/NAME.csv
grid() {
  name=$1
  shift
  args=""
  while [ "$1" != "--" ]; do args="$args --set $1"; shift; done
  shift
  for a in "$@"; do args="$args --vary $a"; done
  run "$name.csv" "$U" sweep --set run.rtol=1e-5 $args --threads 2 --quiet
}
# opt NAME SETS... -- VARS...: `undulab optimize --minimize cot --constraint speed>=0`
opt() {
  name=$1
  shift
  args=""
  while [ "$1" != "--" ]; do args="$args --set $1"; shift; done
  shift
  for a in "$@"; do args="$args --vary $a"; done
  run "$name.json" "$U" optimize --set run.rtol=1e-5 $args --minimize cot --constraint "speed>=0" \
    --threads 2 --quiet --json
}

optima() {
  for L in 0.1 0.3 1; do
    grid "t2a_$L" environment.kind=dry body.damping=0 body.length=$L -- body.stiffness=0.5,8
    opt "t2a_$L" environment.kind=dry body.damping=0 body.length=$L -- body.stiffness=0.5:8:log
  done
  for b in 0.1 1; do
    grid "t2b_$b" environment.kind=dry body.damping=$b -- body.stiffness=0.5,8 body.length=0.1,0.3,1
    opt "t2b_$b" environment.kind=dry body.damping=$b -- body.stiffness=0.5:8:log body.length=0.1:1:log
  done
  grid t2c environment.kind=viscous -- body.stiffness=0.5,8 body.damping=0,0.1,1 body.length=0.1,0.3,1
  opt t2c environment.kind=viscous -- body.stiffness=0.5:8:log body.damping=0:1 body.length=0.1:1:log
  for ek in viscous:0.5 dry:0.5 dry:8; do
    e=${ek%%:*}
    k=${ek#*:}
    grid "t2d_${e}_$k" environment.kind=$e body.stiffness=$k body.damping=0 -- body.mass=0.1,0.5,2,6,12
    opt "t2d_${e}_$k" environment.kind=$e body.stiffness=$k body.damping=0 -- body.mass=0.1:12:log
  done
  for w in 1.5707963267948966 3.1415926535897931 12.566370614359172 25.132741228718345; do
    grid "t4a_$w" environment.kind=dry run.end=10 gait.omega=$w -- gait.amplitude_deg=10,20,30,40
    opt "t4a_$w" environment.kind=dry run.end=10 gait.omega=$w -- gait.amplitude_deg=10:40
  done
  # the same beyond the grid's box where its optimum is on the box's edge
  for w in 1.5707963267948966 3.1415926535897931; do
    opt "t4a_wide_$w" environment.kind=dry run.end=10 gait.omega=$w -- gait.amplitude_deg=10:90
  done
  opt t2a_wide_1 environment.kind=dry body.damping=0 body.length=1 -- body.stiffness=0.05:8:log
  opt t2d_wide_dry_8 environment.kind=dry body.stiffness=8 body.damping=0 -- body.mass=0.1:100:log
  grid t4b environment.kind=viscous body.length=1 run.end=10 -- gait.amplitude_deg=10,20,30,40 \
    gait.omega=1.5707963267948966,3.1415926535897931,12.566370614359172,25.132741228718345
  opt t4b environment.kind=viscous body.length=1 run.end=10 -- gait.amplitude_deg=10:40 \
    gait.omega=1.5707963267948966:25.132741228718345:log
  $PY - "$tmp" <<'EOF'
import csv, json, sys, os
d = sys.argv[1]
def gbest(name):
    rows = [r for r in csv.DictReader(l for l in open(os.path.join(d, name + ".csv")) if not l.startswith("#")) if r["status"] == "ok"]
    keys = [k for k in rows[0] if k not in ("index", "status") and not k.startswith("native.") and k != "message"]
    fwd = [r for r in rows if float(r["native.speed"]) >= 0]
    b = min(fwd, key=lambda r: float(r["native.cot"]))
    return ", ".join("%s = %s" % (k.split(".")[1], b[k]) for k in keys), float(b["native.cot"]), len(rows)
def obest(name):
    j = json.load(open(os.path.join(d, name + ".json")))
    x = ", ".join("%s = %.4g" % (k.split(".")[1], v if abs(v) > 1e-12 else 0) for k, v in j["best"].items())
    if not j["feasible"]:
        x += " (INFEASIBLE)"
    return x, j["objective"], j["evaluations"], j["metrics"]["speed"], j["feasible"]
rows = [
    ("T2 dry, b = 0, L = 0.1 m: optimum stiffness", "t2a_0.1"),
    ("T2 dry, b = 0, L = 0.3 m", "t2a_0.3"),
    ("T2 dry, b = 0, L = 1 m", "t2a_1"),
    ("T2 dry, b = 0.1: stiff and long", "t2b_0.1"),
    ("T2 dry, b = 1: stiff and long", "t2b_1"),
    ("T2 viscous: low damping, low stiffness, long", "t2c"),
    ("T2 viscous, k = 0.5, b = 0: optimum mass", "t2d_viscous_0.5"),
    ("T2 dry, k = 0.5, b = 0: optimum mass", "t2d_dry_0.5"),
    ("T2 dry, k = 8, b = 0: optimum mass", "t2d_dry_8"),
    ("T4 dry, ω = π/2: high amplitude", "t4a_1.5707963267948966"),
    ("T4 dry, ω = π", "t4a_3.1415926535897931"),
    ("T4 dry, ω = 4π", "t4a_12.566370614359172"),
    ("T4 dry, ω = 8π", "t4a_25.132741228718345"),
    ("T4 viscous, L = 1 m: low amplitude, low frequency", "t4b"),
]
print("\n### Tables 2-4: optimum of the grid against the optimiser's (COT, forward runs: speed >= 0)\n")
print("| statement | grid (points) | grid best | COT | optimiser (evaluations) | COT | Δ COT |")
print("|---|---|---|---|---|---|---|")
for label, n in rows:
    gx, gc, gn = gbest(n)
    ox, oc, oe, osp, feas = obest(n)
    print("| %s | %d | %s | %.4g | %s (%d) | %.4g | %+.1f%% |" % (label, gn, gx, gc, ox, oe, oc, 100 * (oc / gc - 1)))
print("\nwider boxes where the optimum is on the grid's edge:\n")
for label, n in (("T4 dry, ω = π/2, amplitude 10-90°", "t4a_wide_1.5707963267948966"),
                 ("T4 dry, ω = π, amplitude 10-90°", "t4a_wide_3.1415926535897931"),
                 ("T2 dry, b = 0, L = 1 m, k 0.05-8", "t2a_wide_1"),
                 ("T2 dry, k = 8, b = 0, M 0.1-100 kg", "t2d_wide_dry_8")):
    ox, oc, oe, osp, feas = obest(n)
    print("- %s: %s, COT %.4g (%d evaluations)" % (label, ox, oc, oe))
EOF
}

# ---- the design example ----------------------------------------------------------------------------
design() {
  run design.json "$U" optimize --vary body.stiffness=0.1:20:log --vary body.damping=0:2 \
    --minimize cot --constraint "speed>=0.5" --threads 2 --quiet --json
  run design1.json "$U" optimize --vary body.stiffness=0.1:20:log --vary body.damping=0:2 \
    --minimize cot --constraint "speed>=1" --threads 2 --quiet --json
  run design.csv "$U" sweep --vary body.stiffness=0.1:20:25:log --vary body.damping=0:2:21 \
    --threads 2 --quiet
  $PY - "$tmp" <<'EOF'
import csv, json, sys, os
d = sys.argv[1]
j = json.load(open(os.path.join(d, "design.json")))
rows = [r for r in csv.DictReader(l for l in open(os.path.join(d, "design.csv")) if not l.startswith("#")) if r["status"] == "ok"]
feas = [r for r in rows if float(r["native.speed"]) >= 0.5]
b = min(feas, key=lambda r: float(r["native.cot"]))
print("\n### Design example: base dry body, minimise COT subject to speed >= 0.5 m/s\n")
print("| | k [N m/rad] | b [N m s/rad] | COT [J/(kg m)] | speed [m/s] | efficiency | runs |")
print("|---|---|---|---|---|---|---|")
m = j["metrics"]
print("| optimiser (%s, %d starts) | %.4g | %.4g | %.4g | %.4g | %.4g | %d |" % (j["algorithm"], j["starts"],
      j["best"]["body.stiffness"], j["best"]["body.damping"], j["objective"], m["speed"], m["efficiency"],
      j["evaluations"]))
print("| grid 25 x 21 (best with speed >= 0.5) | %.4g | %.4g | %.4g | %.4g | %.4g | %d |" % (
      float(b["body.stiffness"]), float(b["body.damping"]), float(b["native.cot"]), float(b["native.speed"]),
      float(b["native.efficiency"]), len(rows)))
j1 = json.load(open(os.path.join(d, "design1.json")))
m1 = j1["metrics"]
feas1 = [r for r in rows if float(r["native.speed"]) >= 1]
b1 = min(feas1, key=lambda r: float(r["native.cot"]))
print("| optimiser, speed >= 1 m/s (%s, %d starts) | %.4g | %.4g | %.4g | %.6g | %.4g | %d |" % (j1["algorithm"],
      j1["starts"], j1["best"]["body.stiffness"], j1["best"]["body.damping"], j1["objective"], m1["speed"],
      m1["efficiency"], j1["evaluations"]))
print("| grid, best with speed >= 1 m/s | %.4g | %.4g | %.4g | %.4g | %.4g | %d |" % (
      float(b1["body.stiffness"]), float(b1["body.damping"]), float(b1["native.cot"]), float(b1["native.speed"]),
      float(b1["native.efficiency"]), len(rows)))
print("\nlocal searches: " + "; ".join("start %d: %.4g at k = %.4g, b = %.4g (%s)" % (
      s["start"], s["objective"] if s["objective"] is not None else float("nan"),
      s["x"]["body.stiffness"], s["x"]["body.damping"], s["stop"]) for s in j["local"] if s["x"]))
EOF
}

for s in $sections; do
  case $s in
    inertia | fit | rows | optima | design) $s ;;
    *) echo "readme_numbers.sh: unknown section '$s'" >&2; exit 2 ;;
  esac
done
