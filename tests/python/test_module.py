"""The Python module (import pathlab) against the command line it mirrors.

Run by ctest with PYTHONPATH=BUILD/python and PATHLAB_EXE=BUILD/bin/pathlab. What is guarded:
  - every algorithm with every sampler renders bit for bit the EXR `pathlab render` writes for the same arguments;
  - the thread count changes no pixel;
  - each kind of bad argument raises pathlab.ConfigError (a ValueError) with one line naming the argument;
  - Ctrl-C (SIGINT) stops a render within 0.2 s;
  - 100 renders of 128 x 128 in one process grow the resident set by less than 5 MB;
  - docs/python.md's worked example runs from a folder outside the clone, and passes mypy --strict with the
    package's types, whose extension stub passes stubtest.
"""
import os
import signal
import subprocess
import tempfile
import threading
import time
import unittest

import numpy as np

import pathlab

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
EXE = os.environ.get("PATHLAB_EXE", os.path.join(ROOT, "build", "release", "bin", "pathlab"))
BOX = os.path.join(ROOT, "configs", "scenes", "cornell-box.json")


def resident_kib():
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    raise RuntimeError("no VmRSS in /proc/self/status")


class Registries(unittest.TestCase):
    def test_the_facts_are_the_cli_catalog(self):
        import json
        cli = json.loads(subprocess.run([EXE, "catalog", "--json"], check=True, capture_output=True, text=True).stdout)
        self.assertEqual(pathlab.catalog(), cli)
        self.assertEqual([a["name"] for a in pathlab.algorithms()], [a["name"] for a in cli["algorithms"]])
        self.assertIn({"name": "sobol", "independent": False, "independent_pixels": True,
                       "description": next(s["description"] for s in cli["samplers"] if s["name"] == "sobol")},
                      pathlab.samplers())

    def test_scenes_lists_the_folder(self):
        names = [s["name"] for s in pathlab.scenes(os.path.join(ROOT, "configs", "scenes"))]
        self.assertIn("cornell-box", names)
        self.assertEqual(names, sorted(names))

    def test_the_bundled_scenes_are_found_from_any_working_directory(self):
        here = os.getcwd()
        with tempfile.TemporaryDirectory() as elsewhere:
            os.chdir(elsewhere)
            try:
                self.assertTrue(os.path.isabs(pathlab.SCENES))
                self.assertIn("cornell-box", [s["name"] for s in pathlab.scenes()])
                scene = pathlab.Scene.load(pathlab.scene_path("veach-mis"))
                self.assertEqual(pathlab.render(scene, "v1.1", 1, width=8).image.shape[1], 8)
                with self.assertRaisesRegex(pathlab.ConfigError, "'no-such-scene': expected one of .*cornell-box"):
                    pathlab.scene_path("no-such-scene")
            finally:
                os.chdir(here)

    def test_a_scene_from_a_dict_resolves_extends(self):
        scene = pathlab.Scene.from_dict({"extends": "cornell-box.json", "film": {"width": 40, "height": 30}},
                                        os.path.join(ROOT, "configs", "scenes"))
        self.assertEqual((scene.width, scene.height), (40, 30))
        self.assertNotIn("extends", scene.describe())
        self.assertEqual(pathlab.Scene.load(BOX).describe()["shapes"], scene.describe()["shapes"])


class SameAsTheCommandLine(unittest.TestCase):
    def test_every_algorithm_and_sampler_gives_the_cli_pixels(self):
        scene = pathlab.Scene.load(BOX)
        with tempfile.TemporaryDirectory() as d:
            for a in pathlab.algorithms():
                for s in pathlab.samplers():
                    with self.subTest(algorithm=a["name"], sampler=s["name"]):
                        out = os.path.join(d, f"{a['name']}-{s['name']}.exr")
                        sets = [x for k, v in a["required"].items() for x in ("--set", f"{k}={v}")]
                        subprocess.run([EXE, "render", "--scene", BOX, "--algorithm", a["name"], "--spp", "4",
                                        "--width", "16", "--sampler", s["name"], "--seed", "3", "--out", out] + sets,
                                       check=True, capture_output=True)
                        r = pathlab.render(scene, a["name"], 4, params=a["required"], sampler=s["name"], seed=3,
                                           width=16)
                        self.assertEqual(r.image.dtype, np.float32)
                        self.assertEqual(r.image.shape, (16, 16, 3))
                        np.testing.assert_array_equal(r.image, pathlab.read_exr(out))

    def test_the_thread_count_changes_no_pixel(self):
        one = pathlab.render(BOX, "v1.1", 8, width=32, threads=1, seed=5)
        two = pathlab.render(BOX, "v1.1", 8, width=32, threads=2, seed=5)
        np.testing.assert_array_equal(one.image, two.image)
        self.assertEqual(one.stats["samples"], 32 * 32 * 8)

    def test_variance_crop_and_exr_round_trip(self):
        r = pathlab.render(BOX, "v1.1", 4, width=32, crop=[0.25, 0.75, 0.0, 0.5], variance=True)
        self.assertEqual(r.image.shape, (16, 16, 3))
        self.assertEqual(r.variance.shape, (16, 16, 3))
        self.assertTrue((r.variance >= 0).all())
        with tempfile.TemporaryDirectory() as d:
            pathlab.write_exr(os.path.join(d, "x.exr"), r.image)
            np.testing.assert_array_equal(pathlab.read_exr(os.path.join(d, "x.exr")), r.image)
            # An RGBA array is written with its alpha; read_exr gives the first three channels back.
            rgba = np.concatenate([r.image, np.full(r.image.shape[:2] + (1,), 0.5, np.float32)], axis=2)
            pathlab.write_exr(os.path.join(d, "a.exr"), rgba)
            np.testing.assert_array_equal(pathlab.read_exr(os.path.join(d, "a.exr")), r.image)
            with self.assertRaisesRegex(pathlab.ConfigError, "H x W x 3 .RGB. or H x W x 4 .RGBA. array, got H x W x 2"):
                pathlab.write_exr(os.path.join(d, "b.exr"), r.image[:, :, :2])

    def test_adaptive_sampling_gives_the_cli_pixels_and_its_spp_map(self):
        for mode in ("cycles", "two_stage"):
            with self.subTest(mode=mode), tempfile.TemporaryDirectory() as d:
                out = os.path.join(d, "a.exr")
                subprocess.run([EXE, "render", "--scene", BOX, "--algorithm", "v1.1", "--spp", "64", "--width", "16",
                                "--seed", "3", "--adaptive-mode", mode, "--adaptive-threshold", "0.05",
                                "--adaptive-min-spp", "8", "--adaptive-step", "8", "--out", out],
                               check=True, capture_output=True)
                r = pathlab.render(BOX, "v1.1", 64, width=16, seed=3,
                                   adaptive={"mode": mode, "threshold": 0.05, "min_spp": 8, "step": 8})
                np.testing.assert_array_equal(r.image, pathlab.read_exr(out))
                self.assertEqual(r.spp_map.shape, (16, 16))
                self.assertEqual(r.spp_map.dtype, np.uint32)
                np.testing.assert_array_equal(r.spp_map, pathlab.read_exr(out[:-4] + ".spp.exr")[:, :, 0])
                self.assertGreaterEqual(int(r.spp_map.min()), 8)
                self.assertLessEqual(int(r.spp_map.max()), 64)
                self.assertEqual(r.stats["adaptive"]["mode"], mode)
        self.assertIsNone(pathlab.render(BOX, "v1.1", 4, width=8).spp_map)

    def test_a_width_alone_keeps_the_scenes_aspect_ratio_as_on_the_command_line(self):
        veach = os.path.join(ROOT, "configs", "scenes", "veach-mis.json")  # 768 x 512
        self.assertEqual(pathlab.render(veach, "v1.1", 1, width=48).image.shape[:2], (32, 48))
        self.assertEqual(pathlab.render(veach, "v1.1", 1, width=48, height=48).image.shape[:2], (48, 48))
        self.assertEqual(pathlab.render(veach, "v1.1", 1, height=16).image.shape[:2], (16, 768))
        with tempfile.TemporaryDirectory() as d:
            subprocess.run([EXE, "render", "--scene", veach, "--algorithm", "v1.1", "--spp", "1", "--width", "48",
                            "--out", os.path.join(d, "v.exr")], check=True, capture_output=True)
            self.assertEqual(pathlab.read_exr(os.path.join(d, "v.exr")).shape[:2], (32, 48))

    def test_progress_switches_the_bar(self):
        import contextlib
        import io
        for progress, drawn in ((True, True), (False, False), (None, False)):  # stderr here is not a terminal
            err = io.StringIO()
            r, w = os.pipe()
            saved = os.dup(2)
            os.dup2(w, 2)
            try:
                pathlab.render(BOX, "v1.1", 4, width=16, progress=progress)
            finally:
                os.dup2(saved, 2)
                os.close(w)
                os.close(saved)
            with os.fdopen(r) as f:
                text = f.read()
            self.assertEqual("render v1.1" in text, drawn, (progress, text))
        with self.assertRaisesRegex(pathlab.ConfigError, "progress: expected True, False or None"):
            pathlab.render(BOX, "v1.1", 4, width=16, progress="yes")


class TypesAndTheWorkedExample(unittest.TestCase):
    """docs/python.md's worked example, run as a user would from a folder of their own, and the package's types."""

    def example(self, folder):
        with open(os.path.join(ROOT, "docs", "python.md")) as f:
            doc = f.read()
        start = doc.index("```python\n", doc.index("## A worked example")) + len("```python\n")
        path = os.path.join(folder, "example.py")
        with open(path, "w") as f:
            f.write(doc[start:doc.index("```", start)])
        return path

    def test_the_worked_example_runs_from_a_folder_outside_the_clone(self):
        with tempfile.TemporaryDirectory() as d:
            self.example(d)
            r = subprocess.run(["/usr/bin/python3", "example.py"], cwd=d, capture_output=True, text=True, timeout=300)
            self.assertEqual(r.returncode, 0, r.stderr)
            self.assertEqual(len([l for l in r.stdout.splitlines() if "RMSE at 64 spp" in l]), 2, r.stdout)
            self.assertTrue(os.path.isfile(os.path.join(d, "rmse.png")))

    def test_the_names_users_see(self):
        self.assertEqual(pathlab.__version__, pathlab.renderer_version)
        self.assertEqual(f"{pathlab.ConfigError.__module__}.{pathlab.ConfigError.__name__}", "pathlab.ConfigError")
        for documented in (pathlab.ConfigError, pathlab.Scene, pathlab.Scene.width, pathlab.Scene.height,
                           pathlab.Scene.load, pathlab.render, pathlab.Results.to_pandas):
            self.assertTrue((documented.__doc__ or "").strip(), documented)

    def test_the_stubs_pass_mypy_strict_and_stubtest(self):
        try:
            import mypy  # noqa: F401  (Debian's python3-mypy; ./pathlab test installs it)
        except ImportError:
            self.skipTest("mypy is not installed (python3-mypy)")
        env = dict(os.environ, MYPYPATH=os.environ.get("PYTHONPATH", ""))
        with tempfile.TemporaryDirectory() as d:
            self.example(d)
            with open(os.path.join(d, "mypy.ini"), "w") as f:
                f.write("[mypy]\nstrict = True\ncache_dir = /dev/null\n\n[mypy-matplotlib.*]\n"
                        "ignore_missing_imports = True\n")
            # The example imports pathlab from MYPYPATH, so its types are checked strictly too.
            r = subprocess.run(["/usr/bin/python3", "-m", "mypy", "--config-file", "mypy.ini", "example.py"], cwd=d,
                               env=env, capture_output=True, text=True, timeout=600)
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
            r = subprocess.run(["/usr/bin/python3", "-m", "mypy.stubtest", "pathlab._pathlab", "--allowlist",
                                os.path.join(ROOT, "python", "stubtest-allowlist.txt")], cwd=d, env=env,
                               capture_output=True, text=True, timeout=600)
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)


class BadArguments(unittest.TestCase):
    def assertRefused(self, fn, *fragments):
        with self.assertRaises(pathlab.ConfigError) as cm:
            fn()
        message = str(cm.exception)
        self.assertIsInstance(cm.exception, ValueError)
        self.assertNotIn("\n", message)
        for f in fragments:
            self.assertIn(f, message)

    def test_each_kind_of_error(self):
        scene = pathlab.Scene.load(BOX)
        self.assertRefused(lambda: pathlab.render(scene, "v1.1", "16"), "spp", "expected an integer", "'16'")
        self.assertRefused(lambda: pathlab.render(scene, "v1.1", 0), "spp", "[1, 16777216]", "got 0")
        self.assertRefused(lambda: pathlab.render(scene, "v1.1", True), "spp")
        self.assertRefused(lambda: pathlab.render(scene, "v1.1", 4, seed=-1), "seed")
        self.assertRefused(lambda: pathlab.render(scene, "v1.1", 4, width=0), "width")
        self.assertRefused(lambda: pathlab.render(scene, "v9", 4), "algorithm: unknown algorithm \"v9\"", "v1.1")
        self.assertRefused(lambda: pathlab.render(scene, "v1.1", 4, params={"bogus": 1}), "params/bogus")
        self.assertRefused(lambda: pathlab.render(scene, "v1.1", 4, params={"rr": "yes"}), "params/rr")
        self.assertRefused(lambda: pathlab.render(scene, "v1.1", 4, sampler="halton"), "unknown sampler \"halton\"")
        self.assertRefused(lambda: pathlab.render(scene, "v1.1", 4, sampler="sobol", variance=True),
                           "variance", "sobol")
        self.assertRefused(lambda: pathlab.render(scene, "v1.1", 4, crop=[0.5, 0.2, 0, 1]), "crop")
        self.assertRefused(lambda: pathlab.render(scene, "v1.1", 4, pixel_filter="gauss"), "pixel_filter")
        self.assertRefused(lambda: pathlab.render(scene, "v1.1", 16, adaptive={"mode": "fast"}), "/adaptive/mode")
        self.assertRefused(lambda: pathlab.render(scene, "v1.1", 16, adaptive={"threshold": -1}), "/adaptive/threshold")
        self.assertRefused(lambda: pathlab.render(scene, "v1.1", 16, adaptive={"step": 6}), "/adaptive/step")
        self.assertRefused(lambda: pathlab.render(scene, "v1.1", 16, adaptive={"min_spp": 32}), "/adaptive/min_spp")
        self.assertRefused(lambda: pathlab.render(scene, "v1.1", 16, adaptive={"thresold": 0.1}), "/adaptive/thresold")
        self.assertRefused(lambda: pathlab.render(scene, "v1.1", 16, adaptive=[1]), "adaptive", "expected a dict")
        self.assertRefused(lambda: pathlab.render(scene, "bdpt", 16, adaptive={}), "adaptive", "light-tracing")
        self.assertRefused(lambda: pathlab.Scene.load("/nonexistent/scene.json"), "/nonexistent/scene.json")
        self.assertRefused(lambda: pathlab.Scene.from_dict({"extends": "cornell-box.json", "film": {"width": "wide"}},
                                                           os.path.join(ROOT, "configs", "scenes")), "/film/width")
        self.assertRefused(lambda: pathlab.Scene.from_dict([1, 2], ROOT), "expected a dict")
        self.assertRefused(lambda: pathlab.run_experiment({"scenes": [BOX], "algorithms": ["v1.1"], "spp": [0]},
                                                          tempfile.mkdtemp()), "spp")
        self.assertRefused(lambda: pathlab.read_exr("/nonexistent.exr"), "/nonexistent.exr")


class NumpyArguments(unittest.TestCase):
    def test_numpy_scalars_and_arrays_are_the_numbers_and_lists_they_hold(self):
        """np.int64, np.float32, np.bool_ and arrays give the pixels of the Python values they hold."""
        scene = pathlab.Scene.load(BOX)
        plain = pathlab.render(scene, "v1.1", 4, width=16, height=16, seed=3, crop=[0.25, 0.75, 0.0, 1.0],
                               params={"rr": "throughput", "q_max": 0.5}, variance=True)
        numpy = pathlab.render(scene, "v1.1", np.int64(4), width=np.int32(16), height=np.uint16(16), seed=np.int64(3),
                               crop=np.array([0.25, 0.75, 0.0, 1.0]),
                               params={"rr": "throughput", "q_max": np.float32(0.5)}, variance=np.bool_(True))
        np.testing.assert_array_equal(plain.image, numpy.image)
        np.testing.assert_array_equal(plain.variance, numpy.variance)
        for spp in 2 ** np.arange(3):
            self.assertEqual(pathlab.render(scene, "v1.1", spp, width=8).stats["samples"], 64 * int(spp))

    def test_a_numpy_value_of_the_wrong_kind_is_still_refused(self):
        scene = pathlab.Scene.load(BOX)
        with self.assertRaises(pathlab.ConfigError) as cm:
            pathlab.render(scene, "v1.1", np.float64(4.5))
        self.assertIn("spp: expected an integer", str(cm.exception))
        self.assertIn("got 4.5", str(cm.exception))


class TooFewPoints(unittest.TestCase):
    def test_a_check_that_cannot_fit_a_slope_raises_config_error(self):
        out = tempfile.mkdtemp()
        r = pathlab.run_experiment({"scenes": [BOX], "algorithms": ["v1.1"], "spp": [1, 2, 4], "trials": 2,
                                    "resolution": 8, "reference": {"spp": 64},
                                    "check": {"expectations": {"*": [{"test": "slope", "algorithms": ["v1.1"],
                                                                      "expected": -0.5, "margin": 0.1}]}}},
                                   out, cache=os.path.join(out, "cache"), progress=False)
        with self.assertRaises(pathlab.ConfigError) as cm:
            r.check()
        self.assertIn("v1.1 RMSE slope: expected at least 3 runs", str(cm.exception))


def tiny_experiment(**extra):
    config = {"scenes": [BOX], "algorithms": ["v0.75", "v1.1"], "spp": [4, 8], "trials": 6, "resolution": 16,
              "reference": {"algorithm": "v1.1", "spp": 128},
              "check": {"expectations": {"*": [{"test": "beats", "a": "v1.1", "b": "v0.75"}]}}}
    config.update(extra)
    return config


class Experiments(unittest.TestCase):
    def test_results_and_verdicts_are_those_of_the_cli(self):
        with tempfile.TemporaryDirectory() as d:
            res = pathlab.run_experiment(tiny_experiment(), os.path.join(d, "tiny"), cache=os.path.join(d, "cache"),
                                         progress=False)
            self.assertTrue(res.complete)
            self.assertEqual(res.manifest["experiment"], "tiny")
            self.assertEqual(len(res.runs), 2 * 2 * 6)
            self.assertEqual({r["algorithm"] for r in res.runs}, {"v0.75", "v1.1"})
            self.assertIsInstance(res.runs[0]["mse"], float)
            # The types columns.json declares: ints for spp, trial, seed and the counts, str for text.
            for key in ("spp", "trial", "seed", "width", "samples"):
                self.assertIs(type(res.runs[0][key]), int, key)
            self.assertIs(type(res.runs[0]["label"]), str)
            self.assertIs(type(res.summary[0]["point_spp"]), int)
            self.assertIs(type(res.summary[0]["trials"]), int)
            self.assertIs(type(res.summary[0]["mse_mean"]), float)
            # to_pandas: a DataFrame of the rows when pandas imports (a stand-in here: pandas is not a
            # dependency), else one line saying so.
            import sys
            import types
            saved = sys.modules.get("pandas")
            try:
                sys.modules["pandas"] = None  # import fails
                with self.assertRaisesRegex(pathlab.ConfigError, "pandas cannot be imported"):
                    res.to_pandas()
                fake = types.ModuleType("pandas")
                fake.DataFrame = lambda rows, columns=None: ("frame", len(rows), columns)
                sys.modules["pandas"] = fake
                self.assertEqual(res.to_pandas(), ("frame", len(res.runs), list(res.runs[0])))
                self.assertEqual(res.to_pandas("summary")[1], len(res.summary))
                with self.assertRaisesRegex(pathlab.ConfigError, "table: expected"):
                    res.to_pandas("costs")
            finally:
                if saved is None:
                    sys.modules.pop("pandas", None)
                else:
                    sys.modules["pandas"] = saved
            self.assertEqual(len(res.summary), 2 * 2)
            verdicts = res.check()
            cli = subprocess.run([EXE, "check", res.folder, "--markdown", "--include-post-hoc"],
                                 capture_output=True, text=True).stdout
            rows = [l for l in cli.splitlines() if l.startswith("| ") and not l.startswith("| verdict")]
            self.assertEqual(len(verdicts), len(rows))
            for v, row in zip(verdicts, rows):
                self.assertEqual(row.split(" | ")[0], "| " + v.verdict)
                self.assertEqual(v.statistic, "MSE ratio")
                lo, hi = v.interval
                self.assertLessEqual(lo, v.value)
                self.assertLessEqual(v.value, hi)
                self.assertTrue(0.0 <= v.p <= 1.0)
                self.assertEqual(v.holds, v.verdict == "holds")
                self.assertEqual(v.expectation["test"], "beats")


class Interrupt(unittest.TestCase):
    def assertStopsOnSigint(self, after, call):
        """Sends SIGINT to this process `after` seconds into call(); asserts that call() raises
        KeyboardInterrupt within 0.2 s of it. Returns the seconds from the start of call() to the signal."""
        sent = []

        def interrupt():
            sent.append(time.monotonic())
            os.kill(os.getpid(), signal.SIGINT)

        timer = threading.Timer(after, interrupt)
        start = time.monotonic()
        timer.start()
        try:
            with self.assertRaises(KeyboardInterrupt):
                call()
            stopped = time.monotonic()
        finally:
            timer.cancel()
        self.assertEqual(len(sent), 1)
        self.assertLess(stopped - sent[0], 0.2, f"stopped {stopped - sent[0]:.3f} s after SIGINT")
        return sent[0] - start

    def test_ctrl_c_stops_a_render_within_0_2_s(self):
        ran = self.assertStopsOnSigint(0.5, lambda: pathlab.render(BOX, "v1.1", 1 << 16, width=128))  # minutes
        self.assertGreater(ran, 0.4)
        # the module is usable afterwards
        self.assertEqual(pathlab.render(BOX, "v1.1", 1, width=8).image.shape, (8, 8, 3))

    def test_ctrl_c_stops_an_experiment_and_leaves_no_partial_file(self):
        with tempfile.TemporaryDirectory() as d:
            out, cache = os.path.join(d, "long"), os.path.join(d, "cache")
            config = tiny_experiment(spp=[4096], trials=50, resolution=64, allow_noisy_reference=True)
            self.assertStopsOnSigint(2.0, lambda: pathlab.run_experiment(config, out, cache=cache, progress=False))
            for folder, _, files in os.walk(d):
                self.assertEqual([f for f in files if ".tmp" in f], [], folder)


class Memory(unittest.TestCase):
    def test_100_renders_grow_the_resident_set_by_less_than_5_mb(self):
        scene = pathlab.Scene.load(BOX)
        for _ in range(10):  # allocator pools, the image module, TBB's threads
            pathlab.render(scene, "v1.1", 1, width=128)
        before = resident_kib()
        for _ in range(100):
            r = pathlab.render(scene, "v1.1", 1, width=128)
            del r
        grown = resident_kib() - before
        self.assertLess(grown, 5 * 1024, f"the resident set grew by {grown} KiB")


if __name__ == "__main__":
    unittest.main()
