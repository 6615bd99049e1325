#!/usr/bin/env python3
"""Is a render's own variance image honest? Given K renders of one scene that differ only in the seed, each
written with `pathlab render --variance`, compares the variance of each pixel across the seeds with the mean
of the renders' own per-pixel variance-of-the-mean images.

Statistic: R = sum over (pixel, channel) of the across-seed sample variance (K - 1 degrees of freedom)
divided by the sum of the mean predicted variance. Both sums are unbiased for the same total when the
samples of a pixel are independent, so R estimates 1. Pixels are independent of each other (each has its own
streams), so the 95% interval is a bootstrap over pixels (2000 resamples, fixed seed), which accounts for
the few high-variance pixels (a light's edges under the box filter) that dominate both sums.

Usage: python3 -m analysis.studies.variance_ratio RENDER.exr... (each with RENDER.variance.exr beside it)
Needs numpy, and the pathlab module or OpenImageIO's Python binding (Debian: python3-numpy, python3-openimageio).
"""
import numpy as np

from ..results import ArgumentParser, fail, read_image


def read(path):
    try:
        return read_image(path).astype(np.float64).reshape(-1, 3)
    except IOError as e:
        fail(str(e))


def main(argv=None):
    ap = ArgumentParser(prog="analysis.studies.variance_ratio", description="Is a render's own variance image honest?")
    ap.add_argument("renders", nargs="+", help="RENDER.exr, each with RENDER.variance.exr beside it")
    paths = ap.parse_args(argv).renders
    if len(paths) < 2:
        fail("analysis.studies.variance_ratio: expected at least 2 renders")
    means = np.stack([read(p) for p in paths])
    predicted = np.stack([read(p[:-4] + ".variance.exr" if p.endswith(".exr") else p + ".variance.exr") for p in paths])
    across = means.var(axis=0, ddof=1).sum(axis=1)  # per pixel, summed over channels
    pred = predicted.mean(axis=0).sum(axis=1)
    ratio = across.sum() / pred.sum()
    rng = np.random.default_rng(1)
    n = across.size
    boot = np.empty(2000)
    for b in range(boot.size):
        idx = rng.integers(0, n, n)
        boot[b] = across[idx].sum() / pred[idx].sum()
    lo, hi = np.percentile(boot, [2.5, 97.5])
    print(f"seeds {len(paths)}  pixels {n}  variance across seeds / predicted: {ratio:.4f} "
          f"[{lo:.4f}, {hi:.4f}] (95% bootstrap over pixels)")


if __name__ == "__main__":
    main()
