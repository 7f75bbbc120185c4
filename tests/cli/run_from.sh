#!/bin/sh
# run_from.sh UNDULAB [ARG...]
#
# Provenance (issue 17): `UNDULAB run ARG... --json` saves a result; `UNDULAB run --from
# that.json --json` must print the same bytes, and its table the same lines. The saved
# JSON must name its version, revision and inputs, and list the --set keys as set.
set -u
u=$1
shift
tmp=$(mktemp -d) || exit 1
trap 'rm -rf "$tmp"' EXIT
"$u" run "$@" --json --quiet >"$tmp/a.json" || { echo "FAIL: run exited $?"; exit 1; }
for k in '"version": "' '"revision": "' '"inputs": {' '"keys": {' '"set": \['; do
  grep -q "$k" "$tmp/a.json" || { echo "FAIL: no $k in the run JSON"; cat "$tmp/a.json"; exit 1; }
done
# every --set key of the command line appears in inputs.set (its canonical spelling)
for a in "$@"; do
  case $a in
    run.*=*|body.*=*|environment.*=*|expect.*=*|bullet.*=*)
      key=${a%%=*}
      grep "\"set\": \[" "$tmp/a.json" | grep -q "\"$key\"" ||
        { echo "FAIL: $key not in inputs.set"; grep '"set": \[' "$tmp/a.json"; exit 1; } ;;
  esac
done
# the rerun, from a copy in another directory (the scene file is not read again)
mkdir "$tmp/elsewhere" && cp "$tmp/a.json" "$tmp/elsewhere/saved.json"
(cd "$tmp/elsewhere" && "$u" run --from saved.json --json --quiet) >"$tmp/b.json" ||
  { echo "FAIL: run --from exited $?"; exit 1; }
cmp "$tmp/a.json" "$tmp/b.json" || { echo "FAIL: run --from gives other bytes"; diff "$tmp/a.json" "$tmp/b.json" | head -20; exit 1; }
"$u" run "$@" --quiet >"$tmp/a.txt" && "$u" run --from "$tmp/a.json" --quiet >"$tmp/b.txt" ||
  { echo "FAIL: table run exited $?"; exit 1; }
cmp "$tmp/a.txt" "$tmp/b.txt" || { echo "FAIL: the tables differ"; diff "$tmp/a.txt" "$tmp/b.txt"; exit 1; }
echo "ok: run --from $(wc -c <"$tmp/a.json") bytes identical ($*)"
