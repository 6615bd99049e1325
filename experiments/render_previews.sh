#!/usr/bin/env bash
# Regenerates the scene previews of results/scenes/ (docs/scenes.md): every scene with v1.1 at 256 x 256
# (veach-mis at 384 x 256, corridor-lights at 512 x 256), and the caustic study of cornell-mirror: a high-spp reference and every
# algorithm at 16 spp. Usage: experiments/render_previews.sh [path/to/pathlab]
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
bin="${1:-build/release/bin/pathlab}"
out=results/scenes
mkdir -p "$out"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
for scene in configs/scenes/*.json; do
  name=$(basename "$scene" .json)
  size=(--width 256 --height 256)
  [ "$name" = veach-mis ] && size=(--width 384 --height 256)
  [ "$name" = corridor-lights ] && size=(--width 512 --height 256)
  "$bin" render --scene "$scene" --algorithm v1.1 --spp 1024 --seed 1 "${size[@]}" --out "$tmp/$name.exr"
  cp "$tmp/$name.png" "$out/$name.png"
done
"$bin" render --scene configs/scenes/cornell-mirror.json --algorithm v1.1 --spp 8192 --seed 2 --width 256 \
  --out "$tmp/mirror-ref.exr"
cp "$tmp/mirror-ref.png" "$out/cornell-mirror-reference-8192spp.png"
# Every registered algorithm; its required parameters (v0's max_depth, the only one) set to 20.
"$bin" algorithms --json | /usr/bin/python3 -c '
import json, sys
for v in json.load(sys.stdin): print(v["name"], " ".join(f"--set {k}=20" for k in v["required"]))' >"$tmp/algorithms"
while read -r v extra_args; do
  read -ra extra <<<"$extra_args"
  "$bin" render --scene configs/scenes/cornell-mirror.json --algorithm "$v" "${extra[@]}" --spp 16 --seed 3 \
    --width 256 --out "$tmp/mirror-$v.exr"
  cp "$tmp/mirror-$v.png" "$out/cornell-mirror-$v-16spp.png"
done <"$tmp/algorithms"
