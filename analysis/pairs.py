"""The pairs a paired test of pathlab check compares, and the errors it compares them by.

The unit of pairing. Trials share their seeds across algorithms (common random numbers), and every
(spp, trial) point has a seed of its own, so for an equal-spp experiment the pairs
  d = log MSE_A - log MSE_B   over every (spp >= min_spp, trial)
are independent of each other (they assume nothing of the samples within a pixel: each run's MSE is one
number). Pooling spp multiplies the pairs: the demo's 3 trials x 7 spp give 21 pairs, so an exact test can
reach p = 2^-21 where 3 trials alone stop at 1/8. In an equal-time experiment the pairs are over every
(time budget, trial): equal time is what such a comparison is for, so "A beats B" there is an efficiency
claim (the spp each run reached differs, and the drift diagnostics are left out). In a time-to-error experiment
they are over every (target, trial), and the one test is `beats` in "wall_s": A reached the target sooner.

Errors are reference-noise-corrected (error_values): a run's MSE against the reference less the reference's
own mean variance of its mean, so that the reference's noise does not pull every ratio toward 1. Where a run's
corrected error is not positive (the reference cannot resolve it), that comparison uses the raw errors of all
its pairs and says so.
"""
import math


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

