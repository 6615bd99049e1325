#!/usr/bin/python3
"""python3 -m analysis.studies.strategy_grid BASE.exr OUT.png: the strategy images of one bdpt render as a grid (Veach 1997, fig. 10.4).

`pathlab render --algorithm bdpt --set strategy_images=true --out BASE.exr` writes BASE.k<k>-s<s>-t<t>.exr (the
strategy's MIS-weighted contribution) and BASE.k<k>-s<s>-t<t>-unweighted.exr (what the strategy alone
estimates) for paths of k = 1..4 edges. This draws row k, column s: the weighted images on the left half, the
unweighted on the right, every image at one exposure (the mean of the full image, BASE.exr, mapped to 0.18) so
that brightness compares across the grid. The weighted images of a row sum to the k-edge part of the image.
"""
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..results import ArgumentParser, fail, read_image  # noqa: E402

EDGES = 4


def read(path):
    try:
        return read_image(path)
    except IOError as e:
        fail(str(e))


def display(img, scale):
    return np.clip(img * scale, 0.0, 1.0) ** (1.0 / 2.2)


def main(argv=None):
    ap = ArgumentParser(prog="analysis.studies.strategy_grid", description="The strategy images of a bdpt render as a grid.")
    ap.add_argument("base", help="the render, BASE.exr, with its strategy images BASE.k<k>-s<s>-t<t>[-unweighted].exr")
    ap.add_argument("out", help="the grid, a PNG")
    a = ap.parse_args(argv)
    base, out = a.base, a.out
    stem = base[:-4] if base.endswith(".exr") else base
    full = read(stem + ".exr")
    scale = 0.18 / max(float(full.mean()), 1e-12)
    cols = EDGES + 1
    fig, axes = plt.subplots(EDGES, 2 * cols, figsize=(2 * cols * 1.6, EDGES * 1.75))
    for k in range(1, EDGES + 1):
        for s in range(cols):
            for half, suffix in ((0, ""), (1, "-unweighted")):
                ax = axes[k - 1][half * cols + s]
                ax.set_xticks([])
                ax.set_yticks([])
                t = k + 1 - s
                path = f"{stem}.k{k}-s{s}-t{t}{suffix}.exr"
                if s > k or not os.path.exists(path):
                    ax.axis("off")
                    continue
                ax.imshow(display(read(path), scale))
                ax.set_title(f"k={k} ({s},{t})" + (" unw." if half else ""), fontsize=7)
    fig.suptitle("bdpt strategy images: weighted (left) and unweighted (right); row k = path edges, column s = "
                 "light vertices", fontsize=9)
    fig.tight_layout(rect=(0, 0, 1, 0.95))
    fig.savefig(out, dpi=80)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
