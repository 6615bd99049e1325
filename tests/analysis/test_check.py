"""The check (analysis.check): its size and power on synthetic runs, its expectations and its bad input."""
import csv
import json
import os
import sys
import tempfile
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from synthetic import ROOT, RUN_COLS, run, write_runs  # noqa: E402

sys.path.insert(0, ROOT)


class CheckTest(unittest.TestCase):
    """The check's size and power at the demo's budget (3 trials, spp 1 to 256)."""

    def test_passes_where_mis_is_better(self):
        for seed in range(5):
            with tempfile.TemporaryDirectory() as d:
                write_runs(d, seed=seed)
                r = run("check", d)
                self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
                self.assertIn("every expectation decides the exit status)", r.stdout)
                self.assertNotIn("not shown", r.stdout)

    def test_rejects_mis_made_20_percent_worse(self):
        with tempfile.TemporaryDirectory() as d:
            write_runs(d, scale={"v1.1": 1.2, "v1.0m": 1.2})
            r = run("check", d)
            self.assertEqual(r.returncode, 1, r.stdout)
            self.assertIn("FAILED [post hoc]: cornell-box: v1.1 is not worse than v1.0 by more than 10% in MSE", r.stdout)

    def test_markdown_is_the_verdicts_as_one_table_with_the_same_exit_status(self):
        with tempfile.TemporaryDirectory() as d:
            write_runs(d, scale={"v1.1": 1.2, "v1.0m": 1.2})
            text = run("check", d)
            r = run("check", d, "--markdown")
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
                r = run("check", d)
                self.assertEqual(r.returncode, 1, r.stdout)
                self.assertIn("FAILED [post hoc]: cornell-box: v1.0 RMSE slope in [-0.6, -0.4]", r.stdout)

    def test_slope_as_expected_and_margin_and_a_band_the_design_cannot_resolve(self):
        # "expected" -0.5 with "margin" 0.02 is the band [-0.52, -0.48]; a margin of 0.001 is narrower than what
        # 27 runs resolve, and the check says so (and the test is not shown); one of 0.1 is more than 5 times
        # what they resolve, so its pass is uninformative and nothing decides (exit 1).
        for margin, rc, said in ((0.02, 0, False), (0.001, 1, True), (0.1, 1, False)):
            with tempfile.TemporaryDirectory() as d:
                write_runs(d)
                with open(os.path.join(d, "manifest.json"), "w") as f:
                    json.dump({"complete": True, "config": {"check": {"expectations": {"cornell-box": [
                        {"test": "slope", "algorithms": ["v1.1"], "expected": -0.5, "margin": margin}]}}}}, f)
                r = run("check", d)
                self.assertEqual(r.returncode, rc, r.stdout + r.stderr)
                self.assertIn(f"cornell-box: v1.1 RMSE slope in -0.5 +/- {margin:g}", r.stdout)
                self.assertEqual("the design cannot resolve this band" in r.stdout, said, r.stdout)

    def test_too_few_points_for_a_slope_is_one_line_and_status_2(self):
        """spp 1, 2 and 4 leave a slope one sample count at min_spp 4: the check says so in one line."""
        with tempfile.TemporaryDirectory() as d:
            write_runs(d, spps=(1, 2, 4))
            with open(os.path.join(d, "manifest.json"), "w") as f:
                json.dump({"complete": True, "config": {"check": {"expectations": {"cornell-box": [
                    {"test": "slope", "algorithms": ["v1.1"], "expected": -0.5, "margin": 0.02}]}}}}, f)
            r = run("check", d)
            self.assertEqual(r.returncode, 2, r.stdout + r.stderr)
            self.assertNotIn("Traceback", r.stderr)
            self.assertEqual(len(r.stderr.strip().splitlines()), 1, r.stderr)
            self.assertIn("RMSE slope: expected at least 3 runs at 2 or more sample counts >= min_spp (4), got",
                          r.stderr)

    def test_a_default_slope_the_runs_cannot_fit_is_left_out_and_said_so(self):
        with tempfile.TemporaryDirectory() as d:
            write_runs(d, spps=(1, 2, 4))
            r = run("check", d)
            self.assertNotEqual(r.returncode, 2, r.stdout + r.stderr)
            self.assertIn("not tested (a default expectation these runs cannot test): cornell-box:", r.stdout)

    def test_rejects_mis_that_does_not_beat_plain_on_veach(self):
        with tempfile.TemporaryDirectory() as d:
            write_runs(d, scale={"v1.0m": 40.0 / 5.5})  # v1.0m as good as BRDF sampling, not better
            r = run("check", d)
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
                r = run("check", d)
                self.assertEqual(r.returncode, rc, r.stdout + r.stderr)
                self.assertIn(f"veach-mis: v1.0m beats v0.75 in MSE by {factor:g}x in RMSE", r.stdout)
                self.assertIn("RMSE factor 2.7", r.stdout)

    def test_an_expectation_over_the_scenes_pooled_or_in_at_least_k_of_them(self):
        # v1.0m against v1.0: 1.03 times its MSE on the box, 0.18 on veach-mis; 0.44 in geometric mean over the
        # 21 pairs of each (spp >= 4).
        cases = (({"over_scenes": "pooled"}, 0, "every scene: v1.0m beats v1.0 in MSE"),
                 ({"over_scenes": "pooled", "factor": 3.0}, 1, "every scene: v1.0m beats v1.0 in MSE by 3x"),
                 ({"in_at_least": 1}, 0, "in at least 1 of 2 scenes: v1.0m beats v1.0 in MSE"),
                 ({"in_at_least": 2}, 1, "in at least 2 of 2 scenes: v1.0m beats v1.0 in MSE"))
        for extra, rc, what in cases:
            with tempfile.TemporaryDirectory() as d:
                write_runs(d)
                with open(os.path.join(d, "manifest.json"), "w") as f:
                    json.dump({"complete": True, "config": {"check": {"expectations": {"*": [
                        {"test": "beats", "a": "v1.0m", "b": "v1.0", **extra}]}}}}, f)
                r = run("check", d)
                self.assertEqual(r.returncode, rc, r.stdout + r.stderr)
                self.assertIn(what, r.stdout)
                if "over_scenes" in extra:
                    self.assertIn("MSE ratio 0.437", r.stdout)
                    self.assertIn("42 pairs", r.stdout)
                else:
                    self.assertIn("holds in 1 of 2 scenes (veach-mis)", r.stdout)
                    self.assertIn("counts toward", r.stdout)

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
            r = run("check", d)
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
            r = run("check", d)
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
            return run("check", d).stdout

        def drift_lines(out):
            return [line for line in out.splitlines() if ": N MSE " in line]

        with tempfile.TemporaryDirectory() as d:
            write_runs(d)
            out = run("check", d).stdout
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
            r = run("check", d)
            self.assertIn("cornell-box: v1.0m / v1.0 MSE ratio", r.stdout)
            self.assertIn("two-sided Wilcoxon p", r.stdout)

    def test_missing_folder_is_a_usage_error(self):
        r = run("check", "/nonexistent")
        self.assertEqual(r.returncode, 2)
        self.assertEqual(len(r.stderr.strip().splitlines()), 1)


if __name__ == "__main__":
    unittest.main()
