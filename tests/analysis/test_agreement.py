"""The agreement test (analysis.agreement) on synthetic region means."""
import csv
import os
import sys
import tempfile
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from synthetic import ROOT, run, write_region_means  # noqa: E402

sys.path.insert(0, ROOT)


class AgreementTest(unittest.TestCase):
    """pathlab agreement: passes when every label has the same expectation, flags one that does not."""

    def test_passes_when_every_label_agrees(self):
        for seed in range(5):
            with tempfile.TemporaryDirectory() as d:
                write_region_means(d, seed=seed)
                r = run("agreement", d)
                self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
                self.assertIn("PASSED: every pair of labels agrees in every region at family-wise alpha = 0.01",
                              r.stdout)
                self.assertIn("Sidak over 6 tests", r.stdout)

    def test_the_pixel_groups_are_the_files_group_columns(self):
        with tempfile.TemporaryDirectory() as d:
            write_region_means(d, groups=8)
            r = run("agreement", d)
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
            self.assertIn("4 trials x 8 pixel groups per test", r.stdout)
        with tempfile.TemporaryDirectory() as d:
            write_region_means(d, groups=1)
            r = run("agreement", d)
            self.assertEqual(r.returncode, 2, r.stdout + r.stderr)
            self.assertEqual(len(r.stderr.strip().splitlines()), 1, r.stderr)
            self.assertIn("expected the columns group0, group1, ... of at least two pixel groups", r.stderr)

    def test_markdown_prints_the_same_verdict_as_tables_and_writes_nothing(self):
        with tempfile.TemporaryDirectory() as d:
            write_region_means(d, shift={("v1.1", "light"): 0.015})
            r = run("agreement", d, "--markdown", "--pair", "v0.75,v1.1")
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
            r = run("agreement", d)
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
            r = run("agreement", d)
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
            self.assertIn("Sidak over 4 tests", r.stdout)
            self.assertIn("EXCLUDED: cornell-box, v1.1 against every label, light: a synthetic shift", r.stdout)
            self.assertIn("2 tests, 2 beyond the family's level", r.stdout)
            with open(os.path.join(d, "agreement.csv")) as f:
                excluded = [row for row in csv.DictReader(f) if row["excluded"]]
            self.assertEqual(len(excluded), 2)

    def test_an_exclusion_may_name_a_label_where_labels_share_an_algorithm(self):
        # Adaptive sampling's labels all run v1.1: the biased one is left out by its label, and only its tests.
        labels = {"uniform": "v1.1", "cycles": "v1.1", "two_stage": "v1.1"}
        with tempfile.TemporaryDirectory() as d:
            write_region_means(d, labels=labels, shift={("cycles", "light"): 0.015},
                               exclude=[{"scene": "cornell-box", "algorithms": ["cycles"],
                                         "reason": "biased by its stopping"}])
            r = run("agreement", d)
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
            self.assertIn("Sidak over 2 tests", r.stdout)
            with open(os.path.join(d, "agreement.csv")) as f:
                excluded = [(row["a"], row["b"]) for row in csv.DictReader(f) if row["excluded"]]
            self.assertEqual(len(excluded), 4)
            self.assertTrue(all("cycles" in pair for pair in excluded), excluded)

    def test_the_bias_table_gives_each_label_against_one_with_its_simultaneous_interval(self):
        # cycles is 0.015 above uniform in the light region (base 11): +0.136% there, its interval of about
        # +/- 3.4 standard errors (Sidak's per-test t for 6 tests, 63 degrees of freedom) around it.
        labels = {"uniform": "v1.1", "cycles": "v1.1", "two_stage": "v1.1"}
        with tempfile.TemporaryDirectory() as d:
            write_region_means(d, labels=labels, shift={("cycles", "light"): 0.015},
                               exclude=[{"scene": "cornell-box", "algorithms": ["cycles"],
                                         "reason": "biased by its stopping"}])
            r = run("agreement", d, "--markdown", "--bias-against", "uniform")
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
            lines = r.stdout.splitlines()
            self.assertIn("| cornell-box: region | cycles (excl. 0) | two_stage |", lines)
            self.assertEqual(lines[-2].split("|")[1].strip(), "image")  # the image first
            light = [c.strip() for c in lines[-1].split("|")[1:-1]]
            self.assertEqual(light[0], "light")
            est, lo, hi = (float(x) for x in light[1].replace("[", "").replace(",", "").replace("]", "").split())
            self.assertAlmostEqual(est, 100 * 0.015 / 11.0, delta=100 * 5 * 0.00177 / 11.0)
            self.assertGreater(lo, 0.0)  # beyond the level: the interval excludes 0
            self.assertAlmostEqual((hi - lo) / 2, 100 * 3.4 * 0.00177 / 11.0, delta=100 * 0.6 * 0.00177 / 11.0)
            r = run("agreement", d, "--bias-against", "uniform")
            self.assertEqual(r.returncode, 2)
            self.assertIn("--bias-against: expected a label, with --markdown", r.stderr)
            r = run("agreement", d, "--markdown", "--bias-against", "v9")
            self.assertEqual(r.returncode, 2)
            self.assertIn("--bias-against: label v9 is not in", r.stderr)

    def test_refuses_samples_it_cannot_pair_independently(self):
        with tempfile.TemporaryDirectory() as d:
            write_region_means(d, sampler="zsobol")
            r = run("agreement", d)
            self.assertEqual(r.returncode, 2)
            self.assertEqual(len(r.stderr.strip().splitlines()), 1)
            self.assertIn("zsobol", r.stderr)
        with tempfile.TemporaryDirectory() as d:
            write_region_means(d, pixel_filter="box")
            r = run("agreement", d)
            self.assertEqual(r.returncode, 2)
            self.assertIn("/config/pixel_filter", r.stderr)

    def test_unknown_pair_label_is_one_line(self):
        with tempfile.TemporaryDirectory() as d:
            write_region_means(d)
            r = run("agreement", d, "--pair", "v1.1,v9")
            self.assertEqual(r.returncode, 2)
            self.assertEqual(len(r.stderr.strip().splitlines()), 1)
            self.assertIn("label v9", r.stderr)

    def test_a_tolerance_passes_rounding_and_still_flags_a_bias(self):
        # v0.5 and v0.75 on Lambertian surfaces: the same paths, weights rounded otherwise (relative 1e-7 here).
        # Their paired differences hold no Monte Carlo noise, so E d = 0 is rejected at a 1e-7 offset; the
        # minimum-effect test of |E d| <= 1e-5 m holds it, and still flags a bias of 1e-3 of the mean.
        labels = {"v0.75": "v0.75", "v0.5": "v0.5", "v1.1": "v1.1"}  # a twin after its original
        twins = {"v0.5": ("v0.75", 1e-7)}
        with tempfile.TemporaryDirectory() as d:
            write_region_means(d, labels=labels, twins=twins)
            r = run("agreement", d)
            self.assertEqual(r.returncode, 1, r.stdout + r.stderr)
            self.assertIn("cornell-box image: v0.5 - v0.75", r.stdout)
        with tempfile.TemporaryDirectory() as d:
            write_region_means(d, labels=labels, twins=twins, tolerance=1e-5)
            r = run("agreement", d)
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
            self.assertIn("paired t of a minimum effect (null: |E d| <= 1e-05 of the region mean", r.stdout)
        with tempfile.TemporaryDirectory() as d:
            write_region_means(d, labels=labels, twins=twins, tolerance=1e-5, shift={("v0.5", "light"): 11e-3})
            r = run("agreement", d)
            self.assertEqual(r.returncode, 1, r.stdout + r.stderr)
            self.assertIn("cornell-box light: v0.5 - v0.75", r.stdout)

    def test_a_tolerance_from_the_command_line_is_post_hoc(self):
        labels = {"v0.75": "v0.75", "v0.5": "v0.5", "v1.1": "v1.1"}
        with tempfile.TemporaryDirectory() as d:
            write_region_means(d, labels=labels, twins={"v0.5": ("v0.75", 1e-7)})
            r = run("agreement", d, "--tolerance", "1e-5")
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
            self.assertIn("registration: post hoc: --tolerance 1e-05 given instead of the experiment's", r.stdout)
            self.assertIn("(post hoc: see the registration)", r.stdout)
            r = run("agreement", d, "--tolerance", "0.5")
            self.assertEqual(r.returncode, 2)
            self.assertEqual(r.stderr.strip(), "pathlab agreement: --tolerance: expected a number in [0, 0.01], got 0.5")

    def test_minimum_effect_p(self):
        from analysis import agreement
        from analysis.stats import t_sf
        d = [0.1 * k for k in range(-5, 6)] + [0.05]
        mean, se, t, p = agreement.paired_t(d)
        self.assertEqual(agreement.paired_t(d, 0.0)[3], p)
        # |mean| within the bound: p = 1; beyond it: twice the one-sided tail of the excess.
        self.assertEqual(agreement.paired_t(d, abs(mean))[3], 1.0)
        shifted = [x + 1.0 for x in d]
        m2, se2, _, p2 = agreement.paired_t(shifted, 0.5)
        self.assertAlmostEqual(p2, 2 * t_sf((m2 - 0.5) / se2, len(d) - 1), places=12)
        self.assertLess(p2, agreement.paired_t(shifted, 0.8)[3])
        # At the null's boundary the rejection rate is alpha / 2 (one side's tail), below alpha.
        import random
        rng = random.Random(3)
        rejected = sum(agreement.paired_t([0.2 + rng.gauss(0, 1) for _ in range(64)], 0.2)[3] < 0.05
                       for _ in range(4000))
        self.assertLess(rejected / 4000, 0.05)
        self.assertGreater(rejected / 4000, 0.015)

    def test_the_test_is_compared_with_its_registration(self):
        test = {"alpha": 0.01, "tolerance": 1e-5}
        stamp = {"git_revision": "abc", "time_utc": "2026-12-21T00:00:00Z"}
        cases = [
            (None, "registration: not recorded"),
            ({"fixed_before_runs": True, "agreement": dict(test), "provenance": stamp},
             "registration: confirmatory: the test (alpha, tolerance, exclusions) registered before the runs "
             "(revision abc, 2026-12-21T00:00:00Z)"),
            ({"fixed_before_runs": True, "agreement": {**test, "comment": "why", "tolerance": 1e-5},
              "provenance": stamp}, "registration: confirmatory"),
            ({"fixed_before_runs": True, "agreement": {"alpha": 0.01, "tolerance": 1e-4}, "provenance": stamp},
             "registration: post hoc: the test differs from the one registered before the runs"),
            ({"fixed_before_runs": False, "agreement": dict(test), "provenance": stamp},
             "registration: post hoc: the folder's runs came before the test was registered"),
        ]
        for registered, line in cases:
            with tempfile.TemporaryDirectory() as d:
                write_region_means(d, tolerance=1e-5, registered=registered)
                r = run("agreement", d)
                self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
                self.assertIn(line, r.stdout)
                post_hoc = "post hoc" in line
                self.assertEqual("(post hoc: see the registration) at family-wise" in r.stdout, post_hoc, r.stdout)

    def test_student_t_two_sided(self):
        from analysis import agreement
        self.assertAlmostEqual(agreement.t_two_sided_p(2.228139, 10), 0.05, places=5)
        self.assertAlmostEqual(agreement.paired_t([1.0, 1.0, 1.0])[3], 0.0)
        self.assertEqual(agreement.paired_t([1.0, -1.0, 1.0, -1.0])[2], 0.0)


if __name__ == "__main__":
    unittest.main()
