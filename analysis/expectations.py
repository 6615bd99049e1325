"""The tests of each kind of expectation pathlab check judges, made from an experiment's runs (analysis/pairs.py).

Expectations (the experiment's "check": {"expectations": {scene or "*": [...]}}, else the defaults of
experiments/check_config.cpp; the manifest records those in force):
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
A paired test is uninformative, and does not hold, when its two arms' MSEs agree within 1% in every pair (the
comparison could not have failed). Each paired test also prints the smallest shift of the mean log ratio it
detects at alpha with power 0.8 (from the pairs' spread), and says when p sits at its exact floor 2^-n; each
slope test prints the half-width its design resolves. The effect size is the geometric mean MSE ratio
exp(mean d) with a 95% bootstrap interval over the pairs (fixed seed).
"""
import collections
import json
import math

from .pairs import POOLED, PooledRuns
from .stats import bootstrap_ratio, slope_fit, t_quantile, t_sf, unbiasedness, wilcoxon_less
from .verdict import Estimate, Test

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



def expectation_tests(runs, expectations, scenes, defaults, alpha, configured=True):
    """The Tests of every (scene, expectation, compared pair), with the check's defaults ({margin, slope_margin}:
    a not_worse test's margin, a slope test's margin around its expected slope). An expectation the runs cannot test raises
    TooFewPoints when the experiment configured it; a default one (configured False) is left out, and
    said so on stdout."""
    tests = []
    for scene in scenes:
        for key in ("*", scene):
            for e in expectations.get(key, []):
                if e.get("over_scenes") == "pooled":
                    continue
                try:
                    found = tests_of(runs, scene, key, e, defaults, alpha)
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
            tests.extend(tests_of(PooledRuns(runs, scenes), POOLED, "*", e, defaults, alpha))
    return tests


def group_tests(tests):
    """The expectations with "in_at_least": k, each one Test over its judged per-scene tests: it holds when at
    least k of them hold (their Holm-adjusted p below alpha); its p-values are the k-th smallest of theirs, raw
    and adjusted. Returns the group Tests, judged."""
    groups = collections.OrderedDict()
    for t in tests:
        if t.group is not None:
            groups.setdefault(t.group, []).append(t)
    out = []
    for (_, k), members in groups.items():
        e, first = members[0].expectation, members[0]
        held = [t for t in members if t.holds]
        kth = min(k, len(members)) - 1
        claim = first.what.split(": ", 1)[1] if ": " in first.what else first.what
        g = Test(f"{k} of {len(members)} scenes", "*", e, f"in at least {k} of {len(members)} scenes: {claim}",
                 sorted(t.p for t in members)[kth], f"holds in {len(held)} of {len(members)} scenes"
                 + (f" ({', '.join(t.scene for t in held)})" if held else ""),
                 ["its members' verdicts are listed with theirs; the member tests count only through it"])
        g.status = first.status
        for t in members:
            t.notes.append(f"counts toward \"{g.what}\"")
        g.verdict = "holds" if len(held) >= k else "FAILED"
        g.p_adjusted = sorted(t.p_adjusted for t in members)[kth]
        out.append(g)
    return out


def tests_of(runs, scene, key, e, defaults, alpha):
    """The Tests of one expectation in one scene (one per compared pair or algorithm); [] for a kind not known
    here (the C++ grammar admits only those of TESTS)."""
    make = TESTS.get(e["test"])
    return make(runs, scene, key, e, defaults, alpha) if make else []


def beats_tests(runs, scene, key, e, _defaults, alpha):
    """A beats B in the expectation's metric, by its factor (a time factor in "wall_s", an RMSE factor else)."""
    metric = e.get("metric", "mse")
    factor = float(e.get("factor", 1.0))
    d, basis = runs.pairs(scene, e["a"], e["b"], metric)
    if not d:
        return []
    d_mse = d if metric == "mse" else runs.pairs(scene, e["a"], e["b"], "mse")[0]
    what = {"mse_x_rays": "ray efficiency", "region_mse": "region MSE", "wall_s": "time to the target"}.get(
        metric, "MSE")
    timed = metric == "wall_s"  # a factor on the time itself, not on the RMSE
    ratio = bootstrap_ratio(d)
    by = ((f" by {factor:g}x (ratio below {1 / factor:.3g})" if timed else
           f" by {factor:g}x in RMSE (ratio below {1 / factor ** 2:.3g})") if factor > 1.0 else "")
    shifted = [x + (1.0 if timed else 2.0) * math.log(factor) for x in d]
    p = wilcoxon_less(shifted)
    notes, same = paired_notes(shifted, d_mse, p, alpha)
    split = runs.efficiency_split(scene, e["a"], e["b"]) if metric == "mse" else None
    if split:
        notes.append(split)
    effect = (f"{what} ratio {ratio[0]:.3g} [{ratio[1]:.3g}, {ratio[2]:.3g}]"
              + ("" if timed else f" (RMSE factor {ratio[0] ** -0.5:.3g} [{ratio[2] ** -0.5:.3g},"
                                  f" {ratio[1] ** -0.5:.3g}])")
              + f", {len(d)} pairs" + (f"; {basis}" if basis else ""))
    return [Test(scene, key, e, f"{scene}: {e['a']} beats {e['b']} in {what}{by}", p, effect, notes, same,
                 Estimate(f"{what} ratio", ratio[0], ratio[1], ratio[2]), arms=(e["a"], e["b"]))]


def not_worse_tests(runs, scene, key, e, defaults, alpha):
    """A is not worse than each of `than` by more than the margin in MSE (a non-inferiority test each)."""
    margin = e.get("margin", defaults["margin"])
    out = []
    for b in e["than"]:
        d, basis = runs.pairs(scene, e["a"], b)
        if not d:
            continue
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
        out.append(Test(scene, key, e, f"{scene}: {e['a']} is not worse than {b} by more than {100 * margin:.0f}%"
                        " in MSE", p, f"MSE ratio {ratio[0]:.3g} [{ratio[1]:.3g}, {ratio[2]:.3g}], {len(d)} pairs"
                        + (f"; {basis}" if basis else ""), notes, same,
                        Estimate("MSE ratio", ratio[0], ratio[1], ratio[2]), arms=(e["a"], b), wide=wide))
    return out


def unbiased_tests(runs, scene, key, e, _defaults, _alpha):
    """Each algorithm's mean signed error is 0 at every spp (a null hypothesis: it holds unless rejected)."""
    out = []
    for a in e["algorithms"]:
        groups = runs.bias_groups(scene, a)
        r = unbiasedness(groups)
        if not r:
            continue
        stat, k, p = r
        # What these trials resolve: 3 standard errors of a spp point's mean error, at the noisiest spp and at
        # the least noisy.
        ses = [math.sqrt(sum((v - sum(g) / len(g)) ** 2 for v in g) / (len(g) - 1) / len(g))
               for g in groups if len(g) > 1]
        notes = [f"resolves a bias of 3 standard errors of a point's mean error: {3 * max(ses):.2g} at the"
                 f" noisiest spp, {3 * min(ses):.2g} at the least noisy"]
        out.append(Test(scene, key, e, f"{scene}: {a} is unbiased", p,
                        f"chi-square {stat:.3g} on {k} spp points (the trials' mean error at each, standardized)",
                        notes, estimate=Estimate("chi-square", stat, None, None), arms=(a,)))
    return out


def slope_band(e, margin_default):
    """(low, high, text) of a slope expectation: its band as given, or its expected slope +/- its margin."""
    if "band" in e:
        lo, hi = e["band"]
        return lo, hi, f"[{lo}, {hi}]"
    margin = e.get("margin", margin_default)
    return e["expected"] - margin, e["expected"] + margin, f"{e['expected']:g} +/- {margin:g}"


def slope_tests(runs, scene, key, e, defaults, alpha):
    """Each algorithm's RMSE slope against spp lies in the band (TOST on the least-squares slope)."""
    lo, hi, band_text = slope_band(e, defaults["slope_margin"])
    out = []
    for a in e["algorithms"]:
        pts, basis = runs.slope_points(scene, a)
        if pts is not None and (len(pts) < 3 or len({x for x, _ in pts}) < 2):
            raise TooFewPoints(f"{scene}: {a} RMSE slope: expected at least 3 runs at 2 or more sample counts"
                               f" >= min_spp ({runs.min_spp}), got {len(pts)} at {len({x for x, _ in pts})}"
                               " (render more sample counts, or lower check.min_spp)")
        if not pts:
            continue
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
                        f" least-squares slope), {len(pts)} runs" + (f"; {basis}" if basis else ""), notes, False,
                        Estimate("slope", b, b - half, b + half), arms=(a,), wide=wide))
    return out


TESTS = {"beats": beats_tests, "not_worse": not_worse_tests, "unbiased": unbiased_tests, "slope": slope_tests}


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


def substance(expectation):
    """An expectation without its free text: its "comment" says why, and changes nothing of what is tested."""
    if isinstance(expectation, dict):
        return {k: v for k, v in expectation.items() if k != "comment"}
    return expectation
