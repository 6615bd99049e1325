#!/usr/bin/env python3
"""Is an experiment's reference good enough for its comparisons? A test with a second, independent reference.

Every run's MSE is measured against one reference realization R1 and corrected by R1's estimated noise (its
mean per-pixel variance of the mean, V1). Both steps assume that V1 describes R1's actual error, which can
fail for a heavy-tailed estimator (fireflies: the sample variance is then usually too small). A second
reference R2 of the same scene, rendered with another seed (so independent of R1), tests it:
  - z = sum (R1 - R2)^2 / sum (V1 + V2) over the pixels and channels is 1 in expectation when the variance
    images are right (well above 1: the references' errors are larger than they report);
  - every run image of the scene is re-scored against R1, R2 and their mean (noise (V1 + V2) / 4), and each
    label's RMSE factor against the baseline is printed for each: the geometric mean of the per-trial MSE
    ratios, as `pathlab check` states it. Factors that move with the reference by more than their intervals
    mean the comparison is limited by the reference, not by the runs.
The trials are independent (each its own seed); both references use the independent sampler, so their
variance images are those of means of independent samples.

Usage: python3 -m analysis.studies.reference_check EXPERIMENT_DIR --second R2.exr [--scene S] [--baseline LABEL]
R2.exr needs R2.variance.exr beside it, e.g. for results/caustics:
  pathlab render --scene configs/scenes/cornell-mirror.json --algorithm bdpt --spp 32768 --width 64 --seed 2 \
    --variance --out /tmp/cornell-mirror-ref2.exr
and for its veach-mis, at the experiment's resolution and crop (then --scene veach-mis):
  pathlab render --scene configs/scenes/veach-mis.json --algorithm bdpt --spp 32768 --width 96 --height 64 \
    --crop 0.2,0.8,0.44,0.8 --seed 2 --variance --out /tmp/veach-mis-ref2.exr
Needs numpy and OpenImageIO's Python module (Debian: python3-numpy, python3-openimageio).
"""
import glob
import math
import os
import re

import numpy as np

from ..pairs import log_differences
from ..results import ArgumentParser, fail, read_exr
from .images import scene_images


def factor(scores, label, baseline):
    """The RMSE factor baseline / label over the (budget or spp, trial) pairs, from (raw, corrected) MSEs: exp
    of half the mean log MSE ratio, in the errors pairs.error_basis picks (raw for every pair when some
    corrected one is not positive), and the pair count."""
    pairs = [(scores[(baseline, point, t)], e) for (l, point, t), e in scores.items()
             if l == label and (baseline, point, t) in scores]
    d, _ = log_differences(pairs)
    return (math.exp(0.5 * sum(d) / len(d)), len(d)) if d else (float("nan"), 0)


def main(argv=None):
    ap = ArgumentParser(prog="analysis.studies.reference_check", description=__doc__.split("\n")[0])
    ap.add_argument("experiment")
    ap.add_argument("--second", required=True, help="the second reference's EXR (its .variance.exr beside it)")
    ap.add_argument("--scene", default="cornell-mirror")
    ap.add_argument("--baseline", default="v1.1")
    a = ap.parse_args(argv)
    images, ref_entry, cache = scene_images(a.experiment, a.scene)
    r1 = read_exr(os.path.join(images, "reference.exr"), "reference")
    v1 = read_exr(os.path.join(cache, ref_entry["key"] + ".variance.exr"), "reference's variance (the cache's)")
    if not a.second.endswith(".exr"):
        fail(f"{a.second}: --second: expected an EXR file")
    r2 = read_exr(a.second, "second reference")
    v2 = read_exr(a.second[:-4] + ".variance.exr", "second reference's variance (render it with --variance)")
    if r2.shape != r1.shape:
        fail(f"{a.second}: --second: expected {r1.shape[1]} x {r1.shape[0]} pixels like the reference, got "
             f"{r2.shape[1]} x {r2.shape[0]}")

    z = float(np.sum((r1 - r2) ** 2) / np.sum(v1 + v2))
    print(f"# {a.scene}: the reference against a second one ({os.path.basename(a.second)})")
    print(f"sum (R1 - R2)^2 / sum (V1 + V2) = {z:.3f} (1 in expectation when the variance images are right)")
    print(f"image means: R1 {r1.mean():.6g}, R2 {r2.mean():.6g}; noise V1 {v1.mean():.3g}, V2 {v2.mean():.3g}\n")

    pattern = re.compile(r"^(?P<label>.+)-(?P<point>t[0-9.]+s|spp[0-9]+)-trial(?P<trial>[0-9]+)\.exr$")
    runs = {}
    for path in sorted(glob.glob(os.path.join(images, "*-trial*.exr"))):
        m = pattern.match(os.path.basename(path))
        if m:
            runs[(m["label"], m["point"], int(m["trial"]))] = read_exr(path, "run image")
    if not runs:
        fail(f"{images}: expected run images (LABEL-tBs-trialK.exr or LABEL-sppN-trialK.exr)")
    references = {"R1": (r1, v1), "R2": (r2, v2), "mean": (0.5 * (r1 + r2), 0.25 * (v1 + v2))}
    scores = {}  # reference -> run -> (raw MSE, MSE less the reference's noise)
    for name, (ref, var) in references.items():
        raw = {k: float(np.mean((img - ref) ** 2)) for k, img in runs.items()}
        scores[name] = {k: (e, e - float(var.mean())) for k, e in raw.items()}
    labels = sorted({k[0] for k in runs})
    print(f"| label | RMSE factor {a.baseline} / label against R1 | against R2 | against the mean | pairs |")
    print("|---|---|---|---|---|")
    for label in labels:
        sampler = label.split("+")[-1] if "+" in label else None
        baseline = f"{a.baseline}+{sampler}" if sampler else a.baseline
        if label == baseline or baseline not in labels:
            continue
        cells = [factor(scores[name], label, baseline) for name in references]
        print(f"| {label} | " + " | ".join(f"{f:.3f}" for f, _ in cells) + f" | {cells[0][1]} |")


if __name__ == "__main__":
    main()
