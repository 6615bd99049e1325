"""analysis.report's scene data: an adaptive run's spp map is shown beside its image, scaled to its maximum."""
import base64
import json
import os
import sys
import tempfile
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from synthetic import ROOT, write_exr  # noqa: E402

sys.path.insert(0, ROOT)


class Labels:
    def labels(self, scene):
        return ["v1.1", "adaptive"]


class SceneData(unittest.TestCase):
    def test_an_spp_map_is_shown_scaled_to_its_maximum_and_only_where_written(self):
        import numpy as np

        from analysis import report
        with tempfile.TemporaryDirectory() as d:
            images = os.path.join(d, "images", "box")
            os.makedirs(images)
            write_exr(os.path.join(images, "reference.exr"), np.full((4, 4), 0.5))
            for label in Labels().labels("box"):
                write_exr(os.path.join(images, f"{label}-spp16-trial0.exr"), np.full((4, 4), 0.4))
            spp = np.arange(16, dtype=np.float64).reshape(4, 4) * 4 + 4  # 4 to 64 samples
            write_exr(os.path.join(images, "adaptive-spp16-trial0-spp.exr"), spp)
            out = os.path.join(d, "report")
            os.makedirs(out)
            _, names = report.write_scene_data(d, Labels(), "box", 16, out)
            self.assertEqual(names, ["reference", "v1.1", "adaptive", "adaptive: samples per pixel / 64"])
            with open(os.path.join(out, "box.js")) as f:
                text = f.read()
            data = json.loads(text.splitlines()[1].split(" = ", 1)[1].rstrip(";"))
            shown = np.frombuffer(base64.b64decode(data["images"][3]), dtype=np.float32).reshape(4, 4, 3)
            np.testing.assert_allclose(shown[..., 0], spp / 64.0, rtol=1e-6)


if __name__ == "__main__":
    unittest.main()
