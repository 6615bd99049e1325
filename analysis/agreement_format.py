"""The two formatters of an Agreement (analysis/agreement.py): text for agreement.txt, Markdown for a results
README. Both print the same figures, from the one model."""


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
