#!/usr/bin/python3
"""pathlab agreement DIR [--pair A,B] [--tolerance TAU]: does every algorithm agree with every other, region
by region?

Every unbiased algorithm, with every sampler, has the same expected value for each pixel, so for each region
of a scene (the whole image, the pixels whose primary ray through the pixel centre hits one shape, the
experiment's named window; experiments/region_means.h) the region means must agree. An experiment with an
"agreement" key records them in region_means.csv: per run and region, the mean and the means of 16 groups
of the region's pixels (pixel k of the region, in raster order, in group k mod 16).

The unit of pairing. For labels A and B of one scene and a region, the pairs are the (trial, group):
  d = mean_A(trial, group) - mean_B(trial, group),
with expectation 0 for every pair when A and B agree. The pairs are independent of each other:
  - trials have distinct seeds (they share seeds across labels, which pairing uses and does not assume
    away: A and B may be correlated within a pair);
  - the groups of one run are disjoint sets of pixels, and the samplers allowed here (those the manifest's
    catalog marks independent_pixels) draw each pixel's values from a hash of (seed, pixel), independently of
    every other pixel; with the point pixel filter no sample adds to another pixel's value (the light
    tracing of an algorithm with that trait, which splats into other pixels, is off under it).
So the mean of the d has its variance estimated by s^2 / n (n = trials x groups pairs, whatever the spread of
the samples within a pixel), and the test is a two-sided paired t-test with n - 1 degrees of freedom.
The script refuses (exit 2) an experiment whose samplers or pixel filter break that independence.

Every (scene, region, pair of labels) is one test; the family is every test of the run, at family-wise
level alpha ("agreement": {"alpha"}, default 0.01) by Sidak's correction: a test fails when its p-value is
below 1 - (1 - alpha)^(1/m).

A tolerance ("agreement": {"tolerance": tau}, default 0) makes each test one of a minimum effect: the null
hypothesis is |E d| <= tau m (m the mean of the two labels' region means), the alternative |E d| > tau m, the
statistic t = (|mean d| - tau m) / se with the sign of mean d (0 within the tolerance; every t printed and in
agreement.csv is this one), and p = min(1, 2 P(T >= t)), which is the two-sided p above at tau = 0 and has size
at most alpha at every point of the null. It is for pairs of labels that trace the same paths under a trial's common
random numbers (v0.5 and v0.75 on Lambertian surfaces, where BRDF sampling is cosine sampling): their
differences hold no Monte Carlo noise, only rounding, which a test of E d = 0 resolves. tau is set far above
rounding (1e-7 of the mean) and far below the bugs the test is for (0.06% of the image).

The test's registration: the driver records the config's "agreement" block, without its comments, in
preregistration.json before the folder's first run. The script compares it with the block in force and says
whether the test (alpha, tolerance, exclusions) is the registered one, and a verdict of a test changed after
the runs is printed as post hoc. `--tolerance TAU` tests with another tolerance: an exploratory analysis, whose
verdict is printed as post hoc.

Some tests cannot hold, and the experiment says which and why ("agreement": {"exclude": [{scene,
algorithms, regions, reason}]}): an algorithm that cannot sample a delta lobe (v0.5 renders mirrors black),
or an estimator so heavy-tailed at the experiment's sample count that its trial means are skewed and its
variance estimate misses the tail (the t-test's normal approximation does not hold). A test is excluded
when its scene matches, one of its two labels is one of `algorithms` or runs one of them (a label names
one entry where several run the same algorithm: adaptive settings), and its region is one of
`regions` (every region without them). Excluded tests are printed with their figures under their reason
and left out of the family. Exit status 0 when every other test passes, 1 when some pair disagrees.
Output: the summary on stdout, every test in DIR/agreement.csv (with its exclusion, if any).
"""
import argparse
import csv
import dataclasses
import math
import os
import sys
from typing import List, Optional

from .agreement_format import print_bias_markdown, print_markdown, print_text, rel
from .region_means import collect, read_manifest, read_region_means, require_independent_groups, test_settings
from .results import ArgumentParser, fail
from .stats import t_sf


def t_two_sided_p(t, dof):
    """P(|T| >= |t|) for Student's t with dof degrees of freedom."""
    return 0.0 if math.isinf(t) else 2.0 * t_sf(abs(t), dof)


def paired_t(d, bound=0.0):
    """(mean, standard error, t, p) of the paired differences d; t = 0 and p = 1 when every d is 0. With a
    bound b > 0 the test is the minimum-effect test of |E d| <= b: t = (|mean| - b) / se with the sign of the
    mean (0 within the bound) and p = min(1, 2 P(T >= t))."""
    n = len(d)
    mean = sum(d) / n
    var = sum((x - mean) ** 2 for x in d) / (n - 1)
    se = math.sqrt(var / n)
    if se == 0.0:
        beyond = abs(mean) > bound
        return mean, 0.0, (math.copysign(math.inf, mean) if beyond else 0.0), (0.0 if beyond else 1.0)
    if bound == 0.0:
        t = mean / se
        return mean, se, t, t_two_sided_p(t, n - 1)
    excess = max(0.0, (abs(mean) - bound) / se)
    return mean, se, math.copysign(excess, mean), (1.0 if excess == 0.0 else min(1.0, 2.0 * t_sf(excess, n - 1)))


@dataclasses.dataclass(eq=False)
class PairTest:
    """One test: labels a and b of a scene agree in a region, over `pairs` (trial, pixel group) pairs. mean_a
    and mean_b are the labels' region means, diff the mean difference, se its standard error, t and p the
    test's; fails: p below the family's per-test level; excluded: the experiment's exclusion (its index in
    "agreement"."exclude") that leaves the test out of the family, None for a test in it."""
    scene: str
    region: str
    a: str
    b: str
    pairs: int
    mean_a: float
    mean_b: float
    diff: float
    se: float
    t: float
    p: float
    fails: bool = False
    excluded: Optional[int] = None

    COLUMNS = ("scene", "region", "a", "b", "pairs", "mean_a", "mean_b", "diff", "se", "t", "p", "fails", "excluded")

    def csv_row(self):
        """agreement.csv's row: floats to 10 significant digits, the exclusion's index or empty."""
        row = {k: getattr(self, k) for k in self.COLUMNS}
        row["excluded"] = "" if self.excluded is None else str(self.excluded)
        return {k: (f"{v:.10g}" if isinstance(v, float) else v) for k, v in row.items()}

    def relative_diff(self):
        """(A - B) / B (relative to A where B is 0)."""
        return rel(self.diff, self.mean_b, self.mean_a)


def run_tests(data, means, tolerance=0.0):
    tests = []
    for scene, regions in data.items():
        for region, labels in regions.items():
            names = sorted(labels)
            for i, a in enumerate(names):
                for b in names[i + 1:]:
                    keys = sorted(set(labels[a]) & set(labels[b]))
                    if len(keys) < 2:
                        continue
                    d = [labels[a][k] - labels[b][k] for k in keys]
                    if not any(d):
                        continue  # identical (a black region): nothing to test
                    ma = sum(means[(scene, region, a)]) / len(means[(scene, region, a)])
                    mb = sum(means[(scene, region, b)]) / len(means[(scene, region, b)])
                    mean, se, t, p = paired_t(d, tolerance * 0.5 * (abs(ma) + abs(mb)))
                    tests.append(PairTest(scene, region, a, b, len(keys), ma, mb, mean, se, t, p))
    return tests


def without_comments(node):
    """A JSON value without its free text: every "comment" member, at any depth."""
    if isinstance(node, dict):
        return {k: without_comments(v) for k, v in node.items() if k != "comment"}
    if isinstance(node, list):
        return [without_comments(v) for v in node]
    return node


def registration(manifest, config):
    """(confirmatory: True, False or None when nothing was recorded, one line saying which and why): the test
    in force (the config's "agreement" block, comments aside) against the one preregistration.json holds."""
    pre = manifest.get("preregistration")
    if not isinstance(pre, dict) or "agreement" not in pre:
        why = pre.get("damaged") if isinstance(pre, dict) else None
        return None, "not recorded (" + (why or "preregistration.json holds no agreement block: the folder "
                                         "was rendered before pathlab recorded the test") + ")"
    where = (pre.get("provenance") or {})
    stamp = f"revision {where.get('git_revision', '?')}, {where.get('time_utc', '?')}"
    if not pre.get("fixed_before_runs", False):
        return False, f"post hoc: the folder's runs came before the test was registered ({stamp})"
    if without_comments(config.get("agreement", {})) != without_comments(pre["agreement"]):
        return False, f"post hoc: the test differs from the one registered before the runs ({stamp})"
    return True, f"confirmatory: the test (alpha, tolerance, exclusions) registered before the runs ({stamp})"


@dataclasses.dataclass
class SceneLine:
    """One scene's figures over the family's tests: its regions, tests and disagreements, the image-mean
    differences' standard errors (relative, sorted) and the test of largest |t|."""
    regions: int
    tests: int
    failed: int
    ses: List[float]
    worst: PairTest


@dataclasses.dataclass
class Agreement:
    """The agreement of one experiment, as both formatters print it: the design (labels, spp, trials, groups),
    the family (m tests at family-wise alpha, Sidak's per-test level, the tolerance), the registration, every
    test, the failed ones, each scene's line (None: every test of it excluded), the exclusions (each with its
    "index" in the config's list), the summary's words, the verdict ("PASSED: " or "FAILED: " and the summary),
    the number of excluded tests and the labels in the order of region_means.csv. The last four are the whole
    run's, also where only() keeps one scene."""
    name: str
    labels: int
    spp: List[int]
    trials: int
    groups: int
    m: int
    alpha: float
    level: float
    tolerance: float
    registered: str
    tests: List[PairTest]
    failed: List[PairTest]
    scenes: List[tuple]
    exclusions: List[dict]
    summary: str
    verdict: str
    excluded_count: int
    label_order: List[str]

    def only(self, scene):
        """The same, with only one scene's lines, tests, exclusions and disagreements (`--markdown --scene`)."""
        return dataclasses.replace(self, scenes=[(n, v) for n, v in self.scenes if n == scene],
                                   tests=[t for t in self.tests if t.scene == scene],
                                   exclusions=[e for e in self.exclusions if e["scene"] == scene],
                                   failed=[t for t in self.failed if t.scene == scene])

    def excluded_by(self, exclusion):
        """The tests an exclusion leaves out (exclusion: one of self.exclusions)."""
        return [t for t in self.tests if t.excluded == exclusion["index"]]


def write_csv(folder, tests):
    with open(os.path.join(folder, "agreement.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=PairTest.COLUMNS)
        w.writeheader()
        for t in tests:
            w.writerow(t.csv_row())


def label_pair(text):
    """--pair's value: two labels, A,B."""
    if text.count(",") != 1:
        raise argparse.ArgumentTypeError("expected two labels, A,B")
    return tuple(text.split(","))


def parse_args(argv=None):
    ap = ArgumentParser(prog="pathlab agreement",
                        description="Does every label agree with every other, region by region?")
    ap.add_argument("dir", help="the output folder of an experiment with \"agreement\"")
    ap.add_argument("--pair", type=label_pair, help="only the tests of these two labels, A,B")
    ap.add_argument("--markdown", action="store_true", help="the tests as Markdown tables (for a results README)")
    ap.add_argument("--scene", help="with --markdown: only this scene's tests")
    ap.add_argument("--bias-against", metavar="LABEL",
                    help="with --markdown: only every other label's bias against LABEL, with its interval, per region")
    ap.add_argument("--tolerance", type=float,
                    help="test with this tolerance instead of the experiment's (an exploratory, post hoc analysis)")
    a = ap.parse_args(argv)
    if a.scene is not None and not a.markdown:
        fail("pathlab agreement: --scene: expected a scene name, with --markdown")
    if a.bias_against is not None and not a.markdown:
        fail("pathlab agreement: --bias-against: expected a label, with --markdown")
    return a


def exclude(tests, exclusions, algorithm):
    """Marks each test an exclusion covers (its scene, one of its labels or their algorithms, its region): the
    first exclusion that covers it, by index. The experiment file accepts a label or an algorithm in
    "algorithms" (experiments/check_config.cpp), so both match here."""
    def named(label, e):
        return label in e["algorithms"] or algorithm[label] in e["algorithms"]

    for t in tests:
        for i, e in enumerate(exclusions):
            if (t.scene == e["scene"] and (named(t.a, e) or named(t.b, e))
                    and ("regions" not in e or t.region in e["regions"])):
                t.excluded = i
                break


def scene_lines(data, family):
    """(scene, SceneLine or None when every test of it is excluded) for each scene, in the data's order."""
    out = []
    for scene in data:
        st = [t for t in family if t.scene == scene]
        if not st:
            out.append((scene, None))
            continue
        image = [t for t in st if t.region == "image"]
        ref = image[0].mean_a if image else 0.0
        ses = sorted(rel(t.se, ref) for t in image) or [float("nan")]
        out.append((scene, SceneLine(len(data[scene]), len(st), sum(t.fails for t in st), ses,
                                     max(st, key=lambda t: abs(t.t)))))
    return out


def tolerance_in_force(a, catalog, tolerance, registration_line):
    """(tolerance, registration line): the experiment's, or --tolerance's (within the C++ grammar's range), which
    makes the analysis post hoc."""
    if a.tolerance is None:
        return tolerance, registration_line
    top = float(catalog.agreement_default("tolerance_max"))
    if not 0.0 <= a.tolerance <= top:
        fail(f"pathlab agreement: --tolerance: expected a number in [0, {top:g}], got {a.tolerance:g}")
    if a.tolerance == tolerance:
        return tolerance, registration_line
    return a.tolerance, f"post hoc: --tolerance {a.tolerance:g} given instead of the experiment's"


def agreement(a):
    """The Agreement of the folder a.dir under the command line's options a."""
    folder = a.dir
    manifest, config = read_manifest(folder)
    catalog, alpha, tolerance = test_settings(folder, manifest, config)
    rows, groups = read_region_means(folder, manifest)
    require_independent_groups(folder, catalog, config, rows)
    confirmatory, registered = registration(manifest, config)
    tolerance, registered_now = tolerance_in_force(a, catalog, tolerance, registered)
    confirmatory = False if registered_now != registered else confirmatory
    data, algorithm, means = collect(rows, groups)
    named = [("pair", label) for label in a.pair or ()] + ([("bias-against", a.bias_against)] if a.bias_against else [])
    for option, label in named:
        if label not in algorithm:
            fail(f"pathlab agreement: --{option}: label {label} is not in {folder}/region_means.csv "
                 f"(expected one of {', '.join(sorted(algorithm))})")
    tests = run_tests(data, means, tolerance)
    if not tests:
        fail(f"pathlab agreement: {folder}/region_means.csv: expected at least two labels per scene")
    exclusions = [dict(e, index=i) for i, e in enumerate(config.get("agreement", {}).get("exclude", []))]
    exclude(tests, exclusions, algorithm)
    family = [t for t in tests if t.excluded is None]
    m = len(family)
    if m == 0:
        fail(f"pathlab agreement: {folder}/manifest.json: /config/agreement/exclude: leaves no test")
    level = -math.expm1(math.log1p(-alpha) / m)  # Sidak: 1 - (1 - alpha)^(1/m)
    for t in tests:
        t.fails = t.p < level
    failed = [t for t in family if t.fails]
    summary = (f"{len(failed)} of {m} tests disagree" if failed else
               "every pair of labels agrees in every region"
               + (f" (the {len(tests) - m} excluded tests aside)" if len(tests) > m else ""))
    if confirmatory is False:
        summary += " (post hoc: see the registration)"
    return Agreement(manifest.get("experiment", os.path.basename(os.path.normpath(folder))),
                     len({r["label"] for r in rows}), sorted({int(float(r["spp"])) for r in rows}),
                     len({r["trial"] for r in rows}), groups, m, alpha, level, tolerance, registered_now, tests,
                     failed, scene_lines(data, family), exclusions, summary,
                     ("FAILED: " if failed else "PASSED: ") + summary, len(tests) - m,
                     list(dict.fromkeys(r["label"] for r in rows)))


def main(argv=None):
    a = parse_args(argv)
    s = agreement(a)
    status = 1 if s.failed else 0
    if a.markdown:
        if a.scene is not None and a.scene not in [n for n, _ in s.scenes]:
            fail(f"pathlab agreement: --scene: {a.scene} is not in {a.dir}/region_means.csv "
                 f"(expected one of {', '.join(n for n, _ in s.scenes)})")
        shown = s.only(a.scene) if a.scene is not None else s
        if a.bias_against is not None:
            print_bias_markdown(shown, a.bias_against, s.label_order)
            return status
        print_markdown(shown, a.pair)
        return status
    print_text(s, a.pair)
    write_csv(a.dir, s.tests)
    print(f"{s.verdict} at family-wise alpha = {s.alpha}")
    return status


if __name__ == "__main__":
    sys.exit(main())
