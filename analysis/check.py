#!/usr/bin/python3
"""pathlab check DIR: the regression check, as paired statistical tests of what each scene is for.

The unit of pairing. Trials share their seeds across algorithms (common random numbers), and every
(spp, trial) point has a seed of its own, so for an equal-spp experiment the pairs
  d = log MSE_A - log MSE_B   over every (spp >= min_spp, trial)
are independent of each other (they assume nothing of the samples within a pixel: each run's MSE is one
number). Pooling spp multiplies the pairs: the demo's 3 trials x 7 spp give 21 pairs, so an exact test can
reach p = 2^-21 where 3 trials alone stop at 1/8. In an equal-time experiment the pairs are over every
(time budget, trial): equal time is what such a comparison is for, so "A beats B" there is an efficiency
claim (the spp each run reached differs, and the drift diagnostics are left out). In a time-to-error experiment
they are over every (target, trial), and the one test is `beats` in "wall_s": A reached the target sooner.

Expectations (the experiment's "check": {"expectations": {scene or "*": [...]}}, else the defaults of
experiments/experiment_config.cpp; the manifest records those in force):
  beats      A beats B: one-sided exact Wilcoxon signed-rank test of H0 "median d >= 0" (metric "mse", or
             "mse_x_rays" for ray efficiency 1 / (MSE x rays per pixel), or "region_mse" for the MSE of the
             scene's region, the window the experiment's "regions" names); with "factor" F > 1, A's RMSE
             is lower than B's by at least F: the same test on d + 2 log F (MSE ratio below 1 / F^2);
  not_worse  A is not worse than each of `than` by more than `margin` in MSE: the same test on
             d - log(1 + margin), H0 "median >= 0" (a non-inferiority test);
  Under "*", a beats or not_worse expectation may take "over_scenes": "pooled": one test over every scene's
             pairs together (as many per scene, so its ratio is the geometric mean over the scenes of each
             scene's), instead of one per scene; or "in_at_least": k: one test per scene, and the expectation
             holds when at least k of them hold after Holm's correction (its p-values the k-th smallest);
  slope      each algorithm's RMSE slope against spp lies in `band`: two one-sided t-tests (TOST) on the
             least-squares slope of 0.5 log MSE on log spp over every run, H0 "slope outside the band";
  unbiased   each algorithm's mean signed error (bias column) is 0 at every spp: the trials' t statistic at
             each spp, mapped to a normal quantile, squared and summed, is chi-square under H0 (the trials are
             independent renders, whatever the sampler does within one); it holds unless that H0 is
             rejected, at alpha / m over the family's m such tests.
Errors are reference-noise-corrected (error_values): a run's MSE against the reference less the reference's
own mean variance of its mean, so that the reference's noise does not pull every ratio toward 1. Where a run's
corrected error is not positive (the reference cannot resolve it), that comparison uses the raw errors of all
its pairs and says so.
Confirmatory or post hoc. The driver writes OUT/preregistration.json once, before the folder's first run:
the expectations then in force and the check's settings. An expectation found there, unchanged (its "comment"
aside), is confirmatory; one added or changed since is post hoc (as is every one when alpha, margin or min_spp
changed, or the folder predates pre-registration). Each family is Holm-corrected on its own, and only the
confirmatory decide the exit status unless --include-post-hoc is given.
An expectation holds when its H0 is rejected by Holm's step-down procedure over its family at family-wise
level alpha ("check": {"alpha"}, default 0.01). It is uninformative, and does not hold, when its two arms'
MSEs agree within 1% in every pair (the comparison could not have failed). Each paired test also prints the
smallest shift of the mean log ratio it detects at alpha with power 0.8 (from the pairs' spread), and says
when p sits at its exact floor 2^-n; each slope test prints the half-width its design resolves. The effect size is the geometric
mean MSE ratio exp(mean d) with a 95% bootstrap interval over the pairs (fixed seed).

Findings are printed, never failed on: the other MIS-against-plain comparisons (ratio, interval and a
two-sided p), and N x MSE against spp for each algorithm with its drift (slope of log(N MSE) on log N, 95%
interval, from the reference-noise-corrected MSE; an unbiased algorithm with independent samples is flat).
"""
import collections
import contextlib
import io
import json
import math
import sys

from .results import ArgumentParser, fail, open_results
from .catalog import Catalog
from .stats import (EXACT_WILCOXON_MAX, bootstrap_ratio, holm, slope_fit, t_quantile, t_sf, unbiasedness,
                   wilcoxon_less, wilcoxon_two_sided)

# --- the data -----------------------------------------------------------------------------------------

def split_note(v, c):
    """The efficiency split's note from the pairs' log ratios (Runs.efficiency_split); None without pairs."""
    if not v:
        return None
    gv, gc = math.exp(sum(v) / len(v)), math.exp(sum(c) / len(c))
    side = lambda r: "won" if r < 1 else "lost"  # noqa: E731
    return (f"split: per-sample variance ratio {gv:.3g} ({side(gv)}), per-sample cost ratio {gc:.3g}"
            f" ({side(gc)}), product {gv * gc:.3g} (geometric means over the pairs of MSE x spp and of"
            " wall time / spp; a learning algorithm's spp counts its training)")


class PooledRuns:
    """Every scene's pairs together, for an expectation with "over_scenes": "pooled" (one test of the claim
    over the scenes: with as many pairs per scene, the geometric mean ratio over the pairs is the geometric
    mean over the scenes of each scene's). An arm missing from a scene leaves the test out."""

    def __init__(self, runs, scenes):
        self.runs, self.scenes, self.res = runs, scenes, runs.res

    def pairs(self, _scene, a, b, metric="mse"):
        d, bases = [], []
        for s in self.scenes:
            ds, basis = self.runs.pairs(s, a, b, metric)
            if ds is None:
                return None, ""
            d += ds
            if basis:
                bases.append(f"{s}: {basis}")
        return d, "; ".join(bases)

    def efficiency_split(self, _scene, a, b):
        if not self.res.equal_time:
            return None
        v, c = [], []
        for s in self.scenes:
            vs, cs = self.runs.split_logs(s, a, b)
            v += vs
            c += cs
        return split_note(v, c)


POOLED = "every scene"


class Runs:
    """The run rows of one experiment, indexed by (scene, algorithm, spp, trial); an algorithm is a label or,
    where no label is named so, the label that runs that algorithm."""

    def __init__(self, res, min_spp):
        # In equal-time mode runs pair at equal time budget (each trial's spp reached differs) and every
        # budget counts; `spp` in the keys below is then the budget.
        self.res, self.min_spp = res, (0 if res.equal_time or res.time_to_error else min_spp)
        self.rows = {}
        for r in res.runs:
            point = (float(r["budget_s"]) if res.equal_time else float(r["target_relmse"]) if res.time_to_error
                     else int(r["spp"]))
            self.rows[(r["scene"], r["label"], point, int(r["trial"]))] = r

    def label(self, scene, name):
        labels = self.res.labels(scene)
        if name in labels:
            return name
        return self.res.label_for(scene, name)

    def pairs(self, scene, a, b, metric="mse"):
        """d = log E_A - log E_B over the pairs, E the run's error in `metric` less the reference's own noise
        (error_values); None when an algorithm is not in the scene. Returns (d, basis), basis "" when every
        run's corrected error is positive, else a note that the comparison uses the raw errors."""
        la, lb = self.label(scene, a), self.label(scene, b)
        if la is None or lb is None:
            return None, ""
        return log_differences([(error_values(ra, metric), error_values(rb, metric))
                                for ra, rb in self.paired_rows(scene, la, lb)])

    def paired_rows(self, scene, la, lb):
        """The (run of label la, run of label lb) pairs of a scene at the same spp (or budget) and trial, from
        min_spp on."""
        for (s, label, spp, trial), ra in self.rows.items():
            if s != scene or label != la or spp < self.min_spp:
                continue
            rb = self.rows.get((scene, lb, spp, trial))
            if rb is not None:
                yield ra, rb

    def efficiency_split(self, scene, a, b):
        """In an equal-time experiment, a note splitting the pairs' efficiency ratio in two: per pair, MSE t =
        (MSE n) (t / n) with n the spp reached and t the wall time, so the geometric mean over the pairs of
        the MSE x time ratio is exactly that of the per-sample variance ratio (MSE n) times that of the
        per-sample cost ratio (t / n). None elsewhere."""
        if not self.res.equal_time:
            return None
        return split_note(*self.split_logs(scene, a, b))

    def split_logs(self, scene, a, b):
        """The pairs' log per-sample variance ratios and log per-sample cost ratios (efficiency_split)."""
        la, lb = self.label(scene, a), self.label(scene, b)
        v, c = [], []
        for ra, rb in self.paired_rows(scene, la, lb):
            (raw_a, ea), (raw_b, eb) = error_values(ra, "mse"), error_values(rb, "mse")
            if not (ea > 0 and eb > 0):
                ea, eb = raw_a, raw_b  # as log_differences does
            na, nb = float(ra["spp"]), float(rb["spp"])
            ta, tb = float(ra["wall_s"]), float(rb["wall_s"])
            if min(ea, eb, na, nb, ta, tb) > 0:
                v.append(math.log(ea * na) - math.log(eb * nb))
                c.append(math.log(ta / na) - math.log(tb / nb))
        return v, c


    def bias_groups(self, scene, name):
        """The signed mean errors (bias column) of every trial, grouped by spp."""
        la = self.label(scene, name)
        if la is None:
            return []
        by_spp = {}
        for (s, label, spp, _), r in self.rows.items():
            if s == scene and label == la and spp >= self.min_spp:
                by_spp.setdefault(spp, []).append(float(r.get("bias", 0.0)))
        return [by_spp[k] for k in sorted(by_spp)]

    def slope_points(self, scene, name):
        la = self.label(scene, name)
        if la is None:
            return None, ""
        rows = [(spp, error_values(r, "mse")) for (s, label, spp, _), r in self.rows.items()
                if s == scene and label == la and spp >= self.min_spp]
        k, basis = error_basis([e for _, e in rows])
        return [(math.log(spp), 0.5 * math.log(e[k])) for spp, e in rows if e[k] > 0], basis


def error_values(r, metric):
    """(raw, corrected) error of run r in metric "mse", "mse_x_rays" (MSE x rays per pixel), "region_mse" or
    "wall_s" (a time-to-error run's time to its target, the same twice).

    The raw MSE against a reference R measures E|I - R|^2 = E|I - mu|^2 + E|R - mu|^2 (I and R independent
    renders, mu the truth): the reference's own noise is added to every run alike and pulls every ratio of
    two algorithms' MSE toward 1, against the better one in "beats" and for the worse one in "not_worse".
    The corrected MSE subtracts the reference's mean per-pixel variance of its mean (mse_corrected), an
    unbiased estimate of the run's own error since references use the independent sampler."""
    if metric == "region_mse":
        return r["region_mse"], r.get("region_mse_corrected", r["region_mse"])
    if metric == "wall_s":  # a time-to-error run's time to its target: nothing to correct
        return r["wall_s"], r["wall_s"]
    raw, corrected = r["mse"], r.get("mse_corrected", r["mse"])
    if metric == "mse_x_rays":
        return raw * r["rays_pp"], corrected * r["rays_pp"]
    return raw, corrected


def unresolved_note(n):
    """What a comparison or a drift line says of n runs whose corrected error is not positive."""
    runs = "1 run's" if n == 1 else f"{n} runs'"
    return f"the reference's noise exceeds {runs} error estimate"


def error_basis(errors):
    """Which of the (raw, corrected) errors of one comparison's runs to use: (1, "") when every corrected error
    is positive, else (0, a note) -- a run's error below the reference's resolution makes the whole comparison
    use raw errors, so that no run is dropped for being good. The note says how far the reference falls short:
    its noise (raw - corrected) as a multiple of the smallest raw error among those runs."""
    # A run of MSE exactly 0 against an analytic reference is exact to float precision: it has no logarithm and
    # is left out, and said so; it says nothing of the reference.
    exact = sum(1 for raw, corrected in errors if raw == 0.0 and corrected == 0.0)
    bad = [(raw, raw - corrected) for raw, corrected in errors if corrected <= 0 and not (raw == 0.0 == corrected)]
    if not bad:
        return 1, (f"{exact} run{'s' if exact != 1 else ''} exact in float (MSE 0) left out" if exact else "")
    worst = max(noise / raw for raw, noise in bad if raw > 0) if any(raw > 0 for raw, _ in bad) else float("inf")
    return 0, (f"the reference is too noisy for this comparison: its noise is up to {worst:.3g}x the raw MSE of"
               f" {len(bad)} run{'s' if len(bad) != 1 else ''}, so raw errors are compared (pulled toward a ratio"
               " of 1)")


def log_differences(values):
    """d_i = log a_i - log b_i from ((raw a, corrected a), (raw b, corrected b)) pairs, in error_basis's errors."""
    k, basis = error_basis([e for pair in values for e in pair])
    return [math.log(va[k]) - math.log(vb[k]) for va, vb in values if va[k] > 0 and vb[k] > 0], basis


# --- the check ------------------------------------------------------------------------------------------

# Two arms whose MSEs agree within this factor in at least SAME_SHARE of their pairs are the same estimate: a
# comparison of them cannot fail, whatever its metric (a ray-count ratio, a margin), and is reported as
# uninformative; an expectation on one of them repeats the other's (a duplicate, counted once).
SAME_ESTIMATE = 0.01
SAME_SHARE = 0.99
# A band or margin more than this many times wider than what the design resolves cannot fail either.
TOO_WIDE = 5.0
POWER = 0.8


def same_estimate(d_mse):
    """Whether pairs of log MSE ratios say the two arms are the same estimate."""
    if not d_mse:
        return False
    same = sum(1 for x in d_mse if abs(x) < math.log(1.0 + SAME_ESTIMATE))
    return same >= SAME_SHARE * len(d_mse)


# One verdict of report(): the test's outcome ("holds", "FAILED", "uninformative"), its family, what it
# claims, its effect as text, its p-value and the family-adjusted one, and the Test itself.
Row = collections.namedtuple("Row", "verdict status what effect p p_adjusted test")


class Test:
    """One test of one expectation on one compared pair: what it claims, its p-value, its effect, its notes,
    and whether it can inform (its arms differ somewhere)."""

    def __init__(self, scene, key, expectation, what, p, effect, notes=(), uninformative=False, estimate=None,
                 arms=(), wide=False):
        self.scene, self.key, self.expectation, self.arms = scene, key, expectation, tuple(arms)
        # A band or margin far wider than the design resolves: the test cannot fail where it should, so it
        # informs only by failing (a pass is reported as uninformative).
        self.wide = wide
        self.duplicate_of = None  # the Test this one repeats (the same test on the same estimates)
        self.what, self.p, self.effect, self.notes, self.uninformative = what, p, effect, list(notes), uninformative
        # (statistic, value, interval low, interval high): the effect as numbers (no interval: None, None)
        self.estimate = estimate
        self.kind = expectation["test"]
        self.status = "post hoc"
        self.group = None  # (expectation's id, k) of an expectation that holds in at least k scenes


class TooFewPoints(ValueError):
    """An expectation the experiment's runs cannot test (one line: what it needs and what there is)."""


def detectable(d, alpha):
    """The smallest shift of the mean log MSE ratio that a one-sided paired test at alpha detects with power 0.8,
    from the spread of the pairs (a t approximation of the signed-rank test, whose efficiency is 0.955 of it)."""
    n = len(d)
    if n < 3:
        return float("inf")
    m = sum(d) / n
    sd = math.sqrt(sum((x - m) ** 2 for x in d) / (n - 1))
    return (t_quantile(alpha, n - 1) + t_quantile(1.0 - POWER, n - 1)) * sd / math.sqrt(n)


def paired_notes(d, d_mse, p, alpha):
    """The notes of a paired comparison: the effect it could detect, p at its exact floor, the same estimate."""
    shift = 100.0 * (math.exp(detectable(d, alpha)) - 1.0)
    notes = [f"detectable: a {shift:.3g}% shift of the ratio (alpha = {alpha:g} unadjusted, power {POWER:g},"
             f" from the pairs' spread)"]
    n = sum(1 for x in d if x != 0.0)
    if n and p <= 2.0 ** -n * (1 + 1e-9):
        notes.append(f"p at its floor 2^-{n}: every one of the {n} pairs favours the claim")
    same = same_estimate(d_mse)
    if same:
        notes.append(f"uninformative: the two arms are the same estimate (their MSEs agree within"
                     f" {100 * SAME_ESTIMATE:g}% in at least {100 * SAME_SHARE:g}% of the pairs)")
    return notes, same


def expectation_tests(runs, expectations, scenes, margin_default, alpha, configured=True):
    """The Tests of every (scene, expectation, compared pair). An expectation the runs cannot test raises
    TooFewPoints when the experiment configured it; a default one (configured False) is left out, and
    said so on stdout."""
    tests = []
    for scene in scenes:
        for key in ("*", scene):
            for e in expectations.get(key, []):
                if e.get("over_scenes") == "pooled":
                    continue
                try:
                    found = tests_of(runs, scene, key, e, margin_default, alpha)
                except TooFewPoints as why:
                    if configured:
                        raise
                    print(f"  not tested (a default expectation these runs cannot test): {why}")
                    continue
                if "in_at_least" in e:
                    for t in found:
                        t.group = (id(e), int(e["in_at_least"]))
                tests.extend(found)
    # An expectation over the scenes pooled: one test of every scene's pairs.
    for e in expectations.get("*", []):
        if e.get("over_scenes") == "pooled":
            tests.extend(tests_of(PooledRuns(runs, scenes), POOLED, "*", e, margin_default, alpha))
    return tests


def group_tests(tests, verdicts, alpha):
    """The expectations with "in_at_least": k, each one Test over its per-scene tests: it holds when at least k
    of them hold (their Holm-adjusted p below alpha); its p-values are the k-th smallest of theirs, raw and
    adjusted. Returns the group Tests, whose verdicts are set in `verdicts`."""
    groups = collections.OrderedDict()
    for t in tests:
        if t.group is not None:
            groups.setdefault(t.group, []).append(t)
    out = []
    for (_, k), members in groups.items():
        e, first = members[0].expectation, members[0]
        held = sum(1 for t in members if verdicts[id(t)][0] == "holds")
        ps = sorted(t.p for t in members)
        padj = sorted(verdicts[id(t)][1] for t in members)
        kth = min(k, len(members)) - 1
        claim = first.what.split(": ", 1)[1] if ": " in first.what else first.what
        g = Test(f"{k} of {len(members)} scenes", "*", e, f"in at least {k} of {len(members)} scenes: {claim}",
                 ps[kth], f"holds in {held} of {len(members)} scenes"
                 + (f" ({', '.join(t.scene for t in members if verdicts[id(t)][0] == 'holds')})" if held else ""),
                 ["its members' verdicts are listed with theirs; the member tests count only through it"])
        g.status = first.status
        for t in members:
            t.notes.append(f"counts toward \"{g.what}\"")
        verdicts[id(g)] = ("holds" if held >= k else "FAILED", padj[kth])
        out.append(g)
    return out


def tests_of(runs, scene, key, e, margin_default, alpha):
    kind, out = e["test"], []
    if kind == "beats":
        metric = e.get("metric", "mse")
        factor = float(e.get("factor", 1.0))
        d, basis = runs.pairs(scene, e["a"], e["b"], metric)
        d_mse = d if metric == "mse" else runs.pairs(scene, e["a"], e["b"], "mse")[0]
        what = {"mse_x_rays": "ray efficiency", "region_mse": "region MSE", "wall_s": "time to the target"}.get(
            metric, "MSE")
        timed = metric == "wall_s"  # a factor on the time itself, not on the RMSE
        if d:
            ratio = bootstrap_ratio(d)
            by = ((f" by {factor:g}x (ratio below {1 / factor:.3g})" if timed else
                   f" by {factor:g}x in RMSE (ratio below {1 / factor ** 2:.3g})") if factor > 1.0 else "")
            shifted = [x + (1.0 if timed else 2.0) * math.log(factor) for x in d]
            p = wilcoxon_less(shifted)
            notes, same = paired_notes(shifted, d_mse, p, alpha)
            split = runs.efficiency_split(scene, e["a"], e["b"]) if metric == "mse" else None
            if split:
                notes.append(split)
            out.append(Test(scene, key, e, f"{scene}: {e['a']} beats {e['b']} in {what}{by}", p,
                            f"{what} ratio {ratio[0]:.3g} [{ratio[1]:.3g}, {ratio[2]:.3g}]"
                            + ("" if timed else f" (RMSE factor {ratio[0] ** -0.5:.3g} [{ratio[2] ** -0.5:.3g},"
                                                f" {ratio[1] ** -0.5:.3g}])")
                            + f", {len(d)} pairs" + (f"; {basis}" if basis else ""), notes, same,
                            (f"{what} ratio", ratio[0], ratio[1], ratio[2]), arms=(e["a"], e["b"])))
    elif kind == "not_worse":
        margin = e.get("margin", margin_default)
        for b in e["than"]:
            d, basis = runs.pairs(scene, e["a"], b)
            if d:
                ratio = bootstrap_ratio(d)
                shifted = [x - math.log(1.0 + margin) for x in d]
                p = wilcoxon_less(shifted)
                notes, same = paired_notes(shifted, d, p, alpha)
                split = runs.efficiency_split(scene, e["a"], b)
                if split:
                    notes.append(split)
                shift = detectable(shifted, alpha)
                wide = not same and math.log(1.0 + margin) > TOO_WIDE * shift
                if wide:
                    notes.append(f"uninformative if it holds: the margin ({100 * margin:g}%) is more than"
                                 f" {TOO_WIDE:g} times the {100 * (math.exp(shift) - 1.0):.3g}% shift the design"
                                 " resolves")
                out.append(Test(scene, key, e,
                                f"{scene}: {e['a']} is not worse than {b} by more than {100 * margin:.0f}% in MSE", p,
                                f"MSE ratio {ratio[0]:.3g} [{ratio[1]:.3g}, {ratio[2]:.3g}], {len(d)} pairs"
                                + (f"; {basis}" if basis else ""), notes, same,
                                ("MSE ratio", ratio[0], ratio[1], ratio[2]), arms=(e["a"], b), wide=wide))
    elif kind == "unbiased":
        for a in e["algorithms"]:
            groups = runs.bias_groups(scene, a)
            r = unbiasedness(groups)
            if r:
                stat, k, p = r
                # What these trials resolve: 3 standard errors of a spp point's mean error, at the noisiest
                # spp and at the least noisy.
                ses = [math.sqrt(sum((v - sum(g) / len(g)) ** 2 for v in g) / (len(g) - 1) / len(g))
                       for g in groups if len(g) > 1]
                notes = [f"resolves a bias of 3 standard errors of a point's mean error: {3 * max(ses):.2g} at the"
                         f" noisiest spp, {3 * min(ses):.2g} at the least noisy"]
                out.append(Test(scene, key, e, f"{scene}: {a} is unbiased", p,
                                f"chi-square {stat:.3g} on {k} spp points (the trials' mean error at each,"
                                " standardized)", notes, estimate=("chi-square", stat, None, None), arms=(a,)))
    elif kind == "slope":
        # The band as given, or as the expected slope +/- a margin.
        lo, hi = e["band"] if "band" in e else (e["expected"] - e.get("margin", 0.05), e["expected"] + e.get("margin", 0.05))
        band_text = (f"[{lo}, {hi}]" if "band" in e else f"{e['expected']:g} +/- {e.get('margin', 0.05):g}")
        for a in e["algorithms"]:
            pts, basis = runs.slope_points(scene, a)
            if pts is not None and (len(pts) < 3 or len({x for x, _ in pts}) < 2):
                raise TooFewPoints(f"{scene}: {a} RMSE slope: expected at least 3 runs at 2 or more sample counts"
                                   f" >= min_spp ({runs.min_spp}), got {len(pts)} at {len({x for x, _ in pts})}"
                                   " (render more sample counts, or lower check.min_spp)")
            if pts:
                b, se, dof = slope_fit(pts)
                p = max(t_sf((b - lo) / se, dof), t_sf((hi - b) / se, dof))
                half = t_quantile(0.025, dof) * se
                resolvable = (t_quantile(alpha, dof) + t_quantile(1.0 - POWER, dof)) * se
                notes = [f"band half-width {(hi - lo) / 2:g}; the design resolves +/- {resolvable:.2g}"
                         f" (alpha = {alpha:g}, power {POWER:g})"]
                if resolvable > (hi - lo) / 2:
                    notes.append("the design cannot resolve this band: more runs, or a wider margin")
                wide = (hi - lo) / 2 > TOO_WIDE * resolvable
                if wide:
                    notes.append(f"uninformative if it holds: the band is more than {TOO_WIDE:g} times wider than"
                                 " the design resolves")
                out.append(Test(scene, key, e, f"{scene}: {a} RMSE slope in {band_text}", p,
                                f"slope {b:+.3f} [{b - half:+.3f}, {b + half:+.3f}] (95% t interval of the"
                                f" least-squares slope), {len(pts)} runs"
                                + (f"; {basis}" if basis else ""), notes, False, ("slope", b, b - half, b + half),
                                arms=(a,), wide=wide))
    return out


def mark_duplicates(runs, tests):
    """Marks each test that repeats an earlier one (duplicate_of): the same kind and settings, on arms that are
    the same estimates (same_estimate over their pairs), in the same scene. The confirmatory come first, so a
    duplicate of a confirmatory test is the other one."""
    same = {}

    def representative(scene, label):
        if scene == POOLED:
            return label
        for other in runs.res.labels(scene):
            if other == label or runs.label(scene, other) == runs.label(scene, label):
                return runs.label(scene, label)
            key = (scene, other, label)
            if key not in same:
                d, _ = runs.pairs(scene, other, label)
                same[key] = bool(d) and same_estimate(d)
            if same[key]:
                return runs.label(scene, other)
        return runs.label(scene, label)

    seen = {}
    for t in sorted(tests, key=lambda t: t.status != "confirmatory"):
        rest = {k: v for k, v in substance(t.expectation).items() if k not in ("a", "b", "than", "algorithms")}
        signature = (t.scene, json.dumps(rest, sort_keys=True), tuple(representative(t.scene, a) for a in t.arms))
        if signature in seen:
            t.duplicate_of = seen[signature]
        else:
            seen[signature] = t


def reference_lines(references, scenes):
    """One line per scene whose reference has a second (the experiment's reference.second_seed)."""
    lines = []
    for scene in scenes:
        second = (references.get(scene) or {}).get("second") if isinstance(references, dict) else None
        if not isinstance(second, dict) or "z" not in second:
            continue
        verdict = "agree" if second.get("agree") else "DISAGREE"
        mism = second.get("zero_variance_mismatches", 0)
        lines.append(f"  {scene}: seed {second.get('seed')}: z = {second['z']:.3g} +/- {second.get('z_se', 0):.2g}"
                     f" over {second.get('terms', 0)} values: {verdict}"
                     + (f"; {mism} zero-variance values differ" if mism else ""))
    return lines


def substance(expectation):
    """An expectation without its free text: its "comment" says why, and changes nothing of what is tested."""
    if isinstance(expectation, dict):
        return {k: v for k, v in expectation.items() if k != "comment"}
    return expectation


def registration(res):
    """(settings, list of (scene key, expectation)) fixed before the runs, or (None, reason) when there is none:
    the folder was rendered before pre-registration existed, or its runs came first. The registration is the
    first one the folder's history (registrations.jsonl) records for the runs' seed, else preregistration.json:
    a registration made again on the same seed is post hoc, since the same seed gives the same data."""
    seed = int((res.manifest.get("config") or {}).get("seed", 0) or 0)
    pre = next((line["registration"] for line in res.registrations
                if isinstance(line, dict) and isinstance(line.get("registration"), dict)
                and int(line.get("seed", -1)) == seed), None)
    if pre is None:
        pre = res.manifest.get("preregistration")
    if not isinstance(pre, dict) or "expectations" not in pre:
        why = (pre or {}).get("damaged") if isinstance(pre, dict) else None
        return None, why or "rendered before pre-registration existed"
    if not pre.get("fixed_before_runs", False):
        return None, "its runs existed before its expectations were registered"
    return pre.get("settings", {}), [(x.get("scene"), substance(x.get("expectation"))) for x in pre["expectations"]
                                     if isinstance(x, dict)]


def history_line(res):
    """What the registration history says, in one line (None without one)."""
    lines = [x for x in res.registrations if isinstance(x, dict)]
    if not lines:
        return None
    first = lines[0]
    events = collections.Counter(x.get("event", "?") for x in lines)
    return (f"  registration history (registrations.jsonl): {len(lines)} line{'s' if len(lines) != 1 else ''} ("
            + ", ".join(f"{n} {e}" for e, n in sorted(events.items())) + f"); the first: {first.get('event')} at"
            f" {first.get('time_utc')}, revision {first.get('git_revision')}, seed {first.get('seed')}")


def finding_pairs(algorithms):
    """Each rung of the ladder against every rung below it, in the registry's order (by name)."""
    return [(a, b) for i, a in enumerate(algorithms) for b in algorithms[:i]]


def findings(runs, scenes, covered, algorithms):
    """Every pair of algorithms (finding_pairs), compared label against label within each sampler the
    experiment ran (v1.1+sobol against bdpt+sobol, not against bdpt+independent)."""
    res = runs.res
    lines = []
    for scene in scenes:
        by_key = {}  # (algorithm, sampler) -> the label named like the algorithm, else the first
        for label in res.labels(scene):
            key = (res.algorithm_of(scene, label), res.sampler_of(scene, label))
            if key not in by_key or label == key[0]:
                by_key[key] = label
        samplers = sorted({k[1] for k in by_key}, key=str)
        for a, b in finding_pairs(algorithms):
            if (scene, a, b) in covered or (scene, b, a) in covered:
                continue
            for sampler in samplers:
                la, lb = by_key.get((a, sampler)), by_key.get((b, sampler))
                if la is None or lb is None or (scene, la, lb) in covered or (scene, lb, la) in covered:
                    continue
                d, basis = runs.pairs(scene, la, lb)
                if not d:
                    continue
                ratio = bootstrap_ratio(d)
                names = f"{a} / {b}" if len(samplers) == 1 else f"{la} / {lb}"
                lines.append(f"  {scene}: {names} MSE ratio {ratio[0]:.3g} [{ratio[1]:.3g}, {ratio[2]:.3g}], "
                             f"two-sided Wilcoxon p = {wilcoxon_two_sided(d):.2g} ({len(d)} pairs"
                             + (f"; {basis})" if basis else ")"))
    return lines


def drift_diagnostics(res, runs, scenes):
    """N x MSE per spp (trial mean, 95% t interval) and the slope of log(N MSE) on log N for each algorithm.

    MSE here is mse_corrected: the reference's own noise (its per-pixel variance of the mean, valid since
    references use the independent sampler) is subtracted, else it alone would make N MSE grow with N. Where
    some run's corrected MSE is not positive (below the reference's resolution), the fit stops below the
    lowest spp with such a run: dropping those runs alone would keep only the larger errors there, and raw
    errors would grow with N by the reference's noise alone."""
    lines = []
    for scene in scenes:
        for label in res.labels(scene):
            by_spp, unresolved = {}, {}
            for (s, l, spp, _), r in runs.rows.items():
                if s == scene and l == label and spp >= runs.min_spp:
                    if r["mse_corrected"] > 0:
                        by_spp.setdefault(spp, []).append(spp * r["mse_corrected"])
                    else:
                        unresolved[spp] = unresolved.get(spp, 0) + 1
            note = ""
            if unresolved:
                stop, why = min(unresolved), unresolved_note(sum(unresolved.values()))
                by_spp = {spp: v for spp, v in by_spp.items() if spp < stop}
                note = f" (spp < {stop} only: at {stop} and more {why})"
                if len(by_spp) < 3:
                    lines.append(f"  {scene} {label}: drift not estimated: {why} from {stop} spp on")
                    continue
            if len(by_spp) < 3:
                continue
            pts = [(math.log(spp), math.log(v)) for spp, vs in by_spp.items() for v in vs]
            b, se, dof = slope_fit(pts)
            half = t_quantile(0.025, dof) * se
            verdict = "flat" if b - half <= 0.0 <= b + half else "DRIFT"
            spps = sorted(by_spp)
            ends = []
            for spp in (spps[0], spps[-1]):
                v = by_spp[spp]
                m = sum(v) / len(v)
                ci = t_quantile(0.025, len(v) - 1) * math.sqrt(sum((x - m) ** 2 for x in v) / (len(v) - 1) / len(v)) if len(v) > 1 else float("nan")
                ends.append(f"{m:.3g} +/- {ci:.2g} at {spp}")
            lines.append(f"  {scene} {label}: N MSE {ends[0]}, {ends[1]} spp; drift {b:+.3f} [{b - half:+.3f}, {b + half:+.3f}]"
                         f" {verdict}{note}")
    return lines


def parse_args(argv=None):
    ap = ArgumentParser(prog="pathlab check", description="The regression check of an experiment's output folder.")
    ap.add_argument("dir", help="an experiment's output folder")
    ap.add_argument("--include-post-hoc", action="store_true",
                    help="let the post hoc expectations decide the exit status too")
    ap.add_argument("--markdown", action="store_true",
                    help="print only the verdicts, as one table (for a results README; check.txt keeps the whole "
                         "report)")
    return ap.parse_args(argv)


def main(argv=None):
    """pathlab check DIR [--include-post-hoc] [--markdown]."""
    a = parse_args(argv)
    out = io.StringIO()
    try:
        with contextlib.redirect_stdout(out):
            status, rows, summary = report(a.dir, a.include_post_hoc)
    except TooFewPoints as e:
        fail(f"pathlab check: {a.dir}: {e}")
    if not a.markdown:
        sys.stdout.write(out.getvalue())
        return status
    print("| verdict | family | expectation | effect | p | adjusted p |")
    print("|---|---|---|---|---|---|")
    for verdict, status_, what, effect, p, padj, _ in rows:
        print(f"| {verdict} | {status_} | {what} | {effect} | {p:.2g} | {padj:.2g} |")
    print()
    print(summary)
    return status


def report(folder, include_post_hoc=False):
    """The check's whole report on stdout; returns (exit status, the verdict rows, the summary line)."""
    res = open_results(folder, "check")
    config = res.manifest.get("config", {}).get("check", {})
    # The settings and expectations in force: the manifest's (the C++ fills in the defaults); a manifest from
    # before it recorded them, the config's over the built renderer's defaults (said on the report).
    fallback = None
    if not res.manifest.get("check_settings") or not res.manifest.get("expectations"):
        try:
            fallback = Catalog(res.manifest).check_defaults()
        except (ValueError, KeyError, TypeError, AttributeError) as e:
            fail(f"pathlab check: {res.folder}/manifest.json: /check_settings: expected it, or the renderer's "
                 f"defaults: {e}")
    settings = res.manifest.get("check_settings") or {**fallback, **config}
    alpha = float(settings["alpha"])
    margin = float(settings["margin"])
    runs = Runs(res, int(settings["min_spp"]))
    # A time-to-error experiment has no defaults: its errors all meet their targets (experiment_config.cpp).
    expectations = (res.manifest.get("expectations") or config.get("expectations")
                    or ({} if res.time_to_error else fallback["expectations"]))
    registered_settings, registered = registration(res)
    scenes = res.scenes()
    print(f"pathlab check: experiment {res.name}, revision {res.revision}")
    if not res.manifest.get("expectations") and not config.get("expectations"):
        print("  the manifest records no expectations: the built renderer's defaults (pathlab catalog) are tested")
    unit = ("(time budget, trial)" if res.equal_time else "(target, trial)" if res.time_to_error
            else f"(spp >= {runs.min_spp}, trial)")
    print(f"  beats: one-sided Wilcoxon signed-rank test of the log MSE ratios over {unit} pairs (exact up to"
          f" {EXACT_WILCOXON_MAX} pairs, else its normal approximation); not_worse: the same test of the log ratios"
          " shifted by the margin; slope: two one-sided t-tests of the least-squares slope against the band;"
          " unbiased: a chi-square of the trials' standardized mean errors. Intervals of ratios: BCa bootstrap 95%"
          " intervals of the geometric mean ratio over the pairs. Holm-corrected at"
          f" family-wise alpha = {alpha} within each family (confirmatory; post hoc)")
    print("  errors are each run's MSE less the reference's own noise (mse_corrected; references use the independent"
          " sampler), raw where a comparison says so")
    history = history_line(res)
    if history:
        print(history)
    if registered_settings is None:
        print(f"  no pre-registration ({registered}): every expectation is post hoc")
        registered = []
    else:
        changed = [k for k in ("alpha", "margin", "min_spp") if float(registered_settings.get(k, 0)) !=
                   float(settings.get(k, 0))]
        print("  confirmatory: the expectations registered before the runs (preregistration.json); post hoc: added"
              " or changed after them" + (f"; the check's {', '.join(changed)} changed after the runs, so every"
                                          " expectation is post hoc" if changed else ""))
        if changed:
            registered = []

    tests = expectation_tests(runs, expectations, scenes, margin, alpha,
                              configured=bool(config.get("expectations")))
    for t in tests:
        if registered and (t.key, substance(t.expectation)) in registered:
            t.status = "confirmatory"
    mark_duplicates(runs, tests)
    families = {"confirmatory": [t for t in tests if t.status == "confirmatory"],
                "post hoc": [t for t in tests if t.status == "post hoc"]}
    verdicts = {}
    for family in families.values():
        # Claims hold when Holm rejects their H0; an "unbiased" expectation is a null hypothesis itself and holds
        # unless rejected, at alpha / m over the family's m such tests (Bonferroni: the family's chance of
        # failing a true one stays below alpha).
        claims = [t for t in family if t.kind != "unbiased"]
        nulls = [t for t in family if t.kind == "unbiased"]
        rejected, adjusted = holm([t.p for t in claims], alpha)
        for t, ok, padj in zip(claims, rejected, adjusted):
            verdicts[id(t)] = ("uninformative" if t.uninformative or (ok and t.wide) else "holds" if ok else "FAILED",
                               padj)
        for t in nulls:
            padj = min(1.0, t.p * len(nulls))
            verdicts[id(t)] = ("holds" if padj >= alpha else "FAILED", padj)
    # A duplicate keeps its own figures and counts once, as the test it repeats (kept in its family's Holm
    # correction, which only makes the others more conservative).
    for t in tests:
        if t.duplicate_of is not None:
            verdicts[id(t)] = ("duplicate", verdicts[id(t)][1])
            t.notes.append(f"duplicate: the same test on the same estimates as \"{t.duplicate_of.what}\""
                           f" [{t.duplicate_of.status}]; it counts once, as that one")
    groups = group_tests(tests, verdicts, alpha)
    tests = tests + groups
    for g in groups:
        families[g.status].append(g)
    print()
    for t in tests:
        verdict, padj = verdicts[id(t)]
        adjusted_by = "Bonferroni-adjusted" if t.kind == "unbiased" else "Holm-adjusted"
        print(f"  {verdict:<13} [{t.status}] {t.what}: {t.effect}; p = {t.p:.2g}, {adjusted_by} {padj:.2g}")
        for n in t.notes:
            print(f"      {n}")
    lines = reference_lines(res.manifest.get("references", {}), scenes)
    if lines:
        print("\nreferences against a second of another seed (z = sum (R1 - R2)^2 / sum (V1 + V2), 1 when each"
              " variance image is right; they agree when |z - 1| <= 3 standard errors):")
        print("\n".join(lines))
    covered = set()
    for scene in scenes:
        for e in expectations.get("*", []) + expectations.get(scene, []):
            if e["test"] == "beats" and e.get("metric", "mse") == "mse":
                covered.add((scene, e["a"], e["b"]))
    # Algorithms whose paths a depth cap cut (a truncated, biased estimate) are left out of the findings.
    capped = {r["algorithm"] for r in res.runs if float(r.get("depth_cap_hits", 0) or 0) > 0}
    lines = [] if res.time_to_error else findings(runs, scenes, covered, [v for v in res.algorithms() if v not in capped])
    if lines:
        print("\nfindings (not expectations; reported, not judged):")
        print("\n".join(lines))
    if not res.equal_time and not res.time_to_error:
        print("\nN x MSE against spp (an unbiased version with independent samples is flat; drift = slope of log(N MSE)"
              " on log N with its 95% interval):")
        print("\n".join(drift_diagnostics(res, runs, scenes)))
    print()
    if not tests:
        print("pathlab check: no expectation applies to this experiment's scenes and versions")
        return 1, [], "pathlab check: no expectation applies"
    rows = [Row(verdicts[id(t)][0], t.status, t.what, t.effect, t.p, verdicts[id(t)][1], t) for t in tests]
    for t in tests:
        if verdicts[id(t)][0] != "holds" and t.group is None:
            print(f"{verdicts[id(t)][0].upper()} [{t.status}]: {t.what}")

    def count(family):
        held = sum(1 for t in family if verdicts[id(t)][0] == "holds")
        un = sum(1 for t in family if verdicts[id(t)][0] == "uninformative")
        dup = sum(1 for t in family if verdicts[id(t)][0] == "duplicate")
        return held, un, dup, len(family) - held - un - dup

    # Only informative tests, each once, decide: an uninformative test could not have failed, and a duplicate
    # is counted as the test it repeats.
    deciding = [t for t in (tests if include_post_hoc else families["confirmatory"])
                if verdicts[id(t)][0] in ("holds", "FAILED") and t.group is None]
    parts = []
    for name, family in families.items():
        held, un, dup, failed = count(family)
        parts.append(f"{name}: {held} of {len(family)} hold" + (f", {un} uninformative" if un else "")
                     + (f", {dup} duplicates" if dup else "") + (f", {failed} not shown" if failed else ""))
    summary = (f"pathlab check: {'; '.join(parts)} (Holm, family-wise alpha = {alpha}; "
               + ("every expectation decides the exit status)" if include_post_hoc
                  else "the confirmatory decide the exit status; --include-post-hoc for all)"))
    print(summary)
    if not deciding:
        print("pathlab check: no informative confirmatory expectation: nothing informative was fixed before these"
              " runs (--include-post-hoc judges the post hoc ones)")
        return 1, rows, summary
    return (0 if all(verdicts[id(t)][0] == "holds" for t in deciding) else 1), rows, summary


if __name__ == "__main__":
    sys.exit(main())
