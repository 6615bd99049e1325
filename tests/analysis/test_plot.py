"""analysis.plot regenerates its files from the CSVs alone."""
import os
import sys
import tempfile
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from synthetic import ROOT, run, write_experiment  # noqa: E402

sys.path.insert(0, ROOT)


class PlotTest(unittest.TestCase):
    def test_regenerates_plots_and_cost_tables_from_csv(self):
        with tempfile.TemporaryDirectory() as d:
            write_experiment(d, {"v0.5": 1.0, "v0.75": 0.5, "v1.0": 0.5, "v1.0m": 0.1, "v1.1": 0.1})
            r = run("plot", d)
            self.assertEqual(r.returncode, 0, r.stderr)
            files = set(os.listdir(os.path.join(d, "plots")))
            for scene in ("cornell-box", "veach-mis"):
                for kind in ("rmse-spp", "time"):
                    self.assertIn(f"{scene}-{kind}.png", files)
                    self.assertIn(f"{scene}-{kind}.svg", files)
            self.assertIn("costs.md", files)
            md = open(os.path.join(d, "plots", "costs.md")).read()
            self.assertIn("| cornell-box | v1.1 |", md)


if __name__ == "__main__":
    unittest.main()
