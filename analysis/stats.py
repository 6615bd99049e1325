"""The statistical tests of pathlab's analysis scripts (analysis.check, analysis.agreement), from scipy.stats
where it has them: the Wilcoxon signed-rank test, Student's t, chi-square and normal distributions, the
least-squares slope and the BCa bootstrap. What stays hand-written says why in one line."""
import math

import numpy as np
from scipy import stats as _stats


def _has_ties(d):
    a = sorted(abs(x) for x in d)
    return any(x == y for x, y in zip(a, a[1:]))


# Up to this many nonzero pairs the signed-rank test is exact (scipy's exact null takes 0.4 s at 400, 10 s at
# 1000); above, scipy's normal approximation with the tie correction (its error in p is below 3% of p there).
EXACT_WILCOXON_MAX = 400


def wilcoxon_method(d):
    """'exact' or 'normal approximation': how wilcoxon_less tests these pairs."""
    return "exact" if sum(1 for x in d if x != 0.0) <= EXACT_WILCOXON_MAX else "normal approximation"


def wilcoxon_less(d):
    """One-sided Wilcoxon signed-rank p-value of H0 'median(d) >= 0' against 'median(d) < 0'; zeros are dropped
    (Wilcoxon's convention). Exact up to EXACT_WILCOXON_MAX pairs (scipy's null without ties), else scipy's
    normal approximation."""
    d = [x for x in d if x != 0.0]
    if not d:
        return 1.0
    if len(d) > EXACT_WILCOXON_MAX:
        return float(_stats.wilcoxon(d, alternative="less", method="approx").pvalue)
    if not _has_ties(d):
        return float(_stats.wilcoxon(d, alternative="less", method="exact").pvalue)
    return _wilcoxon_less_tied(d)


def _wilcoxon_less_tied(d):
    """Hand-written because scipy 1.10's exact null assumes distinct |d|: with ties, mid-ranks and the exact null
    distribution over the doubled ranks (integers), by dynamic programming."""
    n = len(d)
    order = sorted(range(n), key=lambda i: abs(d[i]))
    ranks = [0.0] * n
    i = 0
    while i < n:
        j = i
        while j + 1 < n and abs(d[order[j + 1]]) == abs(d[order[i]]):
            j += 1
        for k in range(i, j + 1):
            ranks[order[k]] = (i + j) / 2.0 + 1.0
        i = j + 1
    r2 = [int(round(2 * r)) for r in ranks]
    w_plus = sum(r for r, x in zip(r2, d) if x > 0)
    total = sum(r2)
    counts = [0] * (total + 1)
    counts[0] = 1
    for r in r2:
        for s in range(total, r - 1, -1):
            counts[s] += counts[s - r]
    # P(W+ <= observed) under H0 (each sign equally likely).
    return sum(counts[: w_plus + 1]) / float(2 ** n)


def wilcoxon_two_sided(d):
    """The two-sided exact Wilcoxon signed-rank p-value: twice the smaller one-sided one."""
    return min(1.0, 2.0 * min(wilcoxon_less(d), wilcoxon_less([-x for x in d])))


def t_sf(t, dof):
    """P(T > t) for Student's t with dof degrees of freedom."""
    return float(_stats.t.sf(t, dof))


def chi2_sf(x, k):
    """P(X > x) for chi-square with k degrees of freedom."""
    return float(_stats.chi2.sf(x, k))


def unbiasedness(groups):
    """A test of 'every group's mean is 0' from independent trials: each group's t statistic (mean over its
    standard error, n - 1 degrees of freedom) is mapped to the normal quantile of the same tail, and the sum
    of their squares is chi-square with one degree of freedom per group under H0. Returns (statistic, dof, p),
    or None when no group has 2 trials with spread. (Hand-written: scipy has no combination of t tests of
    unequal sizes into one chi-square.)"""
    z2, k = 0.0, 0
    for values in groups:
        n = len(values)
        if n < 2:
            continue
        m = sum(values) / n
        sd = math.sqrt(sum((v - m) ** 2 for v in values) / (n - 1))
        if not sd > 0.0:
            continue
        t = m / (sd / math.sqrt(n))
        upper = min(max(t_sf(abs(t), n - 1), 1e-300), 0.5)
        z = float(_stats.norm.isf(upper))
        z2 += z * z
        k += 1
    return (z2, k, chi2_sf(z2, k)) if k else None


def slope_fit(points):
    """Least-squares slope of y on x with its standard error and degrees of freedom (scipy's linregress);
    ValueError when fewer than 3 points or a single x leave no slope with an error."""
    if len(points) < 3 or len({p[0] for p in points}) < 2:
        raise ValueError(f"expected at least 3 points at 2 or more sample counts for a slope, got {len(points)}"
                         f" at {len({p[0] for p in points})}")
    fit = _stats.linregress([p[0] for p in points], [p[1] for p in points])
    return float(fit.slope), float(fit.stderr), len(points) - 2


def t_quantile(q, dof):
    """The t quantile of upper tail q."""
    return float(_stats.t.isf(q, dof))


def _bca(values, statistic, seed, rounds):
    """scipy's BCa bootstrap 95% interval of statistic over resamples of values (independent units), with a
    fixed seed; a sample without spread has the degenerate interval at its value."""
    value = statistic(values)
    if len(values) < 2 or len(set(values)) < 2:
        return value, value
    r = _stats.bootstrap((np.asarray(values, dtype=float),), statistic, vectorized=False, n_resamples=rounds,
                         method="BCa", random_state=np.random.default_rng(seed))
    lo, hi = float(r.confidence_interval.low), float(r.confidence_interval.high)
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return value, value
    return lo, hi


def bootstrap_ratio(d, seed=1, rounds=4000):
    """The geometric mean ratio exp(mean d) with the BCa bootstrap 95% interval of it over the pairs."""
    lo, hi = _bca(list(d), lambda x: float(np.mean(x)), seed, rounds)
    return math.exp(sum(d) / len(d)), math.exp(lo), math.exp(hi)


def bootstrap_interval(values, stat, seed=1, rounds=2000):
    """The BCa bootstrap 95% interval of stat(values), over resamples of the values (independent units); the
    values may be tuples (a unit of several numbers), resampled by index."""
    index = list(range(len(values)))
    if len(values) < 2:
        v = stat(values)
        return v, v
    r = _stats.bootstrap((np.asarray(index),), lambda i: stat([values[int(k)] for k in i]), vectorized=False,
                         n_resamples=rounds, method="BCa", random_state=np.random.default_rng(seed))
    lo, hi = float(r.confidence_interval.low), float(r.confidence_interval.high)
    if not (math.isfinite(lo) and math.isfinite(hi)):
        v = stat(values)
        return v, v
    return lo, hi


def holm(pvalues, alpha):
    """Which hypotheses Holm's step-down procedure rejects at family-wise level alpha, and the adjusted p.
    (Hand-written: scipy has no multiple-comparison correction; statsmodels is not a dependency.)"""
    m = len(pvalues)
    order = sorted(range(m), key=lambda i: pvalues[i])
    rejected, adjusted, running, stop = [False] * m, [1.0] * m, 0.0, False
    for k, i in enumerate(order):
        running = max(running, min(1.0, (m - k) * pvalues[i]))
        adjusted[i] = running
        if not stop and pvalues[i] <= alpha / (m - k):
            rejected[i] = True
        else:
            stop = True
    return rejected, adjusted
