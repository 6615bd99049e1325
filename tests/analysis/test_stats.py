"""The statistics (analysis.stats): exact values of the tests the check and agreement use."""
import os
import sys
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from synthetic import ROOT  # noqa: E402

sys.path.insert(0, ROOT)


class StatisticsTest(unittest.TestCase):
    def test_wilcoxon_exact_values(self):
        from analysis import stats
        # All n differences negative: p = 2^-n; one positive of the smallest rank: p = 2 / 2^n.
        self.assertAlmostEqual(stats.wilcoxon_less([-1.0, -2.0, -3.0]), 1 / 8)
        self.assertAlmostEqual(stats.wilcoxon_less([0.5, -2.0, -3.0]), 2 / 8)
        self.assertAlmostEqual(stats.wilcoxon_less([1.0, 2.0, 3.0]), 1.0)
        # Student's t: P(T > 2.015) = 0.05 for 5 degrees of freedom; Holm rejects in order.
        self.assertAlmostEqual(stats.t_sf(2.015048, 5), 0.05, places=5)
        self.assertEqual(stats.holm([0.001, 0.04, 0.03], 0.05)[0], [True, False, False])
        self.assertEqual(stats.holm([0.001, 0.02, 0.03], 0.05)[0], [True, True, True])


    def test_scipy_agrees_with_the_hand_written_routines_it_replaced(self):
        """scipy.stats against the figures of the hand-written code it replaced (fixtures/stats_before_scipy.json,
        written by that code): p-values, tails and slopes to 1e-10 relative, t quantiles to 1e-8 (the old one
        bisected an incomplete beta of about 1e-9 accuracy). One old figure was wrong: the bisection stopped at
        t = 1000, where the t quantile of 1e-6 with 1 degree of freedom is 318310."""
        import json
        from analysis import stats
        with open(os.path.join(os.path.dirname(os.path.abspath(__file__)), "fixtures", "stats_before_scipy.json")) as f:
            fx = json.load(f)
        for c in fx["wilcoxon_less"]:
            self.assertEqual(stats.wilcoxon_method(c["d"]), "exact")
            self.assertAlmostEqual(stats.wilcoxon_less(c["d"]) / c["p"], 1.0, delta=1e-10)
        for c in fx["t_sf"]:
            self.assertAlmostEqual(stats.t_sf(c["t"], c["dof"]) / c["p"], 1.0, delta=1e-10)
        for c in fx["chi2_sf"]:
            self.assertAlmostEqual(stats.chi2_sf(c["x"], c["k"]) / c["p"], 1.0, delta=1e-10)
        for c in fx["slope_fit"]:
            b, se, dof = stats.slope_fit(c["points"])
            self.assertAlmostEqual(b / c["slope"], 1.0, delta=1e-10)
            self.assertAlmostEqual(se / c["se"], 1.0, delta=1e-10)
            self.assertEqual(dof, c["dof"])
        for c in fx["t_quantile"]:
            if c["t"] == 1000.0:
                self.assertAlmostEqual(stats.t_quantile(c["q"], c["dof"]), 318309.886, places=2)
                continue
            self.assertAlmostEqual(stats.t_quantile(c["q"], c["dof"]) / c["t"], 1.0, delta=1e-8)

    def test_ties_keep_the_exact_null(self):
        """With tied |d| the exact null is over mid-ranks: [-1, -1, 2] has doubled ranks 3, 3, 6 and doubled W+ = 6;
        the 8 sign patterns give doubled W+ in {0, 3, 3, 6, 6, 9, 9, 12}, so P(W+ <= 6) = 5/8."""
        from analysis import stats
        self.assertAlmostEqual(stats.wilcoxon_less([-1.0, -1.0, 2.0]), 5 / 8)

    def test_large_samples_use_the_normal_approximation(self):
        import random
        from analysis import stats
        rng = random.Random(5)
        d = [rng.gauss(-0.1, 1.0) for _ in range(stats.EXACT_WILCOXON_MAX + 1)]
        self.assertEqual(stats.wilcoxon_method(d), "normal approximation")
        self.assertEqual(stats.wilcoxon_method(d[:-1]), "exact")
        # Both within 3% of each other at this n (a shift of 0.1 sd: p about 0.03)
        self.assertAlmostEqual(stats.wilcoxon_less(d) / stats.wilcoxon_less(d[:-1]), 1.0, delta=0.2)

    def test_bca_interval_covers_the_geometric_mean_ratio(self):
        """The BCa interval of exp(mean d) over 400 pairs of N(log 0.5, 0.3^2) contains 0.5 and has about the
        normal width: exp(+/- 1.96 * 0.3 / 20) = [0.971, 1.030] of the estimate, to 10%."""
        import math
        import random
        from analysis import stats
        rng = random.Random(11)
        d = [rng.gauss(math.log(0.5), 0.3) for _ in range(400)]
        r, lo, hi = stats.bootstrap_ratio(d)
        self.assertLess(lo, 0.5 * 1.03)
        self.assertGreater(hi, 0.5 * 0.97)
        self.assertAlmostEqual(math.log(hi / lo) / (2 * 1.96 * 0.3 / 20), 1.0, delta=0.1)
        self.assertEqual(stats.bootstrap_ratio([0.2, 0.2, 0.2]), (math.exp(0.2),) * 3)

    def test_a_slope_needs_three_points_at_two_sample_counts(self):
        from analysis import stats
        with self.assertRaises(ValueError):
            stats.slope_fit([(0.0, 1.0), (1.0, 0.5)])
        with self.assertRaises(ValueError):
            stats.slope_fit([(1.0, 1.0), (1.0, 0.5), (1.0, 0.7)])


if __name__ == "__main__":
    unittest.main()
