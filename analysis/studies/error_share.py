#!/usr/bin/env python3
"""Where an equal-time experiment's squared error sits, by pixel class, and what that bounds.

For one scene of an experiment written with `write_images`, splits each label's trial-mean squared error per
pixel (the reference's own variance per pixel removed, as mse_corrected does) into three classes:
  - mirror: pixels whose centre's camera ray first hits a mirror: the zero pixels of MASK (a render of the scene
    with its mirrors made black, through the pixel centres) that are not zero in the reference;
  - light: pixels whose reference radiance exceeds --light (the light and its mirror images);
  - rest: all other pixels.
A path seen through a mirror that reaches the light through another mirror is sampled only by the strategy
that follows the camera subpath to the emitter (s = 0), the one v1.1 also has; so in those pixels no
bidirectional strategy reduces the error per sample, and per unit time an algorithm that costs more per sample
does worse. The bound: if an algorithm had v1.1's error per unit time in the mirror and light pixels and no error
anywhere else, its whole-image RMSE ratio against v1.1 would be 1 / sqrt(v1.1's share of its error there).

The trials are independent (each has its own seed); the 95% intervals are bootstraps over them (2000 resamples,
fixed seed). No per-pixel variance of a correlated sampler enters: the reference is rendered with the
independent sampler, and its variance image is that of a mean of independent samples.

Usage: python3 -m analysis.studies.error_share EXPERIMENT_DIR [--scene S] [--mask EXR] [--baseline LABEL] [--light L]
The mask of results/caustics (default EXPERIMENT_DIR/mirrors-black.exr) is made by
  pathlab render --scene results/caustics/mirrors-black.json --algorithm v1.1 --spp 64 --pixel-filter point \
    --width 64 --height 64 --seed 1 --out results/caustics/mirrors-black.exr
Needs numpy and OpenImageIO's Python module (Debian: python3-numpy, python3-openimageio).
"""
import glob
import os
import re

import numpy as np

from ..results import ArgumentParser, fail, read_exr
from .images import scene_images
from ..stats import bootstrap_interval


def read(path, what):
    """The channel mean of an EXR."""
    return read_exr(path, what).mean(axis=2)


def pixel_classes(a, ref):
    """{mirror, light, rest}: boolean masks of the pixels a mirror covers (black in the mask render), of the
    light's (reference above --light) and of the rest."""
    mask_path = a.mask or os.path.join(a.experiment, "mirrors-black.exr")
    if not os.path.isfile(mask_path):
        fail(f"{mask_path}: expected the mask render (see this script's usage)")
    mask = read(mask_path, "mask")
    if mask.shape != ref.shape:
        fail(f"{mask_path}: expected {ref.shape[1]} x {ref.shape[0]} pixels like the reference, got "
             f"{mask.shape[1]} x {mask.shape[0]}")
    mirror = (mask <= 0.0) & (ref > 0.0)
    light = (ref > a.light) & ~mirror
    return {"mirror": mirror, "light": light, "rest": ~mirror & ~light}


def squared_errors(images, ref_var):
    """label+sampler -> budget -> [per-trial squared-error images, the reference's variance removed]."""
    runs = {}
    pattern = re.compile(r"^(?P<label>.+)-t(?P<budget>[0-9.]+)s-trial(?P<trial>[0-9]+)-sqerr\.exr$")
    for path in sorted(glob.glob(os.path.join(images, "*-sqerr.exr"))):
        m = pattern.match(os.path.basename(path))
        if m:
            runs.setdefault(m["label"], {}).setdefault(m["budget"], []).append(read(path, "squared-error image") - ref_var)
    if not runs:
        fail(f"{images}: expected equal-time squared-error images (LABEL-tBs-trialK-sqerr.exr)")
    return runs


def ratio(sel, ps):
    """The RMSE ratio baseline / label over the pixels sel, from (baseline, label) squared-error image pairs."""
    return float(np.sqrt(np.sum(np.mean([p[0] for p in ps], axis=0)[sel]) /
                         np.sum(np.mean([p[1] for p in ps], axis=0)[sel])))


def share_rows(a, runs, classes):
    """The table's rows: each label's and budget's error shares by class, and its RMSE ratios to the baseline."""
    mirror, light, rest = classes["mirror"], classes["light"], classes["rest"]
    for label in sorted(runs):
        sampler = label.split("+")[-1]
        base = runs.get(f"{a.baseline}+{sampler}")
        for budget in sorted(runs[label], key=float):
            trials = runs[label][budget]
            mean = np.mean(trials, axis=0)
            shares = [float(np.sum(mean[c]) / np.sum(mean)) for c in classes.values()]
            row = f"| {label} | {budget} s | " + " | ".join(f"{s:.2f}" for s in shares)
            if base and budget in base and label != f"{a.baseline}+{sampler}":
                pairs = list(zip(base[budget], trials))
                cells = []
                for sel in (np.ones_like(rest), mirror | light, rest):
                    lo, hi = bootstrap_interval(pairs, lambda ps, sel=sel: ratio(sel, ps))
                    cells.append(f"{ratio(sel, pairs):.2f} [{lo:.2f}, {hi:.2f}]")
                row += " | " + " | ".join(cells) + " |"
            else:
                row += " | | | |"
            yield row


def bound_lines(a, runs, classes):
    """The baseline's bound: its whole-image RMSE ratio were its error outside the mirror and light pixels 0."""
    lit = classes["mirror"] | classes["light"]

    def bound(ts):
        e = np.mean(ts, axis=0)
        return float(1.0 / np.sqrt(np.sum(e[lit]) / np.sum(e)))
    for label in sorted(runs):
        if not label.startswith(a.baseline + "+"):
            continue
        for budget in sorted(runs[label], key=float):
            trials = runs[label][budget]
            lo, hi = bootstrap_interval(trials, bound)
            yield f"- {label}, {budget} s: {bound(trials):.2f} [{lo:.2f}, {hi:.2f}]"


def main(argv=None):
    ap = ArgumentParser(prog="analysis.studies.error_share", description=__doc__.split("\n")[0])
    ap.add_argument("experiment")
    ap.add_argument("--scene", default="cornell-mirror")
    ap.add_argument("--mask", default=None, help="default: EXPERIMENT/mirrors-black.exr")
    ap.add_argument("--baseline", default="v1.1")
    ap.add_argument("--light", type=float, default=1.0)
    a = ap.parse_args(argv)
    images, ref_entry, cache = scene_images(a.experiment, a.scene)
    ref = read(os.path.join(images, "reference.exr"), "reference")
    var_path = os.path.join(cache, ref_entry["key"] + ".variance.exr")
    ref_var = read(var_path, "reference's variance") if os.path.isfile(var_path) else np.zeros_like(ref)
    classes = pixel_classes(a, ref)
    runs = squared_errors(images, ref_var)
    print(f"# {a.scene}: squared error by pixel class (reference variance removed)")
    print(f"pixels: mirror {int(classes['mirror'].sum())}, light {int(classes['light'].sum())} (reference >"
          f" {a.light}), rest {int(classes['rest'].sum())}; 95% intervals: bootstrap over trials\n")
    print("| label | budget | share: mirror | light | rest | RMSE ratio " + a.baseline +
          " / label: whole | mirror + light | rest |")
    print("|---|---|---|---|---|---|---|---|")
    for row in share_rows(a, runs, classes):
        print(row)
    print(f"\nBound: an algorithm with {a.baseline}'s error per unit time in the mirror and light pixels and none "
          "elsewhere has a whole-image RMSE ratio of 1 / sqrt(" + a.baseline + "'s share there):")
    for line in bound_lines(a, runs, classes):
        print(line)


if __name__ == "__main__":
    main()
