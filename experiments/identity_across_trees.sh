#!/usr/bin/env bash
# Renders configs/experiments/identity-furnace.json with the trees of the given revisions and the current one,
# on this machine, and prints each run's bias: equal figures mean the renderer did not change them, so values
# that differ between committed results of those revisions came from the machines.
#   experiments/identity_across_trees.sh 1b0ced2 1104de5
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
work="${TMPDIR:-/tmp}/pathlab-identity"
mkdir -p "$work"
trees=("$root")
for rev in "$@"; do
  tree="$work/tree-$rev"
  [ -d "$tree" ] || git -C "$root" worktree add -f "$tree" "$rev" >/dev/null
  (cd "$tree" && cmake --preset release >/dev/null && ninja -C build/release pathlab >/dev/null)
  trees+=("$tree")
done
for tree in "${trees[@]}"; do
  rm -rf "$work/out"
  "$tree/build/release/bin/pathlab" experiment "$root/configs/experiments/identity-furnace.json" --out "$work/out" \
    --cache "$work/cache-$(basename "$tree")" --committed "$work/none" >/dev/null 2>&1 ||
    "$tree/build/release/bin/pathlab" experiment "$root/configs/experiments/identity-furnace.json" --out "$work/out" \
      --cache "$work/cache-$(basename "$tree")" >/dev/null 2>&1
  echo "$(git -C "$tree" rev-parse --short HEAD): $(python3 -c '
import csv, sys
print(" ".join(r["bias"] for r in csv.DictReader(open(sys.argv[1]))))' "$work/out/runs.csv")"
done
