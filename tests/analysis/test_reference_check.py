"""analysis.studies.reference_check on synthetic images."""
import os
import sys
import tempfile
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from synthetic import ROOT, run, write_exr  # noqa: E402

sys.path.insert(0, ROOT)


class ReferenceCheckTest(unittest.TestCase):
    """analysis.studies.reference_check on an 8 x 8 image of true value 1: R1 = 1 + 0.01 p and R2 = 1 - 0.01 p (p a +-1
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
        return run("studies.reference_check", exp, "--scene", "s", "--second", os.path.join(d, "r2.exr"))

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
