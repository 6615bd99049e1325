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
took (time_to_error_table). With --pivot COLUMN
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


def tables(res, spp=None, scene=None):
    out = []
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
