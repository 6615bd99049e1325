#!/usr/bin/python3
"""pathlab plot DIR: regenerates every plot of an experiment from its CSV files alone, into DIR/plots/.

Per scene: RMSE against spp (log-log, 95% confidence bands, fitted slope in the legend); RMSE against
time and the efficiency 1 / (MSE t); both RMSE plots draw the reference's own noise, the floor that raw RMSE
reaches; the rays-per-pixel cost table (Markdown and CSV); and, where the
experiment wrote images (write_images), a grid of the reference, each algorithm at a low and a high spp,
and its squared-error heat map.
"""
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .catalog import Catalog  # noqa: E402
from .results import ArgumentParser, convergence_slope, open_results, read_exr  # noqa: E402

# The algorithm sets the colour: its place among the algorithms registered when the experiment ran (the
# manifest's list), the ladder's first in its order (the catalog's rungs, v0 ... v1.1) and the others after them
# by name, on one fixed palette, so an algorithm keeps its colour across experiments and a new one does not
# shift the ladder's.
PALETTE = ["#7f7f7f", "#bcbd22", "#2ca02c", "#1f77b4", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#17becf", "#ff7f0e"]


# The sampler sets the line style: its place in the catalog's list of samplers.
LINESTYLES = ["-", ":", "--", "-."]


def colour(res, scene, label, i):
    algorithms = Catalog(res.manifest).ladder_order(res.registered_algorithms())
    a = res.algorithm_of(scene, label)
    return PALETTE[algorithms.index(a) % len(PALETTE)] if a in algorithms else plt.cm.tab10(i % 10)


def linestyle(res, scene, label):
    samplers = Catalog(res.manifest).sampler_names()
    sampler = res.sampler_of(scene, label)
    return LINESTYLES[samplers.index(sampler) % len(LINESTYLES)] if sampler in samplers else LINESTYLES[-1]


def caption(fig, res, what):
    fig.text(0.01, 0.005, f"experiment '{res.name}', rev. {res.revision}: {what}", fontsize=6.5, color="#555555")


def save(fig, folder, stem):
    fig.savefig(os.path.join(folder, stem + ".png"), dpi=130)
    fig.savefig(os.path.join(folder, stem + ".svg"))
    plt.close(fig)


def reference_floor(res, scene, ax):
    """The RMSE that a run without error of its own would show: the reference's own noise (runs.csv's
    reference_noise, its mean per-pixel variance of the mean), which every raw RMSE includes. Curves that reach
    it flatten there; the check and the results' tables compare errors with it removed (mse_corrected)."""
    noise = [float(r["reference_noise"]) for r in res.runs if r.get("scene") == scene and r.get("reference_noise")]
    if not noise or not max(noise) > 0:
        return
    ax.axhline(math.sqrt(sum(noise) / len(noise)), color="black", ls=(0, (1, 3)), lw=1.0,
               label="reference's own noise (RMSE floor)")


def plot_rmse_vs_spp(res, scene, out):
    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    for i, label in enumerate(res.labels(scene)):
        rows = res.series(scene, label)
        spp = np.array([r["spp_mean"] for r in rows])
        rmse = np.array([r["rmse_mean"] for r in rows])
        ci = np.array([r["rmse_ci95"] for r in rows])
        slope = convergence_slope(rows)
        c = colour(res, scene, label, i)
        ax.plot(spp, rmse, marker="o", ls=linestyle(res, scene, label), color=c, ms=3, lw=1.4,
                label=f"{label} (slope {slope:+.2f})")
        ax.fill_between(spp, np.maximum(rmse - ci, rmse * 1e-3), rmse + ci, color=c, alpha=0.15, lw=0)
    reference_floor(res, scene, ax)
    ax.set_xscale("log", base=2)
    ax.set_yscale("log")
    ax.set_xlabel("samples per pixel")
    ax.set_ylabel("RMSE (linear radiance)")
    ax.set_title(f"{scene}: RMSE against spp (mean of trials, 95% CI)")
    ax.grid(True, which="both", alpha=0.25)
    ax.legend(fontsize=8)
    caption(fig, res, "slope fitted on trial-mean MSE, spp >= 4 (-0.5: the MC rate)")
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    save(fig, out, f"{scene}-rmse-spp")


def plot_time_views(res, scene, out):
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.4))
    for i, label in enumerate(res.labels(scene)):
        rows = res.series(scene, label)
        t = np.array([r["wall_s_mean"] for r in rows])
        rmse = np.array([r["rmse_mean"] for r in rows])
        x = np.array([r["budget_s"] if res.equal_time else r["spp_mean"] for r in rows])
        eff = np.array([r["efficiency_time_mean"] for r in rows])
        eff_ci = np.array([r["efficiency_time_ci95"] for r in rows])
        c = colour(res, scene, label, i)
        ls = linestyle(res, scene, label)
        a.plot(t, rmse, marker="o", ls=ls, color=c, ms=3, lw=1.4, label=label)
        b.plot(x, eff, marker="o", ls=ls, color=c, ms=3, lw=1.4, label=label)
        b.fill_between(x, np.maximum(eff - eff_ci, eff * 1e-3), eff + eff_ci, color=c, alpha=0.15, lw=0)
    reference_floor(res, scene, a)
    for ax in (a, b):
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.grid(True, which="both", alpha=0.25)
        ax.legend(fontsize=8)
    a.set_xlabel("render time (s, wall clock)")
    a.set_ylabel("RMSE (linear radiance)")
    a.set_title(f"{scene}: RMSE against time")
    b.set_xlabel("time budget (s)" if res.equal_time else "samples per pixel")
    b.set_ylabel("efficiency 1 / (MSE x time)  [1/s]")
    b.set_title(f"{scene}: efficiency (higher is better)")
    caption(fig, res, "times are wall clock on the machine named in manifest.json")
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    save(fig, out, f"{scene}-time")


def plot_time_to_error(res, scene, out):
    """A time-to-error experiment: per label, the median wall time to reach each target relMSE against the target,
    with the medians' distribution-free 95% intervals (summary.csv), log-log; the spp that took beside it."""
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.4))
    for i, label in enumerate(res.labels(scene)):
        rows = res.series(scene, label)
        x = np.array([r["target_relmse"] for r in rows])
        c = colour(res, scene, label, i)
        ls = linestyle(res, scene, label)
        for ax, m in ((a, "wall_s"), (b, "spp")):
            y = np.array([r[m + "_median"] for r in rows])
            lo = np.array([r[m + "_median_lo"] for r in rows])
            hi = np.array([r[m + "_median_hi"] for r in rows])
            ax.plot(x, y, marker="o", ls=ls, color=c, ms=3, lw=1.4, label=label)
            ax.fill_between(x, np.maximum(lo, y * 1e-3), hi, color=c, alpha=0.15, lw=0)
    for ax in (a, b):
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.invert_xaxis()  # smaller errors to the right: the way a render converges
        ax.grid(True, which="both", alpha=0.25)
        ax.legend(fontsize=8)
        ax.set_xlabel("target relMSE")
    a.set_ylabel("time to reach it (s, wall clock; median over trials)")
    a.set_title(f"{scene}: time to a target error")
    b.set_ylabel("spp to reach it (median over trials)")
    b.set_title(f"{scene}: samples to a target error")
    caption(fig, res, "bands: distribution-free 95% intervals of the medians; times are wall clock on the machine"
                      " named in manifest.json")
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    save(fig, out, f"{scene}-time-to-error")


def cost_tables(res, out, baseline=None):
    """costs.md and costs.csv, with the efficiencies normalised to `baseline` (the catalog's
    efficiency_baseline by default)."""
    baseline = baseline or Catalog(res.manifest).fact("defaults", "efficiency_baseline")
    cols = ["scene", "label", "camera_rays_per_sample", "shadow_rays_per_sample", "indirect_rays_per_sample",
            "rays_per_sample", "rays_per_bounce", "shadow_rays_per_bounce", "mean_path_length", "mrays_per_s",
            "msamples_per_s"]
    heads = ["scene", "algorithm", "camera", "shadow", "indirect", "rays / sample", "samples / bounce",
             "shadow rays / bounce", "path length", "Mrays/s", "Msamples/s"]
    if any(r.get("light_rays_per_sample", 0) > 0 for r in res.costs):
        # bdpt: its light subpaths' rays (part of rays / sample; its connections are the shadow column)
        cols[5:5] = ["light_rays_per_sample"]
        heads[5:5] = ["light"]
        cols[-2:-2] = ["light_path_length"]
        heads[-2:-2] = ["light path length"]
    md = [f"Rays per sample (= per pixel per spp) by kind, experiment `{res.name}`, revision `{res.revision}`."
          " Samples per bounce count luminaire samples and BRDF rays (the design figure: 2 for v1.1, 3 for v1.0m);"
          " shadow rays per bounce count the shadow rays actually traced (a light sample that cannot contribute"
          " traces none).", "",
          "| " + " | ".join(heads) + " |", "|" + "---|" * len(heads)]
    csv_lines = [",".join(cols)]
    for r in res.costs:
        cells = [r["scene"], r["label"]] + [f"{r.get(c, float('nan')):.3f}" for c in cols[2:]]
        md.append("| " + " | ".join(cells) + " |")
        csv_lines.append(",".join(cells))
    md += efficiency_table(res, baseline)
    with open(os.path.join(out, "costs.md"), "w") as f:
        f.write("\n".join(md) + "\n")
    with open(os.path.join(out, "costs.csv"), "w") as f:
        f.write("\n".join(csv_lines) + "\n")


def efficiency_table(res, baseline):
    """Per scene, at its largest spp: efficiency 1 / (mean MSE x mean cost) per algorithm, normalised to the
    baseline algorithm (= 1), with the delta-method 95% interval of summary.csv (over independent trials)."""
    md = ["", f"Efficiency at each scene's largest spp (or time budget), normalised to {baseline} = 1 (the scene's"
              " first algorithm where it is not run; 1 / (mean MSE x mean time) and"
              " 1 / (mean MSE x mean rays per pixel); the interval is the algorithm's own 95% delta-method interval,"
              " scaled the same way):", "",
          "| scene | algorithm | per time | per ray |", "|---|---|---|---|"]
    for scene in res.scenes():
        rows = {}
        for label in res.labels(scene):
            series = res.series(scene, label)
            if series:
                rows[label] = series[-1]
        base_label = res.label_for(scene, baseline) if baseline not in rows else baseline
        if base_label not in rows and rows:
            base_label = next(iter(rows))
        base = rows.get(base_label)
        if base is None or base["efficiency_time_mean"] <= 0 or base["efficiency_rays_mean"] <= 0:
            continue
        for label, r in rows.items():
            t = r["efficiency_time_mean"] / base["efficiency_time_mean"]
            t_ci = r["efficiency_time_ci95"] / base["efficiency_time_mean"]
            y = r["efficiency_rays_mean"] / base["efficiency_rays_mean"]
            y_ci = r["efficiency_rays_ci95"] / base["efficiency_rays_mean"]
            md.append(f"| {scene} | {label} | {t:.3g} +/- {t_ci:.2g} | {y:.3g} +/- {y_ci:.2g} |")
    return md


def image_grid(res, scene, out):
    folder = os.path.join(res.folder, "images", scene)
    ref_file = os.path.join(folder, "reference.exr")
    if not os.path.isfile(ref_file):
        return False
    def load(path):
        return read_exr(path, "image")

    def tonemap(img):
        return np.clip(np.where(img <= 0.0031308, 12.92 * img, 1.055 * np.power(np.maximum(img, 0), 1 / 2.4) - 0.055), 0, 1)

    ref = load(ref_file)
    labels = res.labels(scene)
    # The sweep's smallest and largest point: spp, or in equal-time mode the time budget (MSE falls as 1/point
    # either way); the driver names images "-spp<N>" or "-t<seconds>s".
    if res.equal_time:
        points = sorted({float(r["budget_s"]) for r in res.summary if r["scene"] == scene})
        name, unit = (lambda b: f"t{b:g}s"), (lambda b: f"{b:g} s")
    else:
        points = sorted({int(r["point_spp"]) for r in res.summary if r["scene"] == scene})
        name, unit = (lambda n: f"spp{n}"), (lambda n: f"{n} spp")
    low, high = points[0], points[-1]
    fig, axes = plt.subplots(len(labels), 5, figsize=(12, 2.3 * len(labels) + 0.4), squeeze=False)
    rows = []
    for label in labels:
        imgs = []
        for point in (low, high):
            f = os.path.join(folder, f"{label}-{name(point)}-trial0.exr")
            imgs.append(load(f) if os.path.isfile(f) else np.zeros_like(ref))
        rows.append((label, imgs, [np.mean((im - ref) ** 2, axis=2) for im in imgs]))
    # One colour scale per column, so rows compare: the median over algorithms of the 99th percentile of the
    # low-spp squared error (the high-spp column is scaled down by high/low, the rate at which MSE falls).
    vmax = max(float(np.median([np.percentile(r[2][0], 99) for r in rows])), 1e-12)
    for i, (label, imgs, errs) in enumerate(rows):
        panels = [(tonemap(ref), "reference"), (tonemap(imgs[0]), f"{label}, {unit(low)}"),
                  (errs[0], f"squared error, {unit(low)}"), (tonemap(imgs[1]), f"{label}, {unit(high)}"),
                  (errs[1], f"squared error, {unit(high)}")]
        for j, (p, title) in enumerate(panels):
            ax = axes[i][j]
            if p.ndim == 2:
                ax.imshow(p, cmap="inferno", vmin=0, vmax=vmax if j == 2 else vmax * low / high)
            else:
                ax.imshow(p)
            ax.set_title(title, fontsize=8)
            ax.axis("off")
    caption(fig, res, f"{scene}: trial 0; heat maps share a scale per column (the last one {high / low:g}x finer)")
    fig.tight_layout(rect=(0, 0.02, 1, 1))
    save(fig, out, f"{scene}-images")
    return True


def main(argv=None):
    ap = ArgumentParser(prog="pathlab plot", description="Every plot of an experiment, from its CSV files alone.")
    ap.add_argument("dir", help="an experiment's output folder (the plots go to DIR/plots/)")
    a = ap.parse_args(argv)
    res = open_results(a.dir, "plot")
    out = os.path.join(a.dir, "plots")
    os.makedirs(out, exist_ok=True)
    grids = 0
    for scene in res.scenes():
        if res.time_to_error:
            plot_time_to_error(res, scene, out)
        else:
            plot_rmse_vs_spp(res, scene, out)
            plot_time_views(res, scene, out)
            grids += image_grid(res, scene, out)  # (a time-to-error run's image is at its own spp: no grid)
    cost_tables(res, out)
    print(f"pathlab plot: {len(res.scenes())} scenes plotted into {out}/"
          + ("" if grids else " (no image grids: the experiment did not write images)"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
