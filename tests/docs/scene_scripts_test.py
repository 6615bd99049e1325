"""The scene files written by a script beside them (configs/scenes/make_*.py) are what their script writes today,
byte for byte, so that neither can be edited without the other.

  python3 tests/docs/scene_scripts_test.py ROOT"""
import os
import subprocess
import sys
import unittest

ROOT = os.path.abspath(sys.argv[1]) if len(sys.argv) > 1 and os.path.isdir(sys.argv[1]) else os.path.normpath(
    os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
SCENES = os.path.join(ROOT, "configs", "scenes")
# (script and its arguments, the file it writes)
GENERATED = [(["make_many_lights.py"], "cornell-many-lights.json"),
             (["make_many_lights.py", "1024"], "cornell-many-lights-1024.json"),
             (["make_corridor.py"], "corridor-lights.json")]


class SceneScriptsTest(unittest.TestCase):
    def test_each_generated_scene_is_its_scripts_output(self):
        for args, name in GENERATED:
            with self.subTest(scene=name):
                out = subprocess.run([sys.executable, os.path.join(SCENES, args[0]), *args[1:]], check=True,
                                     capture_output=True, text=True).stdout
                with open(os.path.join(SCENES, name)) as f:
                    self.assertEqual(out, f.read(), f"regenerate it: python3 configs/scenes/{' '.join(args)} > "
                                     f"configs/scenes/{name}")

    def test_the_corridor_is_the_many_light_regime_its_issue_asks_for(self):
        import json
        with open(os.path.join(SCENES, "corridor-lights.json")) as f:
            scene = json.load(f)
        lights = [s for s in scene["shapes"] if "emission" in s]
        self.assertGreaterEqual(len(lights), 1000)
        zs = [v[2] for s in lights for v in s["vertices"]]
        self.assertGreater(max(zs) - min(zs), 39000.0)  # spread along the 40 m


if __name__ == "__main__":
    unittest.main(argv=sys.argv[:1])
