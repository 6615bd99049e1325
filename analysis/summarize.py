#!/usr/bin/python3
"""pathlab summarize DIR --markdown [--spp N] [--scene S] [--pivot COLUMN]: an experiment's summary as Markdown tables, one per
scene, from summary.csv alone, every column headed by its statistic, so that a results README can quote a table
that this command prints again (the committed-results test regenerates every such block and compares it).

Per label at the chosen spp (default: each scene's largest; an equal-time experiment: per time budget, with the
spp reached and the ratio of means to the first label's at that budget): the trials, the mean over trials of the raw MSE and
of the reference-noise-corrected MSE (a mean of per-trial MSEs, so a ratio of two rows is a ratio of means, not
the check's geometric mean of pair ratios), the mean over trials of the per-trial RMSE, with each mean's 95%
t interval half-width, and the ratio of the corrected MSE means to the first label's; an equal-time scene then
has a second table splitting each efficiency ratio into its per-sample variance and per-sample cost factors
(efficiency_split_table); a time-to-error experiment: per target, the medians of the time and spp each label
took (time_to_error_table); an equal-spp scene with adaptive labels: a third table of each label's samples
spent and its efficiency against the first label, split in two (adaptive_table). With --pivot COLUMN
(rmse_mean, mse_mean or mse_corrected_mean) and --spp N: one table of that mean, scenes by labels.

In a README, a block between
  <!-- pathlab summarize ARGS -->
  <!-- end of pathlab summarize -->
is what `pathlab summarize ARGS` prints (ARGS: the folder, relative to the repository, then the options).
"""
import sys

from .results import ArgumentParser, fail, open_results


def fmt(v):
    return f"{v:.3g}"


def groups(rows, key, reverse=False):
    """The rows at each value of `key` (a budget, a target), in order, each group's rows in the summary's order
    (its first row is the first label's, the base of the ratios)."""
    for point in sorted({r[key] for r in rows}, reverse=reverse):
        yield point, [r for r in rows if r[key] == point]


def ratio_to(value, base):
    return value / base if base > 0 else float("nan")


def equal_time_table(s, rows):
    """An equal-time scene: per time budget and label, the spp reached and the means over trials of the raw
    and corrected MSE (and of the named region's raw MSE), with the ratio of the corrected MSE means to the
    first label's at the same budget (a ratio of means; the check's factors are geometric means of pair
    ratios)."""
    region = any(r.get("region_mse_mean", 0) > 0 for r in rows)
    out = [f"{s}, equal time:", "",
           "| budget (s) | label | trials | spp: mean over trials | raw MSE: mean over trials |"
           " corrected MSE: mean over trials |" + (" region raw MSE: mean over trials |" if region else "")
           + " corrected MSE mean over the first label's (ratio of means) |",
           "|---|---|---|---|---|---|" + ("---|" if region else "") + "---|"]
    for budget, at in groups(rows, "budget_s"):
        for r in at:
            ratio = ratio_to(r["mse_corrected_mean"], at[0]["mse_corrected_mean"])
            out.append(f"| {fmt(budget)} | {r['label']} | {int(r['trials'])} | {fmt(r['spp_mean'])} |"
                       f" {fmt(r['mse_mean'])} +/- {fmt(r['mse_ci95'])} |"
                       f" {fmt(r['mse_corrected_mean'])} +/- {fmt(r['mse_corrected_ci95'])} |"
                       + (f" {fmt(r['region_mse_mean'])} +/- {fmt(r['region_mse_ci95'])} |" if region else "")
                       + f" {fmt(ratio)} |")
    out.append("")
    return out + efficiency_split_table(s, rows)


def efficiency_split_table(s, rows):
    """An equal-time scene's efficiency ratios against the first label at each budget, split in two. With n the
    spp reached and t the wall time, a run's MSE is its per-sample variance MSE n over n, and n = t / c with c
    = t / n its cost per sample, so MSE t = (MSE n) c: the ratio of MSE t (the inverse efficiency; MSE itself
    at equal t) is exactly the per-sample variance ratio times the per-sample cost ratio, and a ratio above 1
    says which factor lost. All three are ratios of the means over trials (corrected MSE); a learning
    algorithm's n counts its training samples too (variance per sample spent)."""
    out = [f"{s}, equal time, efficiency against the first label split in two:", "",
           "| budget (s) | label | variance per sample, MSE x spp: mean | its ratio to the first label's |"
           " cost per sample, wall ms / spp: mean | its ratio | MSE x time ratio (their product) |",
           "|---|---|---|---|---|---|---|"]
    for budget, at in groups(rows, "budget_s"):

        def per_sample(r):
            n = r["spp_mean"]
            return (r["mse_corrected_mean"] * n, 1e3 * r["wall_s_mean"] / n) if n > 0 else (float("nan"),) * 2

        v0, c0 = per_sample(at[0])
        for r in at:
            v, c = per_sample(r)
            rv, rc = ratio_to(v, v0), ratio_to(c, c0)
            out.append(f"| {fmt(budget)} | {r['label']} | {fmt(v)} | {fmt(rv)} | {fmt(c)} | {fmt(rc)} |"
                       f" {fmt(rv * rc)} |")
    out.append("")
    return out


def time_to_error_table(s, rows):
    """A time-to-error scene: per target (relMSE) and label, the trials that reached it, and the medians over
    trials of the wall time and the spp that took, each with its distribution-free 95% interval (order
    statistics, summary.cpp), with the median time over the first label's."""
    out = [f"{s}, time to a target relMSE:", "",
           "| target relMSE | label | trials | reached | wall s: median [95% interval] | spp: median [95% interval] |"
           " median time over the first label's |",
           "|---|---|---|---|---|---|---|"]
    for target, at in groups(rows, "target_relmse", reverse=True):
        for r in at:
            ratio = ratio_to(r["wall_s_median"], at[0]["wall_s_median"])
            out.append(f"| {fmt(target)} | {r['label']} | {int(r['trials'])} | {int(r['reached'])} |"
                       f" {fmt(r['wall_s_median'])} [{fmt(r['wall_s_median_lo'])}, {fmt(r['wall_s_median_hi'])}] |"
                       f" {fmt(r['spp_median'])} [{fmt(r['spp_median_lo'])}, {fmt(r['spp_median_hi'])}] |"
                       f" {fmt(ratio)} |")
    out.append("")
    return out


def adaptive_labels(res):
    """The labels of the experiment's entries with adaptive settings (manifest config)."""
    return {a["label"] for a in res.manifest.get("config", {}).get("algorithms", [])
            if isinstance(a, dict) and "adaptive" in a}


def adaptive_table(s, res, point, labels):
    """An equal-spp scene with adaptive labels, at `point` (each adaptive pixel's maximum): per label, the
    samples per pixel it spent (runs.csv's samples over the pixels, two_stage's pilot included) and its
    efficiency against the first label, split as in efficiency_split_table: with n those samples and t the wall
    time, MSE t = (MSE n)(t / n). For the first label (uniform sampling, unbiased, independent samples) MSE n and
    t / n do not depend on n, so its MSE at another label's time t' is MSE t / t': the MSE x time ratio is the
    ratio of the two labels' MSE at equal time. Ratios of means over trials (corrected MSE); the interval is a
    95% percentile bootstrap of the trials (2000 resamples, numpy's generator seeded 1), a trial's labels
    resampled together (they share its seed)."""
    import numpy as np
    by_label = {}
    for r in res.runs:
        if r["scene"] == s and int(r["spp"]) == point:
            by_label.setdefault(r["label"], {})[int(r["trial"])] = r
    order = [r["label"] for r in res.summary if r["scene"] == s and int(r["point_spp"]) == point]
    if not order or not by_label.get(order[0]):
        return []

    def columns(label, trials):
        """(MSE, samples per pixel spent, wall s) of the label's runs of these trials, as arrays."""
        rs = [by_label[label][t] for t in trials]
        return (np.array([r["mse_corrected"] for r in rs]),
                np.array([r["samples"] / (r["width"] * r["height"]) for r in rs]), np.array([r["wall_s"] for r in rs]))

    out = [f"{s}, {point} spp at most, samples spent and efficiency against the first label split in two:", "",
           "| label | adaptive | samples per pixel spent: mean over trials | variance per sample (MSE x spent) ratio |"
           " cost per sample (wall s / spent) ratio | MSE x time ratio: equal-time MSE ratio [95% bootstrap] |",
           "|---|---|---|---|---|---|"]
    rng = np.random.default_rng(1)
    for label in order:
        trials = sorted(set(by_label[label]) & set(by_label[order[0]]))
        (ma, na, ta), (mb, nb, tb) = columns(label, trials), columns(order[0], trials)
        # Rows of index vectors: row 0 the trials themselves, then 2000 resamples of them.
        idx = np.vstack([np.arange(len(trials)), rng.integers(0, len(trials), (2000, len(trials)))])
        var = ma[idx].mean(1) * na[idx].mean(1) / (mb[idx].mean(1) * nb[idx].mean(1))
        cost = (ta[idx].mean(1) / na[idx].mean(1)) / (tb[idx].mean(1) / nb[idx].mean(1))
        lo, hi = np.percentile((var * cost)[1:], [2.5, 97.5])
        out.append(f"| {label} | {'yes' if label in labels else 'no'} | {fmt(na.mean())} | {fmt(var[0])} |"
                   f" {fmt(cost[0])} | {fmt(var[0] * cost[0])} [{fmt(lo)}, {fmt(hi)}] |")
    out.append("")
    return out


def tables(res, spp=None, scene=None):
    out = []
    adaptive = adaptive_labels(res)
    for s in res.scenes():
        if scene and s != scene:
            continue
        rows = [r for r in res.summary if r["scene"] == s]
        if rows and rows[0].get("mode") == "equal-time":
            out += equal_time_table(s, rows)
            continue
        if rows and rows[0].get("mode") == "time-to-error":
            out += time_to_error_table(s, rows)
            continue
        point = spp if spp is not None else max(int(r["point_spp"]) for r in rows)
        rows = [r for r in rows if int(r["point_spp"]) == point]
        if not rows:
            continue
        base = rows[0]["mse_corrected_mean"]
        out += [f"{s}, {point} spp:", "",
                "| label | trials | raw MSE: mean over trials | corrected MSE: mean over trials |"
                " RMSE: mean over trials | corrected MSE mean over the first row's |",
                "|---|---|---|---|---|---|"]
        for r in rows:
            ratio = r["mse_corrected_mean"] / base if base > 0 else float("nan")
            out.append(f"| {r['label']} | {int(r['trials'])} | {fmt(r['mse_mean'])} +/- {fmt(r['mse_ci95'])} |"
                       f" {fmt(r['mse_corrected_mean'])} +/- {fmt(r['mse_corrected_ci95'])} |"
                       f" {fmt(r['rmse_mean'])} +/- {fmt(r['rmse_ci95'])} | {fmt(ratio)} |")
        out.append("")
        if adaptive:
            out += adaptive_table(s, res, point, adaptive)
    return "\n".join(out)


def pivot(res, spp, column):
    """One table: a row per scene, a column per label, each cell the mean over trials of `column` at `spp`."""
    labels = []
    for r in res.summary:
        if r["label"] not in labels:
            labels.append(r["label"])
    name = column.replace("_mean", "")
    out = [f"{name}: mean over trials at {spp} spp", "", "| scene | " + " | ".join(labels) + " |",
           "|---|" + "---|" * len(labels)]
    for s in res.scenes():
        cells = {r["label"]: r[column] for r in res.summary if r["scene"] == s and int(r["point_spp"]) == spp}
        out.append(f"| {s} | " + " | ".join(fmt(cells[l]) if l in cells else "-" for l in labels) + " |")
    return "\n".join(out) + "\n"


def main(argv=None):
    ap = ArgumentParser(prog="pathlab summarize", description="An experiment's summary as Markdown tables.")
    ap.add_argument("dir")
    ap.add_argument("--markdown", action="store_true", required=True, help="Markdown tables (the one format)")
    ap.add_argument("--spp", type=int, help="The spp of the tables (default: each scene's largest)")
    ap.add_argument("--scene", help="Only this scene")
    ap.add_argument("--pivot", choices=["rmse_mean", "mse_mean", "mse_corrected_mean"],
                    help="One table of this column, scenes by labels, at --spp (required with it)")
    a = ap.parse_args(argv)
    res = open_results(a.dir, "summarize")
    if a.spp is not None and not any(int(r["point_spp"]) == a.spp for r in res.summary):
        fail(f"pathlab summarize: {a.dir}: --spp {a.spp}: expected one of the experiment's spp")
    if a.pivot:
        if a.spp is None:
            fail(f"pathlab summarize: {a.dir}: --pivot: expected --spp too")
        print(pivot(res, a.spp, a.pivot), end="")
    else:
        print(tables(res, a.spp, a.scene), end="")
    return 0


if __name__ == "__main__":
    sys.exit(main())
