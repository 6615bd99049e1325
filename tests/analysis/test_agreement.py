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

    def test_student_t_two_sided(self):
        from analysis import agreement
        self.assertAlmostEqual(agreement.t_two_sided_p(2.228139, 10), 0.05, places=5)
        self.assertAlmostEqual(agreement.paired_t([1.0, 1.0, 1.0])[3], 0.0)
        self.assertEqual(agreement.paired_t([1.0, -1.0, 1.0, -1.0])[2], 0.0)


if __name__ == "__main__":
    unittest.main()
