"""analysis/summarize.py and check.py split an equal-time efficiency ratio into its per-sample variance and
per-sample cost factors, whose product is the ratio of MSE x time; analysis/blocks.py finds every stale
generated block."""
import os
import sys
import tempfile
import unittest

sys.path.insert(0, os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")))
from analysis import blocks, pairs, summarize  # noqa: E402


def row(label, mse, spp, wall, budget=1.0):
    return {"scene": "s", "label": label, "budget_s": budget, "trials": 2, "spp_mean": spp, "mse_mean": mse,
            "mse_ci95": 0.0, "mse_corrected_mean": mse, "mse_corrected_ci95": 0.0, "wall_s_mean": wall}


class EfficiencySplitTest(unittest.TestCase):
    def test_summarize_splits_the_ratio_into_variance_and_cost(self):
        # B: twice A's MSE at twice its samples in the same time: 4 times the variance per sample at half the
        # cost per sample, so MSE x time is 2 times A's.
        lines = summarize.efficiency_split_table("s", [row("A", 0.01, 100, 1.0), row("B", 0.02, 200, 1.0)])
        b = [l for l in lines if l.startswith("| 1 | B |")][0].split("|")
        self.assertEqual([c.strip() for c in b[3:8]], ["4", "4", "5", "0.5", "2"])

    def test_check_notes_which_factor_lost(self):
        class Res:
            equal_time = True
            time_to_error = False
            runs = []
        res = Res()
        for trial in range(3):
            # A: MSE 0.02 at 100 spp in 1 s; B: MSE 0.01 at 50 spp in 1 s (B costs twice per sample and
            # has a quarter of A's variance per sample).
            res.runs.append({"scene": "s", "label": "A", "budget_s": 1.0, "trial": trial, "mse": 0.02,
                             "mse_corrected": 0.02, "spp": 100, "wall_s": 1.0})
            res.runs.append({"scene": "s", "label": "B", "budget_s": 1.0, "trial": trial, "mse": 0.01,
                             "mse_corrected": 0.01, "spp": 50, "wall_s": 1.0})
        res.labels = lambda scene: ["A", "B"]
        note = pairs.Runs(res, 0).efficiency_split("s", "B", "A")
        self.assertIn("per-sample variance ratio 0.25 (won), per-sample cost ratio 2 (lost), product 0.5", note)
        res.equal_time = False
        self.assertIsNone(pairs.Runs(res, 0).efficiency_split("s", "B", "A"))


class AdaptiveTableTest(unittest.TestCase):
    def test_the_samples_spent_split_the_equal_time_ratio(self):
        # uniform: MSE 0.01 at 1024 samples per pixel in 2 s. adaptive: a quarter of the samples (256) in 0.75 s
        # at MSE 0.02: variance per sample 0.02 x 256 / (0.01 x 1024) = 0.5, cost per sample (0.75 / 256) /
        # (2 / 1024) = 1.5, so MSE x time 0.75. Every trial the same: the bootstrap interval is the point.
        class Res:
            manifest = {"config": {"algorithms": [{"algorithm": "v1.1", "label": "uniform"},
                                                  {"algorithm": "v1.1", "label": "adaptive",
                                                   "adaptive": {"mode": "two_stage"}}]}}
            summary = [{"scene": "s", "label": l, "point_spp": 1024} for l in ("uniform", "adaptive")]
            runs = []
        for trial in range(8):
            Res.runs.append({"scene": "s", "label": "uniform", "spp": 1024, "trial": trial, "mse_corrected": 0.01,
                             "samples": 1024 * 16, "width": 4, "height": 4, "wall_s": 2.0})
            Res.runs.append({"scene": "s", "label": "adaptive", "spp": 1024, "trial": trial,
                             "mse_corrected": 0.02, "samples": 256 * 16, "width": 4, "height": 4, "wall_s": 0.75})
        self.assertEqual(summarize.adaptive_labels(Res), {"adaptive"})
        lines = summarize.adaptive_table("s", Res, 1024, {"adaptive"})
        row = [c.strip() for c in [l for l in lines if l.startswith("| adaptive |")][0].split("|")[1:-1]]
        self.assertEqual(row, ["adaptive", "yes", "256", "0.5", "1.5", "0.75 [0.75, 0.75]"])


class TimeToErrorTest(unittest.TestCase):
    def test_the_table_gives_each_targets_medians_and_their_ratio_to_the_first_label(self):
        def r(label, target, wall, spp):
            return {"scene": "s", "label": label, "target_relmse": target, "trials": 20, "reached": 19,
                    "wall_s_median": wall, "wall_s_median_lo": 0.5 * wall, "wall_s_median_hi": 2 * wall,
                    "spp_median": spp, "spp_median_lo": spp - 8, "spp_median_hi": spp + 8}
        lines = summarize.time_to_error_table("s", [r("A", 0.01, 2.0, 64), r("B", 0.01, 1.0, 72),
                                                    r("A", 0.001, 20.0, 640), r("B", 0.001, 5.0, 700)])
        rows = [l for l in lines if l.startswith("| 0.0")]
        self.assertEqual(rows[0].split("|")[1].strip(), "0.01")  # the largest target first
        b = [c.strip() for c in rows[3].split("|")[1:-1]]
        self.assertEqual(b, ["0.001", "B", "20", "19", "5 [2.5, 10]", "700 [692, 708]", "0.25"])


class BlocksTest(unittest.TestCase):
    def test_every_committed_block_is_current(self):
        self.assertEqual(blocks.main(["--check"]), 0)

    def test_a_stale_block_is_found_and_rewritten(self):
        with tempfile.TemporaryDirectory() as d:
            path = os.path.join(d, "README.md")
            with open(path, "w") as f:
                f.write("x\n<!-- pathlab summarize results/guiding --markdown --scene veach-mis -->\nold\n"
                        "<!-- end of pathlab summarize -->\ny\n")
            self.assertEqual(blocks.main(["--check", path]), 1)
            self.assertEqual(blocks.main([path]), 0)
            with open(path) as f:
                text = f.read()
            self.assertNotIn("old", text)
            self.assertIn("veach-mis, equal time:", text)
            self.assertEqual(blocks.main(["--check", path]), 0)
            self.assertTrue(text.startswith("x\n") and text.endswith("<!-- end of pathlab summarize -->\ny\n"))


if __name__ == "__main__":
    unittest.main(verbosity=2)
