#!/usr/bin/env bash
# The check's size at the demo's budget: configs/experiments/demo.json run with 5 experiment seeds (each
# a fresh set of trial seeds; the cached references are shared), and `pathlab check` passes on every one.
# Usage: demo_seeds.sh PATHLAB_BINARY WORK_DIR
set -euo pipefail
bin="$1"
work="$2"
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
mkdir -p "$work"
for seed in 1 2 3 4 5; do
  config="$work/demo-seed-$seed.json"
  /usr/bin/python3 - "$root/configs/experiments/demo.json" "$config" "$seed" <<'PY'
import json, os, sys
src, dst, seed = sys.argv[1], sys.argv[2], int(sys.argv[3])
c = json.load(open(src))
base = os.path.dirname(os.path.abspath(src))
c["scenes"] = [os.path.normpath(os.path.join(base, s)) for s in c["scenes"]]
c["name"] = f"demo-seed-{seed}"
c["seed"] = seed
json.dump(c, open(dst, "w"), indent=1)
PY
  "$bin" experiment "$config" --fresh --out "$work/demo-seed-$seed" --cache "$work/cache" > "$work/demo-seed-$seed.log" 2>&1
  if ! "$bin" check "$work/demo-seed-$seed" > "$work/demo-seed-$seed.check.txt" 2>&1; then
    cat "$work/demo-seed-$seed.check.txt"
    echo "demo_seeds: the check fails for experiment seed $seed" >&2
    exit 1
  fi
  tail -n 1 "$work/demo-seed-$seed.check.txt"
done
