#!/bin/sh
# missing_modules.sh UNDULAB SCENES: with UL_MODULE_PATH pointing at an empty directory
# no module can be found. The commands that need one exit 3 and say so (nothing on
# stdout); the native engine's commands still work.
set -u
U=$1
S=$2
D=$(mktemp -d)
trap 'rm -rf "$D"' EXIT
export UL_MODULE_PATH="$D"
fail=0
expect() { # CODE ERE CMD...
  code=$1
  ere=$2
  shift 2
  "$@" >"$D/out" 2>"$D/err"
  rc=$?
  if [ "$rc" != "$code" ] || { [ -n "$ere" ] && ! grep -Eq -e "$ere" "$D/err"; }; then
    echo "FAIL: $* -> exit $rc (expected $code), stderr: $(cat "$D/err")"
    fail=1
  elif [ "$code" = 3 ] && [ -s "$D/out" ]; then
    echo "FAIL: $* printed on stdout"
    fail=1
  else
    echo "ok: $* -> $rc"
  fi
}
expect 0 "" "$U" run --set run.end=0.1 --quiet
expect 0 "" "$U" sweep --set environment.kind=viscous --set run.end=0.1 --vary body.length=0.3,0.5 --quiet
expect 0 "" "$U" compare "$S/base_viscous.ini" --engines native --set run.end=0.1 --no-gates
expect 0 "" "$U" bench --help
expect 3 "is not available: (module libul_bullet.* not found|built without Bullet)" "$U" run --engine bullet --set run.end=0.1
expect 3 "is not available" "$U" compare "$S/base_viscous.ini" --set run.end=0.1
expect 3 "(--engines bullet: the Bullet twin is not available|unknown engine)" "$U" sweep --engines native,bullet --vary body.length=0.3,0.5 --quiet
expect 3 "undulab render: this command is not available: module undulab-render.so not found" "$U" render --help
expect 3 "undulab figure: this command is not available: module undulab-figure.so not found" "$U" figure --list
expect 3 "this command is not available" "$U" sweep --bench-fig4
exit $fail
