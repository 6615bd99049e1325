"""analysis.studies.error_share on synthetic images."""
import os
import sys
import tempfile
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from synthetic import ROOT, run, write_exr  # noqa: E402

sys.path.insert(0, ROOT)


class ErrorShareTest(unittest.TestCase):
    """analysis.studies.error_share: an 8 x 8 image with 16 mirror pixels, one light pixel, one pixel that sees nothing and 46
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
            r = run("studies.error_share", d, "--scene", "s")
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
            r = run("studies.error_share", d, "--scene", "s")
            self.assertEqual(r.returncode, 2)
            self.assertIn("mirrors-black.exr: expected the mask render", r.stderr)
            self.assertEqual(len(r.stderr.strip().splitlines()), 1, r.stderr)


if __name__ == "__main__":
    unittest.main()
