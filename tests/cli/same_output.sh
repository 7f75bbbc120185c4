#!/bin/sh
# same_output.sh CMD [ARG...]
#
# Determinism: runs CMD twice; stdout must be byte-identical. If an argument is
# "--trajectory FILE", the two trajectory files must be identical too (the second
# run writes FILE.2).
set -u
tmp=$(mktemp -d) || exit 1
trap 'rm -rf "$tmp"' EXIT
traj=
prev=
for a in "$@"; do
  [ "$prev" = "--trajectory" ] && traj=$a
  prev=$a
done
"$@" >"$tmp/a" || { echo "FAIL: first run exited $?"; exit 1; }
[ -n "$traj" ] && mv "$traj" "$tmp/traj_a"
"$@" >"$tmp/b" || { echo "FAIL: second run exited $?"; exit 1; }
[ -n "$traj" ] && mv "$traj" "$tmp/traj_b"
[ -s "$tmp/a" ] || { echo "FAIL: no output"; exit 1; }
if ! cmp "$tmp/a" "$tmp/b"; then
  echo "FAIL: stdout differs between two runs"; diff "$tmp/a" "$tmp/b" | head -20; exit 1
fi
if [ -n "$traj" ] && ! cmp "$tmp/traj_a" "$tmp/traj_b"; then
  echo "FAIL: trajectories differ between two runs"; exit 1
fi
echo "ok: $(wc -c <"$tmp/a") bytes identical${traj:+, trajectory $(wc -l <"$tmp/traj_a") lines identical}"
