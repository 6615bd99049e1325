"""Tests of analysis/: the check fails where MIS is worse and passes where it is better (synthetic CSVs),
and plot regenerates its files from the CSVs alone."""
import csv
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
    """A synthetic experiment: RMSE = c / sqrt(spp) per version, CI 2% of the mean."""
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


def run(script, folder):
    return subprocess.run([PY, os.path.join(ANALYSIS, script), folder], capture_output=True, text=True)


class CheckTest(unittest.TestCase):
    def test_fails_where_mis_is_worse(self):
        with tempfile.TemporaryDirectory() as d:
            write_experiment(d, {"v0.5": 1.0, "v0.75": 0.5, "v1.0": 0.3, "v1.0m": 0.6, "v1.1": 0.6})
            r = run("check.py", d)
            self.assertEqual(r.returncode, 1, r.stdout + r.stderr)
            failed = [l for l in r.stdout.splitlines() if l.startswith("FAILED:")]
            self.assertTrue(any("veach-mis spp 4: v1.1" in l and "non-overlapping" in l for l in failed), r.stdout)
            self.assertTrue(any("more than 10% above the best plain strategy" in l for l in failed), r.stdout)

    def test_fails_when_v11_spends_rays_less_well(self):
        with tempfile.TemporaryDirectory() as d:
            # v1.1 no better per sample than plain, and worse per ray than v1.0m.
            write_experiment(d, {"v0.5": 1.0, "v0.75": 0.5, "v1.0": 0.5, "v1.0m": 0.1, "v1.1": 0.2})
            r = run("check.py", d)
            self.assertEqual(r.returncode, 1)
            self.assertIn("v1.1 ray efficiency", r.stdout)

    def test_fails_on_a_wrong_slope(self):
        with tempfile.TemporaryDirectory() as d:
            write_experiment(d, {"v0.5": 1.0, "v0.75": 0.5, "v1.0": 0.5, "v1.0m": 0.1, "v1.1": 0.1})
            rows = list(csv.DictReader(open(os.path.join(d, "summary.csv"))))
            for r in rows:  # v0.5 on the Cornell box converges at spp^-0.25
                if r["scene"] == "cornell-box" and r["algorithm"] == "v0.5":
                    spp = float(r["point_spp"])
                    r["mse_mean"] = str(1.0 / math.sqrt(spp))
                    r["rmse_mean"] = str(spp ** -0.25)
            with open(os.path.join(d, "summary.csv"), "w", newline="") as f:
                w = csv.DictWriter(f, SUMMARY_COLS)
                w.writeheader()
                w.writerows(rows)
            r = run("check.py", d)
            self.assertEqual(r.returncode, 1)
            self.assertIn("cornell-box: v0.5 convergence slope -0.250 is outside -0.5 +/- 0.1", r.stdout)

    def test_passes_where_mis_is_better(self):
        with tempfile.TemporaryDirectory() as d:
            write_experiment(d, {"v0.5": 1.0, "v0.75": 0.5, "v1.0": 0.5, "v1.0m": 0.1, "v1.1": 0.1})
            r = run("check.py", d)
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
            self.assertIn("all criteria hold", r.stdout)

    def test_missing_folder_is_a_usage_error(self):
        r = run("check.py", "/nonexistent")
        self.assertEqual(r.returncode, 2)
        self.assertEqual(len(r.stderr.strip().splitlines()), 1)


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


if __name__ == "__main__":
    unittest.main()
