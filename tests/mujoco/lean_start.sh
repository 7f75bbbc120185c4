#!/bin/sh
# lean_start.sh UNDULAB SCENES [FULL]: MuJoCo is loaded only when its engine runs. The
# native commands (and the scene checks of a [mujoco] section) open no libmujoco nor
# the engine's module; `run --engine mujoco` opens both (the dynamic loader's list of
# the libraries it initialises, LD_DEBUG=libs; from the static front end UNDULAB, in the
# full program it hands over to). FULL, the full program, is checked the same way when
# given. Exits 1 naming the command.
set -u
S=$2
fail=0
libs() { LD_DEBUG=libs "$@" 2>&1 >/dev/null | grep -E 'calling init: ' | sed 's/.*calling init: //'; }
absent() {
  bad=$(libs "$@" | grep -E 'libmujoco|libul_mujoco')
  if [ -n "$bad" ]; then echo "FAIL: $* loads: $bad"; fail=1; else echo "ok: $* (no MuJoCo)"; fi
}
present() {
  got=$(libs "$@")
  if printf '%s\n' "$got" | grep -q libmujoco && printf '%s\n' "$got" | grep -q libul_mujoco; then
    echo "ok: $* (MuJoCo loaded)"
  else
    echo "FAIL: $* did not load libmujoco and libul_mujoco"; fail=1
  fi
}
for U in "$1" ${3:+"$3"}; do
  absent "$U" run --set run.end=0.01 --quiet
  absent "$U" run --help
  absent "$U" run "$S/base_viscous.ini" --set mujoco.integrator=euler --set run.end=0.01 --quiet
  absent "$U" compare "$S/base_viscous.ini" --engines native --set run.end=0.1
  present "$U" run "$S/base_viscous.ini" --engine mujoco --set run.end=0.01 --quiet
done
exit $fail
