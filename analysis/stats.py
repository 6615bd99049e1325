"""The statistical tests of pathlab's analysis scripts (analysis.check, analysis.agreement), in plain Python (no scipy):
the exact Wilcoxon signed-rank test, Student's t distribution, a least-squares slope, a bootstrap ratio and
Holm's step-down procedure."""
import math
import random


def wilcoxon_less(d):
    """One-sided exact Wilcoxon signed-rank p-value of H0 'median(d) >= 0' against 'median(d) < 0'.

    Zeros are dropped; ties get mid-ranks, and the exact null distribution is taken over the doubled ranks
    (integers) by dynamic programming."""
    d = [x for x in d if x != 0.0]
    n = len(d)
    if n == 0:
        return 1.0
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
    return min(1.0, 2.0 * min(wilcoxon_less(d), wilcoxon_less([-x for x in d])))


def _betacf(a, b, x):
    """Continued fraction of the incomplete beta function (Lentz's method)."""
    tiny, qab, qap, qam = 1e-300, a + b, a + 1.0, a - 1.0
    c, dd = 1.0, 1.0 - qab * x / qap
    dd = 1.0 / (dd if abs(dd) > tiny else tiny)
    h = dd
    for m in range(1, 400):
        m2 = 2 * m
        aa = m * (b - m) * x / ((qam + m2) * (a + m2))
        dd = 1.0 + aa * dd
        dd = 1.0 / (dd if abs(dd) > tiny else tiny)
        c = 1.0 + aa / c if abs(1.0 + aa / c) > tiny else tiny
        h *= dd * c
        aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2))
        dd = 1.0 + aa * dd
        dd = 1.0 / (dd if abs(dd) > tiny else tiny)
        c = 1.0 + aa / c if abs(1.0 + aa / c) > tiny else tiny
        delta = dd * c
        h *= delta
        if abs(delta - 1.0) < 1e-14:
            break
    return h


def _betai(a, b, x):
    if x <= 0.0:
        return 0.0
    if x >= 1.0:
        return 1.0
    lbt = math.lgamma(a + b) - math.lgamma(a) - math.lgamma(b) + a * math.log(x) + b * math.log(1.0 - x)
    if x < (a + 1.0) / (a + b + 2.0):
        return math.exp(lbt) * _betacf(a, b, x) / a
    return 1.0 - math.exp(lbt) * _betacf(b, a, 1.0 - x) / b


def t_sf(t, dof):
    """P(T > t) for Student's t with dof degrees of freedom."""
    tail = 0.5 * _betai(0.5 * dof, 0.5, dof / (dof + t * t))
    return tail if t > 0 else 1.0 - tail


def chi2_sf(x, k):
    """P(X > x) for chi-square with k degrees of freedom: the regularized upper incomplete gamma Q(k/2, x/2),
    by its series below s + 1 and its continued fraction above (Numerical Recipes 6.2)."""
    if x <= 0.0:
        return 1.0
    s, y = 0.5 * k, 0.5 * x
    log_front = -y + s * math.log(y) - math.lgamma(s)
    if y < s + 1.0:
        term = total = 1.0 / s
        a = s
        for _ in range(100000):
            a += 1.0
            term *= y / a
            total += term
            if abs(term) < abs(total) * 1e-15:
                break
        return max(0.0, 1.0 - total * math.exp(log_front))
    b, c, d = y + 1.0 - s, 1.0 / 1e-300, 1.0 / (y + 1.0 - s)
    h = d
    for i in range(1, 100000):
        an = -i * (i - s)
        b += 2.0
        d = an * d + b
        d = 1e-300 if abs(d) < 1e-300 else d
        c = b + an / c
        c = 1e-300 if abs(c) < 1e-300 else c
        d = 1.0 / d
        h *= d * c
        if abs(d * c - 1.0) < 1e-15:
            break
    return h * math.exp(log_front)


def unbiasedness(groups):
    """A test of 'every group's mean is 0' from independent trials: each group's t statistic (mean over its
    standard error, n - 1 degrees of freedom) is mapped to the normal quantile of the same tail, and the sum
    of their squares is chi-square with one degree of freedom per group under H0. Returns (statistic, dof, p),
    or None when no group has 2 trials with spread."""
    from statistics import NormalDist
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
        z = NormalDist().inv_cdf(1.0 - upper)
        z2 += z * z
        k += 1
    return (z2, k, chi2_sf(z2, k)) if k else None


def slope_fit(points):
    """Least-squares slope of y on x with its standard error and degrees of freedom."""
    n = len(points)
    mx = sum(p[0] for p in points) / n
    my = sum(p[1] for p in points) / n
    sxx = sum((p[0] - mx) ** 2 for p in points)
    b = sum((p[0] - mx) * (p[1] - my) for p in points) / sxx
    resid = sum((p[1] - my - b * (p[0] - mx)) ** 2 for p in points)
    dof = n - 2
    se = math.sqrt(resid / dof / sxx) if dof > 0 else float("inf")
    return b, se, dof


def t_quantile(q, dof):
    """The t quantile of upper tail q, by bisection on t_sf."""
    lo, hi = 0.0, 1e3
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if t_sf(mid, dof) > q:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def bootstrap_ratio(d, seed=1, rounds=4000):
    """exp(mean d) with a 95% percentile bootstrap interval over the pairs."""
    rng = random.Random(seed)
    n = len(d)
    means = sorted(sum(d[rng.randrange(n)] for _ in range(n)) / n for _ in range(rounds))
    return math.exp(sum(d) / n), math.exp(means[int(0.025 * rounds)]), math.exp(means[int(0.975 * rounds) - 1])


def bootstrap_interval(values, stat, seed=1, rounds=2000):
    """The 95% percentile bootstrap interval of stat(values), over resamples of the values (independent units)."""
    rng = random.Random(seed)
    n = len(values)
    draws = sorted(stat([values[rng.randrange(n)] for _ in range(n)]) for _ in range(rounds))
    return draws[int(0.025 * rounds)], draws[int(0.975 * rounds) - 1]


def holm(pvalues, alpha):
    """Which hypotheses Holm's step-down procedure rejects at family-wise level alpha, and the adjusted p."""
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
