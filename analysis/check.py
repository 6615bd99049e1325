#!/usr/bin/python3
"""pathlab check DIR: the regression check, as paired statistical tests of what each scene is for.

The pairs and their errors are analysis/pairs.py's, the tests of each kind of expectation
analysis/expectations.py's, a test and its verdict analysis/verdict.py's; this module judges them.
Confirmatory or post hoc. The driver writes OUT/preregistration.json once, before the folder's first run:
the expectations then in force and the check's settings. An expectation found there, unchanged (its "comment"
aside), is confirmatory; one added or changed since is post hoc (as is every one when alpha, margin or min_spp
changed, or the folder predates pre-registration). Each family is Holm-corrected on its own, and only the
confirmatory decide the exit status unless --include-post-hoc is given.
An expectation holds when its H0 is rejected by Holm's step-down procedure over its family at family-wise
level alpha ("check": {"alpha"}, default 0.01); an uninformative test (expectations.py) does not hold.

Findings are printed, never failed on: the other MIS-against-plain comparisons (ratio, interval and a
two-sided p), and N x MSE against spp for each algorithm with its drift (slope of log(N MSE) on log N, 95%
interval, from the reference-noise-corrected MSE; an unbiased algorithm with independent samples is flat).
"""
import collections
import contextlib
import io
import math
import sys

from .catalog import Catalog
from .expectations import TooFewPoints, expectation_tests, group_tests, mark_duplicates, substance
from .pairs import Runs, unresolved_note
from .results import ArgumentParser, fail, open_results
from .stats import EXACT_WILCOXON_MAX, bootstrap_ratio, holm, slope_fit, t_quantile, wilcoxon_two_sided
from .verdict import markdown_table, text_lines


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
            status, tests, summary = report(a.dir, a.include_post_hoc)
    except TooFewPoints as e:
        fail(f"pathlab check: {a.dir}: {e}")
    if a.markdown:
        print(markdown_table(tests, summary))
    else:
        sys.stdout.write(out.getvalue())
    return status


def settings_in_force(res, config):
    """(settings {alpha, margin, min_spp}, the expectations, the defaults {margin, slope_margin}) in force: the
    manifest's (the C++ fills in the defaults); a manifest from before it recorded them, the config's over the
    built renderer's defaults (said on the report)."""
    where = f"pathlab check: {res.folder}/manifest.json"
    fallback = None
    if not res.manifest.get("check_settings") or not res.manifest.get("expectations"):
        try:
            fallback = Catalog(res.manifest).check_defaults()
        except (ValueError, KeyError, TypeError, AttributeError) as e:
            fail(f"{where}: /check_settings: expected it, or the renderer's defaults: {e}")
    settings = res.manifest.get("check_settings") or {**fallback, **config}
    # A time-to-error experiment has no defaults: its errors all meet their targets (check_config.cpp).
    expectations = (res.manifest.get("expectations") or config.get("expectations")
                    or ({} if res.time_to_error else fallback["expectations"]))
    # A slope expectation given as its expected slope without a margin takes the renderer's default margin.
    slope_margin = None
    if any("expected" in e and "margin" not in e for es in expectations.values() for e in es):
        try:
            slope_margin = float(Catalog(res.manifest).check_default("slope_margin"))
        except (ValueError, KeyError, TypeError, AttributeError) as e:
            fail(f"{where}: /catalog/check_defaults/slope_margin: expected it, or the renderer's: {e}")
    return settings, expectations, {"margin": float(settings["margin"]), "slope_margin": slope_margin}


def print_header(res, config, settings, runs, alpha):
    """The report's opening lines: the tests, the errors, the registration. Returns the registered
    expectations ([(scene key, expectation)]; [] when every one is post hoc)."""
    registered_settings, registered = registration(res)
    print(f"pathlab check: experiment {res.name}, revision {res.revision}")
    if not res.manifest.get("expectations") and not config.get("expectations"):
        print("  the manifest records no expectations: the built renderer's defaults (pathlab catalog) are tested")
    unit = ("(time budget, trial)" if res.equal_time else "(target, trial)" if res.time_to_error
            else f"(spp >= {runs.min_spp}, trial)")
    ratios = "the log ratios of the time to the target" if res.time_to_error else "the log MSE ratios"
    print(f"  beats: one-sided Wilcoxon signed-rank test of {ratios} over {unit} pairs (exact up to"
          f" {EXACT_WILCOXON_MAX} pairs, else its normal approximation); not_worse: the same test of the log ratios"
          " shifted by the margin; slope: two one-sided t-tests of the least-squares slope against the band;"
          " unbiased: a chi-square of the trials' standardized mean errors. Intervals of ratios: BCa bootstrap 95%"
          " intervals of the geometric mean ratio over the pairs. Holm-corrected at"
          f" family-wise alpha = {alpha} within each family (confirmatory; post hoc)")
    if res.time_to_error:
        print("  a run stops at its target relMSE against the reference (raw: the reference's own noise is not"
              " subtracted); what the tests compare is the wall time it took")
    else:
        print("  errors are each run's MSE less the reference's own noise (mse_corrected; references use the"
              " independent sampler), raw where a comparison says so")
    history = history_line(res)
    if history:
        print(history)
    if registered_settings is None:
        print(f"  no pre-registration ({registered}): every expectation is post hoc")
        return []
    changed = [k for k in ("alpha", "margin", "min_spp") if float(registered_settings.get(k, 0)) !=
               float(settings.get(k, 0))]
    print("  confirmatory: the expectations registered before the runs (preregistration.json); post hoc: added"
          " or changed after them" + (f"; the check's {', '.join(changed)} changed after the runs, so every"
                                      " expectation is post hoc" if changed else ""))
    return [] if changed else registered


def judge(runs, tests, registered, alpha):
    """Gives each Test its family, verdict and adjusted p. Returns (the tests and after them the groups' Tests,
    {family: its Tests})."""
    for t in tests:
        if registered and (t.key, substance(t.expectation)) in registered:
            t.status = "confirmatory"
    mark_duplicates(runs, tests)
    families = {"confirmatory": [t for t in tests if t.status == "confirmatory"],
                "post hoc": [t for t in tests if t.status == "post hoc"]}
    for family in families.values():
        # Claims hold when Holm rejects their H0; an "unbiased" expectation is a null hypothesis itself and holds
        # unless rejected, at alpha / m over the family's m such tests (Bonferroni: the family's chance of
        # failing a true one stays below alpha).
        claims = [t for t in family if t.kind != "unbiased"]
        nulls = [t for t in family if t.kind == "unbiased"]
        rejected, adjusted = holm([t.p for t in claims], alpha)
        for t, ok, padj in zip(claims, rejected, adjusted):
            t.verdict = "uninformative" if t.uninformative or (ok and t.wide) else "holds" if ok else "FAILED"
            t.p_adjusted = padj
        for t in nulls:
            t.p_adjusted = min(1.0, t.p * len(nulls))
            t.verdict = "holds" if t.p_adjusted >= alpha else "FAILED"
    # A duplicate keeps its own figures and counts once, as the test it repeats (kept in its family's Holm
    # correction, which only makes the others more conservative).
    for t in tests:
        if t.duplicate_of is not None:
            t.verdict = "duplicate"
            t.notes.append(f"duplicate: the same test on the same estimates as \"{t.duplicate_of.what}\""
                           f" [{t.duplicate_of.status}]; it counts once, as that one")
    groups = group_tests(tests)
    for g in groups:
        families[g.status].append(g)
    return tests + groups, families


def print_findings(res, runs, scenes, expectations):
    """What the report prints after the verdicts: the references' second seeds, the findings, the drift."""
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
        print("\nN x MSE against spp (an unbiased algorithm with independent samples is flat; drift = slope of log(N MSE)"
              " on log N with its 95% interval):")
        print("\n".join(drift_diagnostics(res, runs, scenes)))


def conclude(tests, families, alpha, include_post_hoc):
    """The closing lines: what did not hold, the summary line. Returns (exit status, the summary line)."""
    for t in tests:
        if t.verdict != "holds" and t.group is None:
            print(f"{t.verdict.upper()} [{t.status}]: {t.what}")
    # Only informative tests, each once, decide: an uninformative test could not have failed, and a duplicate
    # is counted as the test it repeats.
    deciding = [t for t in (tests if include_post_hoc else families["confirmatory"])
                if t.verdict in ("holds", "FAILED") and t.group is None]
    parts = []
    for name, family in families.items():
        counts = collections.Counter(t.verdict for t in family)
        held, un, dup = counts["holds"], counts["uninformative"], counts["duplicate"]
        failed = len(family) - held - un - dup
        parts.append(f"{name}: {held} of {len(family)} hold" + (f", {un} uninformative" if un else "")
                     + (f", {dup} duplicates" if dup else "") + (f", {failed} not shown" if failed else ""))
    summary = (f"pathlab check: {'; '.join(parts)} (Holm, family-wise alpha = {alpha}; "
               + ("every expectation decides the exit status)" if include_post_hoc
                  else "the confirmatory decide the exit status; --include-post-hoc for all)"))
    print(summary)
    if not deciding:
        print("pathlab check: no informative confirmatory expectation: nothing informative was fixed before these"
              " runs (--include-post-hoc judges the post hoc ones)")
        return 1, summary
    return (0 if all(t.holds for t in deciding) else 1), summary


def report(folder, include_post_hoc=False):
    """The check's whole report on stdout; returns (exit status, the judged Tests, the summary line)."""
    res = open_results(folder, "check")
    config = res.manifest.get("config", {}).get("check", {})
    settings, expectations, defaults = settings_in_force(res, config)
    alpha = float(settings["alpha"])
    runs = Runs(res, int(settings["min_spp"]))
    scenes = res.scenes()
    registered = print_header(res, config, settings, runs, alpha)
    tests = expectation_tests(runs, expectations, scenes, defaults, alpha, configured=bool(config.get("expectations")))
    tests, families = judge(runs, tests, registered, alpha)
    print()
    for t in tests:
        print("\n".join(text_lines(t)))
    print_findings(res, runs, scenes, expectations)
    print()
    if not tests:
        print("pathlab check: no expectation applies to this experiment's scenes and algorithms")
        return 1, [], "pathlab check: no expectation applies"
    status, summary = conclude(tests, families, alpha, include_post_hoc)
    return status, tests, summary


if __name__ == "__main__":
    sys.exit(main())
