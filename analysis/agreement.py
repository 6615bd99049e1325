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
when its scene matches, one of its two labels runs one of the algorithms, and its region is one of
`regions` (every region without them). Excluded tests are printed with their figures under their reason
and left out of the family. Exit status 0 when every other test passes, 1 when some pair disagrees.
Output: the summary on stdout, every test in DIR/agreement.csv (with its exclusion, if any).
"""
import argparse
import csv
import math
import os
import sys

from .stats import t_sf
from .results import ArgumentParser, fail, load_json, read_rows, verify_files
from .catalog import Catalog


def t_two_sided_p(t, dof):
    """P(|T| >= |t|) for Student's t with dof degrees of freedom."""
    return 0.0 if math.isinf(t) else 2.0 * t_sf(abs(t), dof)


# --- the tests -------------------------------------------------------------------------------------------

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


# The columns of region_means.csv that are not numbers.
REGION_MEAN_TEXT = ("scene", "algorithm", "label", "sampler", "region", "fingerprint", "seed")


def load(folder):
    path = os.path.join(folder, "region_means.csv")
    manifest_path = os.path.join(folder, "manifest.json")
    if not os.path.isfile(path) or not os.path.isfile(manifest_path):
        fail(f"pathlab agreement: {folder}: expected region_means.csv and manifest.json "
             "(the output of an experiment with an \"agreement\" key)")
    try:
        manifest = load_json(manifest_path)
    except ValueError as e:
        fail(f"pathlab agreement: {e}")
    if not isinstance(manifest, dict):
        fail(f"pathlab agreement: {manifest_path}: expected an object (an experiment's manifest)")
    config = manifest.get("config", {})
    if not manifest.get("complete", False):
        fail(f"pathlab agreement: {manifest_path}: /complete: expected a finished experiment "
             f"({len(manifest.get('missing_jobs', []))} runs missing)")
    try:
        catalog = Catalog(manifest)
        settings = manifest.get("agreement_settings") or config.get("agreement", {})
        defaults = catalog.agreement_defaults()
        alpha = float(settings.get("alpha", defaults["alpha"]))
        tolerance = float(settings.get("tolerance", defaults.get("tolerance", 0.0)))
    except (ValueError, KeyError, TypeError, AttributeError) as e:
        fail(f"pathlab agreement: {manifest_path}: /catalog: expected the renderer's facts, got {e}")
    try:
        verify_files(folder, manifest)
        rows, header = read_rows(path, numeric=lambda column: column not in REGION_MEAN_TEXT,
                                 required=("scene", "region", "label", "algorithm", "sampler"))
    except ValueError as e:
        fail(f"pathlab agreement: {e}")
    # The pixel groups per region are the file's columns group0, group1, ... (the driver writes as many as it
    # partitions pixels into).
    groups = 0
    while f"group{groups}" in header:
        groups += 1
    if groups < 2:
        fail(f"pathlab agreement: {path}: expected the columns group0, group1, ... of at least two pixel groups")
    independent = catalog.pixel_independent_samplers()
    for r in rows:
        if r["sampler"] not in independent:
            fail(f"pathlab agreement: {path}: sampler {r['sampler']}: expected one whose pixels are independent "
                 f"({', '.join(independent)}); groups of its pixels are not independent")
    tracing = sorted({r["algorithm"] for r in rows if catalog.light_tracing(r["algorithm"])})
    if config.get("pixel_filter", "box") != "point" and tracing:
        fail(f"pathlab agreement: {manifest_path}: /config/pixel_filter: expected \"point\" with "
             f"{', '.join(tracing)} (light tracing splats into other pixels, so pixel groups would not be "
             "independent)")
    return manifest, config, alpha, tolerance, rows, groups


def collect(rows, groups):
    """{scene: {region: {label: {(trial, group): mean}}}}, the labels' algorithms, and the region means."""
    data, algorithm, means = {}, {}, {}
    for r in rows:
        per = data.setdefault(r["scene"], {}).setdefault(r["region"], {}).setdefault(r["label"], {})
        for g in range(groups):
            per[(r["spp"], r["trial"], g)] = float(r[f"group{g}"])
        algorithm[r["label"]] = r["algorithm"]
        means.setdefault((r["scene"], r["region"], r["label"]), []).append(float(r["mean"]))
    return data, algorithm, means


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
                    tests.append({"scene": scene, "region": region, "a": a, "b": b, "pairs": len(keys),
                                  "mean_a": ma, "mean_b": mb, "diff": mean, "se": se, "t": t, "p": p})
    return tests


def rel(x, scale, other=0.0):
    """x relative to scale (to `other` where scale is 0: a region one label renders black)."""
    scale = scale if scale > 0 else other
    return x / scale if scale > 0 else float("nan")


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


def test_name(tolerance):
    """The test, in words."""
    if tolerance > 0:
        return (f"paired t of a minimum effect (null: |E d| <= {tolerance:g} of the region mean, two-sided p) "
                "over the (trial, pixel group) pairs")
    return "two-sided paired t over the (trial, pixel group) pairs"


def pair_tests(tests, pair):
    return [t for t in tests if {t["a"], t["b"]} == set(pair)]


LISTED = 10  # disagreements listed in a Markdown summary, the largest |t| first


def print_markdown(name, rows, spp, trials, groups, m, alpha, level, tests, per_scene, exclusions, failed, pair,
                   verdict, excluded_count, tolerance, registered):
    """The summary as Markdown tables (for a results README: `pathlab agreement DIR --markdown [--scene S]`);
    the same figures as the text output (with --scene, that scene's rows and disagreements only; the header's
    family and verdict are still the whole run's), and agreement.csv is left as it is."""
    print(f"Experiment {name}: {len({r['label'] for r in rows})} labels, spp {spp}, {len(trials)} trials x "
          f"{groups} pixel groups per test. Test: {test_name(tolerance)}, Sidak "
          f"over {m} tests at family-wise alpha = {alpha} (per-test level {level:.3g}); {excluded_count} tests "
          f"excluded by the experiment. Registration: {registered}. **{verdict}.**")
    print()
    print("| scene | regions | tests | disagree | image-mean difference, standard error: median over pairs "
          "(range), % of the mean | largest \\|t\\| (pair, region) |")
    print("|---|---|---|---|---|---|")
    for scene, sc in per_scene:
        if sc is None:
            print(f"| {scene} | | every test excluded | | | |")
            continue
        ses, w = sc["ses"], sc["worst"]
        print(f"| {scene} | {sc['regions']} | {sc['tests']} | {sc['failed']} | {100 * ses[len(ses) // 2]:.3g} "
              f"({100 * ses[0]:.3g}-{100 * ses[-1]:.3g}) | {abs(w['t']):.2f} ({w['a']} - {w['b']}, {w['region']}) |")
    if exclusions:
        print()
        print("| excluded (scene, algorithms, regions) | tests | beyond the family's level | largest \\|t\\| "
              "(pair, region: (A - B) / B) |")
        print("|---|---|---|---|")
        for i, e in enumerate(exclusions):
            ex = [t for t in tests if t["excluded"] == str(i)]
            regions = ", ".join(e["regions"]) if "regions" in e else "every region"
            if not ex:
                print(f"| {e['scene']}, {' and '.join(e['algorithms'])}, {regions} | 0 | | |")
                continue
            w = max(ex, key=lambda t: abs(t["t"]))
            print(f"| {e['scene']}, {' and '.join(e['algorithms'])}, {regions} | {len(ex)} | "
                  f"{sum(t['fails'] for t in ex)} | {abs(w['t']):.2f} ({w['a']} - {w['b']}, {w['region']}: "
                  f"{100 * rel(w['diff'], w['mean_b'], w['mean_a']):+.3g}%) |")
    if failed:
        print()
        print("| disagrees: scene, region | pair | (A - B) / B | t | p |")
        print("|---|---|---|---|---|")
        worst = sorted(failed, key=lambda t: -abs(t["t"]))
        for t in worst[:LISTED]:
            print(f"| {t['scene']} {t['region']} | {t['a']} - {t['b']} | "
                  f"{100 * rel(t['diff'], t['mean_b'], t['mean_a']):+.3g}% | {t['t']:.2f} | {t['p']:.2g} |")
        if len(worst) > LISTED:
            print(f"| and {len(worst) - LISTED} more (every test is in agreement.csv) | | | | |")
    if pair:
        a, b = pair
        print()
        print(f"| {a} against {b}: scene, region | (A - B) / B | standard error | t | |")
        print("|---|---|---|---|---|")
        for t in pair_tests(tests, pair):
            sign = 1 if t["a"] == a else -1
            print(f"| {t['scene']} {t['region']} | {100 * sign * rel(t['diff'], t['mean_b']):+.4f}% | "
                  f"{100 * rel(t['se'], t['mean_b']):.4f}% | {sign * t['t']:+.2f} | "
                  + ("excluded" if t["excluded"] else "DISAGREE" if t["fails"] else "") + " |")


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
    ap.add_argument("--tolerance", type=float,
                    help="test with this tolerance instead of the experiment's (an exploratory, post hoc analysis)")
    a = ap.parse_args(argv)
    if a.tolerance is not None and not 0.0 <= a.tolerance <= 0.01:
        fail(f"pathlab agreement: --tolerance: expected a number in [0, 0.01], got {a.tolerance:g}")
    if a.scene is not None and not a.markdown:
        fail("pathlab agreement: --scene: expected a scene name, with --markdown")
    return a


def main(argv=None):
    a = parse_args(argv)
    folder, pair, markdown, only_scene = a.dir, a.pair, a.markdown, a.scene
    manifest, config, alpha, tolerance, rows, groups = load(folder)
    confirmatory, registered = registration(manifest, config)
    if a.tolerance is not None and a.tolerance != tolerance:
        tolerance = a.tolerance
        confirmatory, registered = False, f"post hoc: --tolerance {tolerance:g} given instead of the experiment's"
    data, algorithm, means = collect(rows, groups)
    if pair:
        for label in pair:
            if label not in algorithm:
                fail(f"pathlab agreement: --pair: label {label} is not in {folder}/region_means.csv "
                     f"(expected one of {', '.join(sorted(algorithm))})")
    tests = run_tests(data, means, tolerance)
    if not tests:
        fail(f"pathlab agreement: {folder}/region_means.csv: expected at least two labels per scene")
    exclusions = config.get("agreement", {}).get("exclude", [])
    for t in tests:
        t["excluded"] = ""
        for i, e in enumerate(exclusions):
            if (t["scene"] == e["scene"] and (algorithm[t["a"]] in e["algorithms"] or algorithm[t["b"]] in e["algorithms"])
                    and ("regions" not in e or t["region"] in e["regions"])):
                t["excluded"] = str(i)
                break
    family = [t for t in tests if not t["excluded"]]
    m = len(family)
    if m == 0:
        fail(f"pathlab agreement: {folder}/manifest.json: /config/agreement/exclude: leaves no test")
    level = -math.expm1(math.log1p(-alpha) / m)  # Sidak: 1 - (1 - alpha)^(1/m)
    for t in tests:
        t["fails"] = t["p"] < level

    trials = sorted({r["trial"] for r in rows})
    spp = sorted({int(float(r["spp"])) for r in rows})
    failed = [t for t in family if t["fails"]]
    name = manifest.get("experiment", os.path.basename(os.path.normpath(folder)))
    summary = (f"{len(failed)} of {m} tests disagree" if failed else
               "every pair of labels agrees in every region"
               + (f" (the {len(tests) - m} excluded tests aside)" if len(tests) > m else ""))
    if confirmatory is False:
        summary += " (post hoc: see the registration)"
    per_scene = []
    for scene in data:
        st = [t for t in family if t["scene"] == scene]
        if not st:
            per_scene.append((scene, None))
            continue
        image = [t for t in st if t["region"] == "image"]
        ref = image[0]["mean_a"] if image else 0.0
        ses = sorted(rel(t["se"], ref) for t in image) or [float("nan")]
        worst = max(st, key=lambda t: abs(t["t"]))
        per_scene.append((scene, {"regions": len(data[scene]), "tests": len(st),
                                  "failed": sum(t["fails"] for t in st), "ses": ses, "worst": worst}))
    if markdown:
        excluded_count = len(tests) - m
        if only_scene is not None:
            if only_scene not in data:
                fail(f"pathlab agreement: --scene: {only_scene} is not in {folder}/region_means.csv "
                     f"(expected one of {', '.join(data)})")
            per_scene = [(sc, v) for sc, v in per_scene if sc == only_scene]
            tests = [t for t in tests if t["scene"] == only_scene]
            exclusions = [e for e in exclusions if e["scene"] == only_scene]
        listed = [t for t in failed if only_scene is None or t["scene"] == only_scene]
        print_markdown(name, rows, spp, trials, groups, m, alpha, level, tests, per_scene, exclusions, listed, pair,
                       ("FAILED: " if failed else "PASSED: ") + summary, excluded_count, tolerance, registered)
        return 1 if failed else 0
    print(f"agreement of experiment {name}: {len({r['label'] for r in rows})} labels, spp {spp}, {len(trials)} "
          f"trials x {groups} pixel groups per test")
    print(f"test: {test_name(tolerance)}; Sidak over {m} tests at family-wise "
          f"alpha = {alpha} (per-test level {level:.3g}); {len(tests) - m} tests excluded by the experiment")
    print(f"registration: {registered}")
    for scene, sc in per_scene:
        if sc is None:
            print(f"  {scene}: every test excluded")
            continue
        ses, worst = sc["ses"], sc["worst"]
        print(f"  {scene}: {sc['regions']} regions, {sc['tests']} tests, {sc['failed']} disagree; image-mean "
              f"difference standard error {100 * ses[len(ses) // 2]:.3g}% of the mean (median over pairs; "
              f"{100 * ses[0]:.3g}%-{100 * ses[-1]:.3g}%); largest |t| {abs(worst['t']):.2f} "
              f"({worst['a']} - {worst['b']}, {worst['region']}, p = {worst['p']:.2g})")
    for i, e in enumerate(exclusions):
        ex = [t for t in tests if t["excluded"] == str(i)]
        regions = ", ".join(e["regions"]) if "regions" in e else "every region"
        print(f"EXCLUDED: {e['scene']}, {' and '.join(e['algorithms'])} against every label, {regions}: "
              f"{e['reason']}")
        if ex:
            worst = max(ex, key=lambda t: abs(t["t"]))
            print(f"  {len(ex)} tests, {sum(t['fails'] for t in ex)} beyond the family's level; largest |t| "
                  f"{abs(worst['t']):.2f} ({worst['a']} - {worst['b']}, {worst['region']}: "
                  f"{100 * rel(worst['diff'], worst['mean_b'], worst['mean_a']):+.3g}%)")
    if failed:
        print(f"DISAGREE ({len(failed)} tests; relative difference = (A - B) / B):")
        for t in sorted(failed, key=lambda t: -abs(t["t"])):
            print(f"  {t['scene']} {t['region']}: {t['a']} - {t['b']} = {100 * rel(t['diff'], t['mean_b'], t['mean_a']):+.3g}% "
                  f"(t = {t['t']:.2f}, p = {t['p']:.2g})")
    if pair:
        a, b = pair
        print(f"{a} against {b}, every region (relative difference (A - B) / B, its standard error, t):")
        for t in pair_tests(tests, pair):
            sign = 1 if t["a"] == a else -1
            print(f"  {t['scene']} {t['region']}: {100 * sign * rel(t['diff'], t['mean_b']):+.4f}% "
                  f"+- {100 * rel(t['se'], t['mean_b']):.4f}%, t = {sign * t['t']:+.2f}"
                  + ("  excluded" if t["excluded"] else "  DISAGREE" if t["fails"] else ""))
    with open(os.path.join(folder, "agreement.csv"), "w", newline="") as f:
        cols = ["scene", "region", "a", "b", "pairs", "mean_a", "mean_b", "diff", "se", "t", "p", "fails", "excluded"]
        w = csv.DictWriter(f, fieldnames=cols)
        w.writeheader()
        for t in tests:
            w.writerow({k: (f"{t[k]:.10g}" if isinstance(t[k], float) else t[k]) for k in cols})
    print(f"{'FAILED' if failed else 'PASSED'}: {summary} at family-wise alpha = {alpha}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
