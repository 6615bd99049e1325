#!/usr/bin/env python3
"""The solid_angle_threshold of light_sampling = auto, chosen from a pilot (configs/experiments/
lights-auto-pilot.json). Its labels are `area`, `solid-angle` and `auto-T` for thresholds T (sr), at one time
budget, every label with the same sampler.

Rule (fixed in the pilot's configuration before its first run): for each threshold T and scene, the ratio of
auto-T's mean corrected MSE over trials to the smaller of area's and solid angle's; the threshold chosen is the
one whose worst ratio over the scenes is the smallest. Each ratio's 95% interval is a bootstrap over the trials
(independent renders, 2000 resamples, fixed seed; the trials of a label share nothing but the scene), resampling
each label's trials on its own: it says how far the choice can be trusted, it does not change it.

Usage: python3 -m analysis.studies.auto_threshold DIR (an experiment folder with runs.csv)
"""
import csv
import os
import re

import numpy as np

from ..results import ArgumentParser, fail


def load(folder):
    path = os.path.join(folder, "runs.csv")
    if not os.path.isfile(path):
        fail(f"analysis.studies.auto_threshold: {path}: expected an experiment's runs.csv")
    runs = {}
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            try:
                runs.setdefault(row["scene"], {}).setdefault(row["label"], []).append(float(row["mse_corrected"]))
            except (KeyError, ValueError):
                fail(f"analysis.studies.auto_threshold: {path}: expected the columns scene, label, mse_corrected")
    return runs


def strip(label):
    return label.split("+")[0]  # the sampler the driver appends


def main(argv=None):
    ap = ArgumentParser(prog="analysis.studies.auto_threshold",
                        description="light_sampling = auto's threshold from its pilot")
    ap.add_argument("folder", help="the pilot's experiment folder")
    runs = load(ap.parse_args(argv).folder)
    rng = np.random.default_rng(1)
    worst = {}
    print("| scene | threshold (sr) | auto's MSE over the better of area's and solid angle's [95% bootstrap] |"
          " the better |")
    print("|---|---|---|---|")
    for scene, labels in sorted(runs.items()):
        by = {strip(k): np.array(v) for k, v in labels.items()}
        if "area" not in by or "solid-angle" not in by:
            fail(f"analysis.studies.auto_threshold: {scene}: expected the labels area and solid-angle")
        better = min(("area", "solid-angle"), key=lambda k: by[k].mean())
        base = by[better]
        for name in sorted((k for k in by if re.fullmatch(r"auto-[0-9.e+-]+", k)), key=lambda k: float(k[5:])):
            t = float(name[5:])
            a = by[name]
            ratio = a.mean() / base.mean()
            boot = [rng.choice(a, a.size).mean() / rng.choice(base, base.size).mean() for _ in range(2000)]
            lo, hi = np.percentile(boot, [2.5, 97.5])
            worst[t] = max(worst.get(t, 0.0), ratio)
            print(f"| {scene} | {t:g} | {ratio:.4g} [{lo:.4g}, {hi:.4g}] | {better} |")
    if not worst:
        fail("analysis.studies.auto_threshold: expected labels auto-T")
    print()
    for t in sorted(worst):
        print(f"threshold {t:g} sr: worst ratio over the scenes {worst[t]:.4g}")
    chosen = min(worst, key=worst.get)
    print(f"chosen: {chosen:g} sr (worst ratio {worst[chosen]:.4g})")


if __name__ == "__main__":
    main()
