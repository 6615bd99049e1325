#!/usr/bin/env bash
# Is the render's own variance image honest on the Cornell box? Renders SEEDS seeds of v1.1 with the
# independent sampler and the box pixel filter, each with --variance, and compares the variance across the
# seeds with the renders' predicted variance of the mean (analysis/studies/variance_ratio.py: the ratio of sums with
# a bootstrap interval over pixels). The image is 64 x 64 cropped to the 16 x 6 pixels around the light's
# front edge, which carry nearly all of the full image's variance (pixel coverage of the light); a full
# 64 x 64 image has too few effective pixels for 8 or 32 seeds to resolve a few percent.
# Usage: experiments/variance_ratio.sh SPP SEEDS [path/to/pathlab]      (results/samplers/README.md)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
spp="${1:?spp}" seeds="${2:?seeds}" bin="${3:-build/release/bin/pathlab}"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cat >"$tmp/edge.json" <<JSON
{"extends": "$PWD/configs/scenes/cornell-box.json",
 "film": {"width": 64, "height": 64, "crop": [0.375, 0.625, 0.09375, 0.1875]}}
JSON
files=()
for seed in $(seq 1 "$seeds"); do
  "$bin" render --scene "$tmp/edge.json" --algorithm v1.1 --spp "$spp" --seed "$seed" --variance \
    --out "$tmp/r-$seed.exr" >/dev/null
  files+=("$tmp/r-$seed.exr")
done
echo "cornell-box light edge, v1.1, independent, box filter, $spp spp:"
/usr/bin/python3 -m analysis.studies.variance_ratio "${files[@]}"
