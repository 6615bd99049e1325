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


if __name__ == "__main__":
    unittest.main()
