"""Tests of analysis/: the check fails where MIS is worse and passes where it is better (synthetic CSVs),
and plot regenerates its files from the CSVs alone."""
import csv
import json
import math
import os
import subprocess
import sys
import tempfile
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
ANALYSIS = os.path.join(HERE, "..", "..", "analysis")
PY = "/usr/bin/python3"

SUMMARY_COLS = ["scene", "algorithm", "label", "mode", "budget_s", "point_spp", "trials"] + [
    f"{m}_{s}" for m in ("mse", "rmse", "relmse", "mae", "bias", "mse_corrected", "spp", "wall_s", "rays_pp",
                         "efficiency_time", "efficiency_rays") for s in ("mean", "ci95")]
COST_COLS = ["scene", "algorithm", "label", "runs", "samples", "camera_rays_per_sample", "shadow_rays_per_sample",
             "indirect_rays_per_sample", "rays_per_sample", "rays_per_bounce", "mean_path_length", "mrays_per_s",
             "msamples_per_s"]
RAYS_PER_SAMPLE = {"v0.5": 3.0, "v0.75": 3.0, "v1.0": 4.5, "v1.0m": 6.5, "v1.1": 4.5}


def write_experiment(folder, rmse_at_1spp):
    """A synthetic experiment: RMSE = c / sqrt(spp) per algorithm, CI 2% of the mean."""
    with open(os.path.join(folder, "summary.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, SUMMARY_COLS)
        w.writeheader()
        for scene in ("cornell-box", "veach-mis"):
            for alg, c in rmse_at_1spp.items():
                for spp in (1, 2, 4, 8, 16, 32, 64):
                    rmse = c / math.sqrt(spp)
                    row = {k: 0 for k in SUMMARY_COLS}
                    rays = RAYS_PER_SAMPLE[alg] * spp
                    row.update(scene=scene, algorithm=alg, label=alg, mode="equal-spp", point_spp=spp, trials=8,
                               rmse_mean=rmse, rmse_ci95=0.02 * rmse, mse_mean=rmse * rmse, spp_mean=spp,
                               rays_pp_mean=rays, wall_s_mean=1e-3 * rays, efficiency_time_mean=1.0 / (rmse * rmse * 1e-3 * rays),
                               efficiency_rays_mean=1.0 / (rmse * rmse * rays))
                    w.writerow(row)
    with open(os.path.join(folder, "costs.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, COST_COLS)
        w.writeheader()
        for alg in rmse_at_1spp:
            row = {k: 1 for k in COST_COLS}
            row.update(scene="cornell-box", algorithm=alg, label=alg)
            w.writerow(row)
    with open(os.path.join(folder, "runs.csv"), "w") as f:
        f.write("experiment\n")


def run(script, folder, *args):
    # The synthetic folders have no pre-registration: every expectation is post hoc, and these tests judge
    # the statistics, so the check is asked to let them decide.
    extra = ["--include-post-hoc"] if script == "check.py" else []
    return subprocess.run([PY, os.path.join(ANALYSIS, script), folder, *args] + extra, capture_output=True,
                          text=True)


RUN_COLS = ["experiment", "scene", "algorithm", "label", "sampler", "mode", "spp", "trial", "mse", "mse_corrected", "rays_pp"]
# MSE at 1 spp per scene and algorithm: on the box light sampling and MIS within 3% of each other, BRDF
# sampling far behind; on Veach's plates MIS far ahead of both plain strategies.
MSE_AT_1SPP = {"cornell-box": {"v0.5": 0.5, "v0.75": 0.5, "v1.0": 0.0075, "v1.0m": 0.0077, "v1.1": 0.0078},
               "veach-mis": {"v0.5": 9e3, "v0.75": 40.0, "v1.0": 30.0, "v1.0m": 5.5, "v1.1": 5.5}}


def write_runs(folder, trials=3, spps=(1, 2, 4, 8, 16, 32, 64, 128, 256), scale=None, slope=None, seed=7, sigma=0.02,
               reference_noise=None):
    """Synthetic runs at the demo's budget: MSE = c / spp with lognormal trial noise (sd `sigma` of log MSE,
    like paired runs under common random numbers); `scale` multiplies some algorithms' MSE, `slope` sets one
    algorithm's RMSE slope on the box ({algorithm: slope}); `reference_noise` ({scene: v}) adds a reference's
    noise v to the raw MSE (mse_corrected stays the run's own error)."""
    import random
    rng = random.Random(seed)
    scale, slope = scale or {}, slope or {}
    summary = []
    with open(os.path.join(folder, "runs.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, RUN_COLS)
        w.writeheader()
        for scene, consts in MSE_AT_1SPP.items():
            for alg, c in consts.items():
                for spp in spps:
                    k = slope.get(alg) if scene == "cornell-box" else None
                    mse = c * scale.get(alg, 1.0) * (spp ** (2 * k) if k is not None else 1.0 / spp)
                    for t in range(trials):
                        m = mse * math.exp(rng.gauss(0.0, sigma))
                        v = (reference_noise or {}).get(scene, 0.0)
                        w.writerow({"experiment": "synthetic", "scene": scene, "algorithm": alg, "label": alg,
                                    "sampler": "independent", "mode": "equal-spp", "spp": spp, "trial": t,
                                    "mse": m + v, "mse_corrected": m, "rays_pp": RAYS_PER_SAMPLE[alg] * spp})
                    summary.append((scene, alg, spp, mse))
    with open(os.path.join(folder, "summary.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, SUMMARY_COLS)
        w.writeheader()
        for scene, alg, spp, mse in summary:
            row = {k: 0 for k in SUMMARY_COLS}
            row.update(scene=scene, algorithm=alg, label=alg, mode="equal-spp", point_spp=spp, trials=trials,
                       rmse_mean=math.sqrt(mse), mse_mean=mse, spp_mean=spp, rays_pp_mean=RAYS_PER_SAMPLE[alg] * spp)
            w.writerow(row)
    with open(os.path.join(folder, "costs.csv"), "w") as f:
        f.write(",".join(COST_COLS) + "\n")


class CheckTest(unittest.TestCase):
    """The check's size and power at the demo's budget (3 trials, spp 1 to 256)."""

    def test_passes_where_mis_is_better(self):
        for seed in range(5):
            with tempfile.TemporaryDirectory() as d:
                write_runs(d, seed=seed)
                r = run("check.py", d)
                self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
                self.assertIn("hold (Holm, family-wise alpha = 0.01; every expectation decides the exit status)", r.stdout)
                self.assertNotIn("not shown", r.stdout)

    def test_rejects_mis_made_20_percent_worse(self):
        with tempfile.TemporaryDirectory() as d:
            write_runs(d, scale={"v1.1": 1.2, "v1.0m": 1.2})
            r = run("check.py", d)
            self.assertEqual(r.returncode, 1, r.stdout)
            self.assertIn("FAILED [post hoc]: cornell-box: v1.1 is not worse than v1.0 by more than 10% in MSE", r.stdout)

    def test_markdown_is_the_verdicts_as_one_table_with_the_same_exit_status(self):
        with tempfile.TemporaryDirectory() as d:
            write_runs(d, scale={"v1.1": 1.2, "v1.0m": 1.2})
            text = run("check.py", d)
            r = run("check.py", d, "--markdown")
            self.assertEqual(r.returncode, text.returncode)
            lines = r.stdout.splitlines()
            self.assertEqual(lines[0], "| verdict | family | expectation | effect | p | adjusted p |")
            self.assertIn("| FAILED | post hoc | cornell-box: v1.1 is not worse than v1.0 by more than 10% in MSE |",
                          r.stdout)
            self.assertEqual(lines[-1], [x for x in text.stdout.splitlines() if x.startswith("pathlab check: ")][-1])

    def test_rejects_slopes_off_by_0_15(self):
        for wrong in (-0.35, -0.65):
            with tempfile.TemporaryDirectory() as d:
                write_runs(d, slope={"v1.0": wrong})
                r = run("check.py", d)
                self.assertEqual(r.returncode, 1, r.stdout)
                self.assertIn("FAILED [post hoc]: cornell-box: v1.0 RMSE slope in [-0.6, -0.4]", r.stdout)

    def test_slope_as_expected_and_margin_and_a_band_the_design_cannot_resolve(self):
        # "expected" -0.5 with "margin" 0.1 is the band [-0.6, -0.4]; a margin of 0.001 is narrower than what
        # 27 runs resolve, and the check says so (and the test is not shown).
        for margin, rc, said in ((0.1, 0, False), (0.001, 1, True)):
            with tempfile.TemporaryDirectory() as d:
                write_runs(d)
                with open(os.path.join(d, "manifest.json"), "w") as f:
                    json.dump({"complete": True, "config": {"check": {"expectations": {"cornell-box": [
                        {"test": "slope", "algorithms": ["v1.1"], "expected": -0.5, "margin": margin}]}}}}, f)
                r = run("check.py", d)
                self.assertEqual(r.returncode, rc, r.stdout + r.stderr)
                self.assertIn(f"cornell-box: v1.1 RMSE slope in -0.5 +/- {margin:g}", r.stdout)
                self.assertEqual("the design cannot resolve this band" in r.stdout, said, r.stdout)

    def test_rejects_mis_that_does_not_beat_plain_on_veach(self):
        with tempfile.TemporaryDirectory() as d:
            write_runs(d, scale={"v1.0m": 40.0 / 5.5})  # v1.0m as good as BRDF sampling, not better
            r = run("check.py", d)
            self.assertEqual(r.returncode, 1, r.stdout)
            self.assertIn("FAILED [post hoc]: veach-mis: v1.0m beats v0.75 in MSE", r.stdout)

    def test_factor_is_a_threshold_on_the_rmse_ratio(self):
        # v1.0m's MSE is 5.5 / 40 of v0.75's on veach-mis: an RMSE factor of 2.7, so 2x holds and 3x does not.
        for factor, rc in ((2.0, 0), (3.0, 1)):
            with tempfile.TemporaryDirectory() as d:
                write_runs(d)
                with open(os.path.join(d, "manifest.json"), "w") as f:
                    json.dump({"complete": True, "config": {"check": {"expectations": {"veach-mis": [
                        {"test": "beats", "a": "v1.0m", "b": "v0.75", "factor": factor}]}}}}, f)
                r = run("check.py", d)
                self.assertEqual(r.returncode, rc, r.stdout + r.stderr)
                self.assertIn(f"veach-mis: v1.0m beats v0.75 in MSE by {factor:g}x in RMSE", r.stdout)
                self.assertIn("RMSE factor 2.7", r.stdout)

    def test_errors_are_corrected_for_the_reference_noise(self):
        # On veach-mis v1.0m's own MSE is 5.5 / 40 of v0.75's at every spp (RMSE factor 2.7). A reference
        # whose noise equals v0.75's MSE at 16 spp pulls the raw MSE ratio to 0.57 at 16 spp and to 0.94 at
        # 256 (so that raw errors would not show 2x); the corrected errors keep 2.7 at every spp, and 2x holds.
        # With some corrected errors negative (below the reference's resolution) the check uses the raw
        # errors of every pair and says so.
        expectations = {"veach-mis": [{"test": "beats", "a": "v1.0m", "b": "v0.75", "factor": 2.0}]}
        with tempfile.TemporaryDirectory() as d:
            write_runs(d, reference_noise={"veach-mis": 40.0 / 16})
            with open(os.path.join(d, "manifest.json"), "w") as f:
                json.dump({"complete": True, "config": {"check": {"expectations": expectations}}}, f)
            r = run("check.py", d)
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
            self.assertIn("RMSE factor 2.7", r.stdout)
            self.assertNotIn("too noisy", r.stdout)
        with tempfile.TemporaryDirectory() as d:
            write_runs(d)
            with open(os.path.join(d, "runs.csv")) as f:
                rows = list(csv.DictReader(f))
            for row in rows:  # v1.0m's 256-spp runs below the reference's resolution
                if row["scene"] == "veach-mis" and row["algorithm"] == "v1.0m" and row["spp"] == "256":
                    row["mse_corrected"] = "-1e-6"
            with open(os.path.join(d, "runs.csv"), "w", newline="") as f:
                w = csv.DictWriter(f, RUN_COLS)
                w.writeheader()
                w.writerows(rows)
            with open(os.path.join(d, "manifest.json"), "w") as f:
                json.dump({"complete": True, "config": {"check": {"expectations": expectations}}}, f)
            r = run("check.py", d)
            self.assertIn("the reference is too noisy for this comparison: its noise is up to 1x the raw MSE of 3 runs,"
                          " so raw errors are compared", r.stdout)
            self.assertIn("21 pairs", r.stdout)  # none dropped: 7 spp (4 to 256) x 3 trials

    def test_drift_is_flat_for_unbiased_runs_and_fitted_below_the_reference_resolution(self):
        # MSE = c / N for every algorithm: N x MSE is flat, within its interval. With one of v1.0m's corrected
        # errors at 256 spp not positive, its fit stops at 128 spp (and says so); with one at 16 spp, only
        # 4 and 8 spp would remain, and there is no estimate.
        def with_unresolved(d, spp):
            write_runs(d)
            with open(os.path.join(d, "runs.csv")) as f:
                rows = list(csv.DictReader(f))
            rows[next(i for i, row in enumerate(rows) if row["scene"] == "cornell-box" and row["algorithm"] == "v1.0m"
                      and row["spp"] == str(spp))]["mse_corrected"] = "0"
            with open(os.path.join(d, "runs.csv"), "w", newline="") as f:
                w = csv.DictWriter(f, RUN_COLS)
                w.writeheader()
                w.writerows(rows)
            return run("check.py", d).stdout

        def drift_lines(out):
            return [line for line in out.splitlines() if ": N MSE " in line]

        with tempfile.TemporaryDirectory() as d:
            write_runs(d)
            out = run("check.py", d).stdout
            self.assertEqual(len(drift_lines(out)), 10, out)  # 2 scenes x 5 algorithms
            self.assertTrue(all(line.endswith(" flat") for line in drift_lines(out)), out)
        with tempfile.TemporaryDirectory() as d:
            out = with_unresolved(d, 256)
            line = next(line for line in drift_lines(out) if "cornell-box v1.0m:" in line)
            self.assertIn("at 128 spp; drift", line)
            self.assertTrue(line.endswith(" flat (spp < 256 only: at 256 and more the reference's noise exceeds 1 run's"
                                          " error estimate)"), line)
        with tempfile.TemporaryDirectory() as d:
            out = with_unresolved(d, 16)
            self.assertIn("cornell-box v1.0m: drift not estimated: the reference's noise exceeds 1 run's error estimate"
                          " from 16 spp on", out)
            self.assertEqual(len(drift_lines(out)), 9, out)

    def test_findings_are_reported_not_failed(self):
        with tempfile.TemporaryDirectory() as d:
            write_runs(d)
            r = run("check.py", d)
            self.assertIn("cornell-box: v1.0m / v1.0 MSE ratio", r.stdout)
            self.assertIn("two-sided Wilcoxon p", r.stdout)

    def test_missing_folder_is_a_usage_error(self):
        r = run("check.py", "/nonexistent")
        self.assertEqual(r.returncode, 2)
        self.assertEqual(len(r.stderr.strip().splitlines()), 1)


class StatisticsTest(unittest.TestCase):
    def test_wilcoxon_exact_values(self):
        sys.path.insert(0, ANALYSIS)
        import stats
        # All n differences negative: p = 2^-n; one positive of the smallest rank: p = 2 / 2^n.
        self.assertAlmostEqual(stats.wilcoxon_less([-1.0, -2.0, -3.0]), 1 / 8)
        self.assertAlmostEqual(stats.wilcoxon_less([0.5, -2.0, -3.0]), 2 / 8)
        self.assertAlmostEqual(stats.wilcoxon_less([1.0, 2.0, 3.0]), 1.0)
        # Student's t: P(T > 2.015) = 0.05 for 5 degrees of freedom; Holm rejects in order.
        self.assertAlmostEqual(stats.t_sf(2.015048, 5), 0.05, places=5)
        self.assertEqual(stats.holm([0.001, 0.04, 0.03], 0.05)[0], [True, False, False])
        self.assertEqual(stats.holm([0.001, 0.02, 0.03], 0.05)[0], [True, True, True])


def region_cols(groups=16):
    return (["scene", "algorithm", "label", "sampler", "spp", "trial", "seed", "region", "pixels", "mean",
             "reference_mean"] + [f"group{g}" for g in range(groups)] + ["fingerprint"])


def write_region_means(folder, shift=None, sampler="independent", pixel_filter="point", labels=None, seed=0,
                       exclude=None, groups=16):
    """A synthetic agreement experiment: 4 trials, two regions, group means of each (trial, group) drawn
    as base + N(0, 0.01) independently per label, plus shift[(label, region)] where given."""
    import random
    rng = random.Random(seed)
    labels = labels or {"v0.75": "v0.75", "v1.1": "v1.1", "bdpt": "bdpt"}
    shift = shift or {}
    with open(os.path.join(folder, "region_means.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, region_cols(groups))
        w.writeheader()
        for label, alg in labels.items():
            for trial in range(4):
                for region, base in (("image", 0.5), ("light", 11.0)):
                    means = [base * (1 + 0.01 * g) + rng.gauss(0.0, 0.01) + shift.get((label, region), 0.0)
                             for g in range(groups)]
                    row = dict(scene="cornell-box", algorithm=alg, label=label, sampler=sampler, spp=64, trial=trial,
                               seed=trial, region=region, pixels=160, mean=sum(means) / groups, reference_mean=base,
                               fingerprint=f"{label}-{trial}")
                    row.update({f"group{g}": v for g, v in enumerate(means)})
                    w.writerow(row)
    with open(os.path.join(folder, "manifest.json"), "w") as f:
        agreement = {"alpha": 0.01, **({"exclude": exclude} if exclude else {})}
        json.dump({"complete": True, "config": {"pixel_filter": pixel_filter, "agreement": agreement}}, f)


class AgreementTest(unittest.TestCase):
    """pathlab agreement: passes when every label has the same expectation, flags one that does not."""

    def test_passes_when_every_label_agrees(self):
        for seed in range(5):
            with tempfile.TemporaryDirectory() as d:
                write_region_means(d, seed=seed)
                r = run("agreement.py", d)
                self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
                self.assertIn("PASSED: every pair of labels agrees in every region at family-wise alpha = 0.01",
                              r.stdout)
                self.assertIn("Sidak over 6 tests", r.stdout)

    def test_the_pixel_groups_are_the_files_group_columns(self):
        with tempfile.TemporaryDirectory() as d:
            write_region_means(d, groups=8)
            r = run("agreement.py", d)
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
            self.assertIn("4 trials x 8 pixel groups per test", r.stdout)
        with tempfile.TemporaryDirectory() as d:
            write_region_means(d, groups=1)
            r = run("agreement.py", d)
            self.assertEqual(r.returncode, 2, r.stdout + r.stderr)
            self.assertEqual(len(r.stderr.strip().splitlines()), 1, r.stderr)
            self.assertIn("expected the columns group0, group1, ... of at least two pixel groups", r.stderr)

    def test_markdown_prints_the_same_verdict_as_tables_and_writes_nothing(self):
        with tempfile.TemporaryDirectory() as d:
            write_region_means(d, shift={("v1.1", "light"): 0.015})
            r = run("agreement.py", d, "--markdown", "--pair", "v0.75,v1.1")
            self.assertEqual(r.returncode, 1, r.stdout + r.stderr)
            self.assertIn("**FAILED: 2 of 6 tests disagree.**", r.stdout)
            self.assertIn("| cornell-box light | v0.75 - v1.1 |", r.stdout)
            self.assertIn("| v0.75 against v1.1: scene, region |", r.stdout)
            self.assertFalse(os.path.exists(os.path.join(d, "agreement.csv")))

    def test_flags_a_label_off_by_a_few_standard_errors(self):
        # Paired differences have sd 0.01 * sqrt(2) over 64 pairs: standard error 0.00177. A shift of
        # 0.015 is t = 8.5, far past the Sidak level's t of about 3.4 for 6 tests.
        with tempfile.TemporaryDirectory() as d:
            write_region_means(d, shift={("v1.1", "light"): 0.015})
            r = run("agreement.py", d)
            self.assertEqual(r.returncode, 1, r.stdout + r.stderr)
            self.assertIn("cornell-box light: v0.75 - v1.1", r.stdout)
            self.assertIn("cornell-box light: bdpt - v1.1", r.stdout)
            self.assertNotIn("cornell-box image:", r.stdout.split("DISAGREE")[1])
            self.assertTrue(os.path.isfile(os.path.join(d, "agreement.csv")))

    def test_excluded_tests_are_reported_and_left_out_of_the_family(self):
        with tempfile.TemporaryDirectory() as d:
            write_region_means(d, shift={("v1.1", "light"): 0.015},
                               exclude=[{"scene": "cornell-box", "algorithms": ["v1.1"], "regions": ["light"],
                                         "reason": "a synthetic shift"}])
            r = run("agreement.py", d)
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
            self.assertIn("Sidak over 4 tests", r.stdout)
            self.assertIn("EXCLUDED: cornell-box, v1.1 against every label, light: a synthetic shift", r.stdout)
            self.assertIn("2 tests, 2 beyond the family's level", r.stdout)
            with open(os.path.join(d, "agreement.csv")) as f:
                excluded = [row for row in csv.DictReader(f) if row["excluded"]]
            self.assertEqual(len(excluded), 2)

    def test_refuses_samples_it_cannot_pair_independently(self):
        with tempfile.TemporaryDirectory() as d:
            write_region_means(d, sampler="zsobol")
            r = run("agreement.py", d)
            self.assertEqual(r.returncode, 2)
            self.assertEqual(len(r.stderr.strip().splitlines()), 1)
            self.assertIn("zsobol", r.stderr)
        with tempfile.TemporaryDirectory() as d:
            write_region_means(d, pixel_filter="box")
            r = run("agreement.py", d)
            self.assertEqual(r.returncode, 2)
            self.assertIn("/config/pixel_filter", r.stderr)

    def test_unknown_pair_label_is_one_line(self):
        with tempfile.TemporaryDirectory() as d:
            write_region_means(d)
            r = subprocess.run([PY, os.path.join(ANALYSIS, "agreement.py"), d, "--pair", "v1.1,v9"],
                               capture_output=True, text=True)
            self.assertEqual(r.returncode, 2)
            self.assertEqual(len(r.stderr.strip().splitlines()), 1)
            self.assertIn("label v9", r.stderr)

    def test_student_t_two_sided(self):
        sys.path.insert(0, ANALYSIS)
        import agreement
        self.assertAlmostEqual(agreement.t_two_sided_p(2.228139, 10), 0.05, places=5)
        self.assertAlmostEqual(agreement.paired_t([1.0, 1.0, 1.0])[3], 0.0)
        self.assertEqual(agreement.paired_t([1.0, -1.0, 1.0, -1.0])[2], 0.0)


class PlotTest(unittest.TestCase):
    def test_regenerates_plots_and_cost_tables_from_csv(self):
        with tempfile.TemporaryDirectory() as d:
            write_experiment(d, {"v0.5": 1.0, "v0.75": 0.5, "v1.0": 0.5, "v1.0m": 0.1, "v1.1": 0.1})
            r = run("plot.py", d)
            self.assertEqual(r.returncode, 0, r.stderr)
            files = set(os.listdir(os.path.join(d, "plots")))
            for scene in ("cornell-box", "veach-mis"):
                for kind in ("rmse-spp", "time"):
                    self.assertIn(f"{scene}-{kind}.png", files)
                    self.assertIn(f"{scene}-{kind}.svg", files)
            self.assertIn("costs.md", files)
            md = open(os.path.join(d, "plots", "costs.md")).read()
            self.assertIn("| cornell-box | v1.1 |", md)


def write_exr(path, values):
    import numpy as np
    import OpenImageIO as oiio
    h, w = values.shape
    out = oiio.ImageOutput.create(path)
    out.open(path, oiio.ImageSpec(w, h, 3, oiio.FLOAT))
    out.write_image(np.repeat(values[..., None], 3, axis=2).astype(np.float32))
    out.close()


class ErrorShareTest(unittest.TestCase):
    """error_share.py: an 8 x 8 image with 16 mirror pixels, one light pixel, one pixel that sees nothing and 46
    others; v1.1's squared error is 0.04 / 0.1 / 0.01 in them, the other label's 0.04 / 0.1 / 0.0025 (RMSE
    ratio 1 in the mirror and light pixels, 2 elsewhere)."""

    def test_shares_ratios_and_bound(self):
        import numpy as np
        with tempfile.TemporaryDirectory() as d:
            images = os.path.join(d, "images", "s")
            os.makedirs(images)
            with open(os.path.join(d, "manifest.json"), "w") as f:
                f.write('{"references": {"s": {"key": "none"}}}')
            ref = np.full((8, 8), 0.5)
            ref[0, 0] = 0.0
            ref[1, 1] = 5.0
            mask = np.ones((8, 8))
            mask[4:, :4] = 0.0
            mask[0, 0] = 0.0
            write_exr(os.path.join(images, "reference.exr"), ref)
            write_exr(os.path.join(d, "mirrors-black.exr"), mask)
            mirror = mask == 0.0
            mirror[0, 0] = False
            for label, rest in (("v1.1+sobol", 0.01), ("x+sobol", 0.0025)):
                e = np.where(mirror, 0.04, rest)
                e[1, 1] = 0.1
                e[0, 0] = 0.0
                for trial in range(3):
                    write_exr(os.path.join(images, f"{label}-t1s-trial{trial}-sqerr.exr"), e)
            r = subprocess.run([PY, os.path.join(ANALYSIS, "error_share.py"), d, "--scene", "s"], capture_output=True,
                               text=True)
            self.assertEqual(r.returncode, 0, r.stderr)
            self.assertIn("pixels: mirror 16, light 1 (reference > 1.0), rest 47", r.stdout)
            # v1.1: 0.64 of 1.2 in the mirror pixels, 0.1 in the light, 0.46 elsewhere.
            self.assertIn("| v1.1+sobol | 1 s | 0.53 | 0.08 | 0.38 |", r.stdout)
            # x: whole sqrt(1.2 / 0.855) = 1.18; identical trials, so the intervals are points.
            self.assertIn("| x+sobol | 1 s | 0.75 | 0.12 | 0.13 | 1.18 [1.18, 1.18] | 1.00 [1.00, 1.00] | "
                          "2.00 [2.00, 2.00] |", r.stdout)
            # The bound: 1 / sqrt(0.74 / 1.2) = 1.27.
            self.assertIn("- v1.1+sobol, 1 s: 1.27 [1.27, 1.27]", r.stdout)

    def test_missing_mask_is_one_line(self):
        with tempfile.TemporaryDirectory() as d:
            os.makedirs(os.path.join(d, "images", "s"))
            with open(os.path.join(d, "manifest.json"), "w") as f:
                f.write('{"references": {"s": {"key": "none"}}}')
            import numpy as np
            write_exr(os.path.join(d, "images", "s", "reference.exr"), np.ones((4, 4)))
            r = subprocess.run([PY, os.path.join(ANALYSIS, "error_share.py"), d, "--scene", "s"], capture_output=True,
                               text=True)
            self.assertEqual(r.returncode, 2)
            self.assertIn("mirrors-black.exr: expected the mask render", r.stderr)
            self.assertEqual(len(r.stderr.strip().splitlines()), 1, r.stderr)


class ReferenceCheckTest(unittest.TestCase):
    """reference_check.py on an 8 x 8 image of true value 1: R1 = 1 + 0.01 p and R2 = 1 - 0.01 p (p a +-1
    checkerboard), each reporting a variance of 1e-4, so sum (R1 - R2)^2 / sum (V1 + V2) = 4e-4 / 2e-4 = 2;
    v1.1's runs are 1 + 0.2 q and x's 1 + 0.1 q (q +-1 by rows, orthogonal to p): corrected MSE 0.04 and 0.01
    against either reference (RMSE factor 2), and 0.04 - 5e-5 and 0.01 - 5e-5 against their mean (2.004)."""

    def write(self, d, second_variance=True):
        import numpy as np
        exp = os.path.join(d, "exp")
        images = os.path.join(exp, "images", "s")
        os.makedirs(images)
        os.makedirs(os.path.join(d, "cache"))
        with open(os.path.join(exp, "manifest.json"), "w") as f:
            f.write('{"references": {"s": {"key": "k"}}}')
        i, j = np.indices((8, 8))
        p = np.where((i + j) % 2 == 0, 1.0, -1.0)
        q = np.where(i % 2 == 0, 1.0, -1.0)
        write_exr(os.path.join(images, "reference.exr"), 1.0 + 0.01 * p)
        write_exr(os.path.join(d, "cache", "k.variance.exr"), np.full((8, 8), 1e-4))
        write_exr(os.path.join(d, "r2.exr"), 1.0 - 0.01 * p)
        if second_variance:
            write_exr(os.path.join(d, "r2.variance.exr"), np.full((8, 8), 1e-4))
        for label, a in (("v1.1+sobol", 0.2), ("x+sobol", 0.1)):
            for trial in range(3):
                write_exr(os.path.join(images, f"{label}-t1s-trial{trial}.exr"), 1.0 + a * q)
        return subprocess.run([PY, os.path.join(ANALYSIS, "reference_check.py"), exp, "--scene", "s", "--second",
                               os.path.join(d, "r2.exr")], capture_output=True, text=True)

    def test_variance_test_and_factors_against_each_reference(self):
        with tempfile.TemporaryDirectory() as d:
            r = self.write(d)
            self.assertEqual(r.returncode, 0, r.stderr)
            self.assertIn("sum (R1 - R2)^2 / sum (V1 + V2) = 2.000", r.stdout)
            self.assertIn("| x+sobol | 2.000 | 2.000 | 2.004 | 3 |", r.stdout)

    def test_missing_variance_is_one_line(self):
        with tempfile.TemporaryDirectory() as d:
            r = self.write(d, second_variance=False)
            self.assertEqual(r.returncode, 2)
            self.assertIn("r2.variance.exr: cannot read the second reference's variance", r.stderr)
            self.assertEqual(len(r.stderr.strip().splitlines()), 1, r.stderr)


if __name__ == "__main__":
    unittest.main()
