"""The two formatters of an Agreement (analysis/agreement.py): text for agreement.txt, Markdown for a results
README. Both print the same figures, from the one model."""
from .stats import t_quantile


def rel(x, scale, other=0.0):
    """x relative to scale (to `other` where scale is 0: a region one label renders black)."""
    scale = scale if scale > 0 else other
    return x / scale if scale > 0 else float("nan")


def test_name(tolerance):
    """The test, in words."""
    if tolerance > 0:
        return (f"paired t of a minimum effect (null: |E d| <= {tolerance:g} of the region mean, two-sided p) "
                "over the (trial, pixel group) pairs")
    return "two-sided paired t over the (trial, pixel group) pairs"


def pair_tests(tests, pair):
    return [t for t in tests if {t.a, t.b} == set(pair)]


LISTED = 10  # disagreements listed in a Markdown summary, the largest |t| first


def print_markdown(s, pair):
    """The summary as Markdown tables (for a results README: `pathlab agreement DIR --markdown [--scene S]`);
    the same figures as the text output (with --scene, that scene's rows and disagreements only; the header's
    family and verdict are still the whole run's), and agreement.csv is left as it is."""
    print(f"Experiment {s.name}: {s.labels} labels, spp {s.spp}, {s.trials} trials x {s.groups} pixel groups per"
          f" test. Test: {test_name(s.tolerance)}, Sidak over {s.m} tests at family-wise alpha = {s.alpha} (per-test"
          f" level {s.level:.3g}); {s.excluded_count} tests excluded by the experiment. Registration: {s.registered}."
          f" **{s.verdict}.**")
    print()
    print("| scene | regions | tests | disagree | image-mean difference, standard error: median over pairs "
          "(range), % of the mean | largest \\|t\\| (pair, region) |")
    print("|---|---|---|---|---|---|")
    for scene, sc in s.scenes:
        if sc is None:
            print(f"| {scene} | | every test excluded | | | |")
            continue
        ses, w = sc.ses, sc.worst
        print(f"| {scene} | {sc.regions} | {sc.tests} | {sc.failed} | {100 * ses[len(ses) // 2]:.3g} "
              f"({100 * ses[0]:.3g}-{100 * ses[-1]:.3g}) | {abs(w.t):.2f} ({w.a} - {w.b}, {w.region}) |")
    if s.exclusions:
        print_markdown_exclusions(s)
    if s.failed:
        print()
        print("| disagrees: scene, region | pair | (A - B) / B | t | p |")
        print("|---|---|---|---|---|")
        worst = sorted(s.failed, key=lambda t: -abs(t.t))
        for t in worst[:LISTED]:
            print(f"| {t.scene} {t.region} | {t.a} - {t.b} | {100 * t.relative_diff():+.3g}% | {t.t:.2f} |"
                  f" {t.p:.2g} |")
        if len(worst) > LISTED:
            print(f"| and {len(worst) - LISTED} more (every test is in agreement.csv) | | | | |")
    if pair:
        a, b = pair
        print()
        print(f"| {a} against {b}: scene, region | (A - B) / B | standard error | t | |")
        print("|---|---|---|---|---|")
        for t in pair_tests(s.tests, pair):
            sign = 1 if t.a == a else -1
            print(f"| {t.scene} {t.region} | {100 * sign * rel(t.diff, t.mean_b):+.4f}% | "
                  f"{100 * rel(t.se, t.mean_b):.4f}% | {sign * t.t:+.2f} | "
                  + ("excluded" if t.excluded is not None else "DISAGREE" if t.fails else "") + " |")


def print_markdown_exclusions(s):
    print()
    print("| excluded (scene, algorithms, regions) | tests | beyond the family's level | largest \\|t\\| "
          "(pair, region: (A - B) / B) |")
    print("|---|---|---|---|")
    for e in s.exclusions:
        ex = s.excluded_by(e)
        regions = ", ".join(e["regions"]) if "regions" in e else "every region"
        if not ex:
            print(f"| {e['scene']}, {' and '.join(e['algorithms'])}, {regions} | 0 | | |")
            continue
        w = max(ex, key=lambda t: abs(t.t))
        print(f"| {e['scene']}, {' and '.join(e['algorithms'])}, {regions} | {len(ex)} | "
              f"{sum(t.fails for t in ex)} | {abs(w.t):.2f} ({w.a} - {w.b}, {w.region}: "
              f"{100 * w.relative_diff():+.3g}%) |")


def print_text(s, pair):
    """The summary as text (agreement.txt)."""
    print(f"agreement of experiment {s.name}: {s.labels} labels, spp {s.spp}, {s.trials} trials x {s.groups} pixel"
          " groups per test")
    print(f"test: {test_name(s.tolerance)}; Sidak over {s.m} tests at family-wise "
          f"alpha = {s.alpha} (per-test level {s.level:.3g}); {s.excluded_count} tests excluded by the experiment")
    print(f"registration: {s.registered}")
    for scene, sc in s.scenes:
        if sc is None:
            print(f"  {scene}: every test excluded")
            continue
        ses, worst = sc.ses, sc.worst
        print(f"  {scene}: {sc.regions} regions, {sc.tests} tests, {sc.failed} disagree; image-mean "
              f"difference standard error {100 * ses[len(ses) // 2]:.3g}% of the mean (median over pairs; "
              f"{100 * ses[0]:.3g}%-{100 * ses[-1]:.3g}%); largest |t| {abs(worst.t):.2f} "
              f"({worst.a} - {worst.b}, {worst.region}, p = {worst.p:.2g})")
    for e in s.exclusions:
        ex = s.excluded_by(e)
        regions = ", ".join(e["regions"]) if "regions" in e else "every region"
        print(f"EXCLUDED: {e['scene']}, {' and '.join(e['algorithms'])} against every label, {regions}: "
              f"{e['reason']}")
        if ex:
            worst = max(ex, key=lambda t: abs(t.t))
            print(f"  {len(ex)} tests, {sum(t.fails for t in ex)} beyond the family's level; largest |t| "
                  f"{abs(worst.t):.2f} ({worst.a} - {worst.b}, {worst.region}: {100 * worst.relative_diff():+.3g}%)")
    if s.failed:
        print(f"DISAGREE ({len(s.failed)} tests; relative difference = (A - B) / B):")
        for t in sorted(s.failed, key=lambda t: -abs(t.t)):
            print(f"  {t.scene} {t.region}: {t.a} - {t.b} = {100 * t.relative_diff():+.3g}% "
                  f"(t = {t.t:.2f}, p = {t.p:.2g})")
    if pair:
        a, b = pair
        print(f"{a} against {b}, every region (relative difference (A - B) / B, its standard error, t):")
        for t in pair_tests(s.tests, pair):
            sign = 1 if t.a == a else -1
            print(f"  {t.scene} {t.region}: {100 * sign * rel(t.diff, t.mean_b):+.4f}% "
                  f"+- {100 * rel(t.se, t.mean_b):.4f}%, t = {sign * t.t:+.2f}"
                  + ("  excluded" if t.excluded is not None else "  DISAGREE" if t.fails else ""))


def other_label(t, base):
    """The label of test t that is not `base`."""
    return t.b if t.a == base else t.a


def bias_cell(t, base, q):
    """A label's bias against `base` in one test's region, as (A - base) / base in %, with the interval of
    +/- q standard errors: "-3.38 [-3.61, -3.15]"."""
    flipped = t.a == base  # then diff = base - A
    d = rel(-t.diff if flipped else t.diff, t.mean_a if flipped else t.mean_b)
    half = rel(q * t.se, t.mean_a if flipped else t.mean_b)
    return f"{100 * d:+.3g} [{100 * (d - half):+.3g}, {100 * (d + half):+.3g}]"


def print_bias_markdown(s, base, labels):
    """`--markdown --bias-against B`: per scene, a table of every other label's bias against B, (A - B) / B in
    % of B's mean, in the image and in every region, each with its simultaneous interval at the family's
    per-test level (Sidak; Student's t with the pairs' degrees of freedom), so that an interval of a test in the
    family excludes 0 exactly when that test disagrees; an excluded test's interval is at the same level."""
    print(f"Bias against {base}, (A - {base}) / {base} in % of {base}'s region mean, each with its simultaneous"
          f" interval at the per-test level {s.level:.3g} (Sidak over the family of {s.m} tests, family-wise"
          f" alpha = {s.alpha}); an interval excludes 0 where a test of the family disagrees, and a label an"
          " exclusion names is marked by its exclusion's number. Pairs: (trial, pixel group).")
    for scene, _ in s.scenes:
        tests = [t for t in s.tests if t.scene == scene and base in (t.a, t.b)]
        others = [l for l in labels if l != base and any(l in (t.a, t.b) for t in tests)]
        regions = sorted({t.region for t in tests}, key=lambda r: (r != "image", r))
        cell = {(t.region, other_label(t, base)): t for t in tests}
        marks = {other_label(t, base): t.excluded for t in tests if t.excluded is not None}
        print()
        print(f"| {scene}: region | " + " | ".join(
            l + (f" (excl. {marks[l]})" if l in marks else "") for l in others) + " |")
        print("|---|" + "---|" * len(others))
        for region in regions:
            row = []
            for l in others:
                t = cell.get((region, l))
                # No test: the two labels' group means were equal in every pair (the same samples; every
                # label of a scene has the same regions).
                row.append(bias_cell(t, base, t_quantile(s.level / 2, t.pairs - 1)) if t else "0 (identical)")
            print(f"| {region} | " + " | ".join(row) + " |")
