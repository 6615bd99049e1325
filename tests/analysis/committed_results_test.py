"""The committed results regenerate from their CSV files: for every experiment folder under results/, the
check's verdicts (check.txt) and the cost tables (plots/costs.md, plots/costs.csv) that analysis/ writes today
are the committed ones, byte for byte, and so are agreement.txt and agreement.csv, and every table a results
README quotes between `<!-- pathlab summarize ARGS -->` and `<!-- end of pathlab summarize -->` (what `pathlab
summarize ARGS` prints; likewise `pathlab agreement ARGS --markdown` and `pathlab check ARGS --markdown`). Every committed result comes from a
clean revision. A change to check.py or plot.py that changes what they print is then
committed together with the regenerated files."""
import glob
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, ROOT)
from analysis import plot  # noqa: E402
from analysis.results import Results  # noqa: E402


def analysis(module, *args):
    """`python3 -m analysis.MODULE ARGS` from the repository's root, as the pathlab binary runs it."""
    return subprocess.run([sys.executable, "-m", "analysis." + module, *args], capture_output=True, text=True,
                          cwd=ROOT)


def experiment_folders():
    """Every experiment folder under results/, nested ones (results/samplers/box256) included; the reference
    cache is not one."""
    base = os.path.join(ROOT, "results")
    for folder, dirs, files in os.walk(base):
        dirs[:] = sorted(d for d in dirs if d != "cache")
        if "manifest.json" in files and "summary.csv" in files:
            yield os.path.relpath(folder, base), folder


def read(path):
    with open(path) as f:
        return f.read()


# Committed results from a tree with uncommitted changes that are still to be rendered again (each a known,
# named exception, listed in CHANGELOG.md; the test fails once one of them is clean, so the list cannot
# outlive its reason). None now.
PENDING_RERENDER = set()

# Committed results whose values the current renderer no longer reproduces (by rounding), each mapped to the
# renderer version that rendered it: known, named exceptions listed in CHANGELOG.md, to be rendered again;
# the test fails once one of them records another renderer, so the list cannot outlive its reason.
# None at present.
PENDING_NEW_RENDERER: dict[str, str] = {}


def values_of(node, key, skip=(), path=""):
    """(path, value) of every string under `key` in a manifest's nested records, the subtrees under `skip`
    left out."""
    if isinstance(node, dict):
        for k, v in node.items():
            if k in skip:
                continue
            if k == key and isinstance(v, str):
                yield path, v
            else:
                yield from values_of(v, key, skip, f"{path}/{k}")
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from values_of(v, key, skip, f"{path}[{i}]")


class CommittedResultsTest(unittest.TestCase):
    def test_check_txt_is_what_the_check_prints(self):
        checked = 0
        for name, folder in experiment_folders():
            committed = os.path.join(folder, "check.txt")
            if not os.path.isfile(committed):
                continue
            with self.subTest(experiment=name):
                r = analysis("check", folder)
                self.assertEqual(r.stdout, read(committed), f"results/{name}/check.txt: regenerate it with "
                                 f"`pathlab check results/{name} > results/{name}/check.txt`")
                checked += 1
        self.assertGreater(checked, 0)

    def test_readme_tables_are_what_the_commands_print(self):
        block = re.compile(r"<!-- pathlab (summarize|agreement|check|studies\.auto_threshold) (.*?) -->\n(.*?)"
                           r"<!-- end of pathlab \1 -->", re.S)
        checked = 0
        for readme in sorted(glob.glob(os.path.join(ROOT, "results", "**", "README.md"), recursive=True)):
            for command, args, text in block.findall(read(readme)):
                with self.subTest(readme=os.path.relpath(readme, ROOT), command=command, args=args):
                    argv = args.split()
                    argv[0] = os.path.join(ROOT, argv[0])
                    if command in ("agreement", "check"):
                        self.assertIn("--markdown", argv, "an agreement or check block is its --markdown output")
                    r = analysis(command, *argv)
                    self.assertIn(r.returncode, (0, 1) if command in ("agreement", "check") else (0,), r.stderr)
                    self.assertEqual(r.stdout, text, f"{os.path.relpath(readme, ROOT)}: regenerate the block with"
                                     f" `pathlab {command} {args}`")
                    checked += 1
        self.assertGreater(checked, 0)

    def test_agreement_txt_is_what_agreement_prints(self):
        """agreement.txt and agreement.csv are what `pathlab agreement DIR [--pair A,B]` writes today (the pair
        read from the committed text), run on a copy of the folder's inputs (a copy: the command writes
        agreement.csv)."""
        checked = 0
        for name, folder in experiment_folders():
            committed = os.path.join(folder, "agreement.txt")
            if not os.path.isfile(committed):
                continue
            with self.subTest(experiment=name), tempfile.TemporaryDirectory() as copy:
                # The inputs: the region means and the manifest, and every file the manifest records (the
                # scripts verify them).
                recorded = json.loads(read(os.path.join(folder, "manifest.json"))).get("files", {})
                for f in {"region_means.csv", "manifest.json", *recorded}:
                    shutil.copy(os.path.join(folder, f), copy)
                text = read(committed)
                pair = re.search(r"^(\S+) against (\S+), every region", text, re.M)
                argv = ["--pair", f"{pair.group(1)},{pair.group(2)}"] if pair else []
                r = analysis("agreement", copy, *argv)
                hint = f"regenerate with `pathlab agreement results/{name} {' '.join(argv)} > results/{name}/agreement.txt`"
                self.assertEqual(r.stdout, text, f"results/{name}/agreement.txt: {hint}")
                self.assertEqual(read(os.path.join(copy, "agreement.csv")), read(os.path.join(folder, "agreement.csv")),
                                 f"results/{name}/agreement.csv: {hint}")
                checked += 1
        self.assertGreater(checked, 0)

    def test_committed_results_come_from_committed_code(self):
        """Every run and reference of a committed experiment, and the committed bench, was rendered from a clean
        revision. A folder that demonstrates a deliberate change (results/agreement/before-fix) is exempt when
        its change is committed beside it as FOLDER.patch: its dirty revision is that patch by design. The
        pre-registration's own revision is not checked (it dates the expectations, not the data)."""

        checked = 0
        for name, folder in experiment_folders():
            if os.path.isfile(folder + ".patch"):
                continue
            with self.subTest(experiment=name):
                manifest = json.loads(read(os.path.join(folder, "manifest.json")))
                # The registration records date the expectations, not the data.
                found = list(values_of(manifest, "git_revision", skip=("preregistration", "registrations")))
                # A folder rendered since manifests record the analysed files also records where each rendered
                # reference came from (its revision, checked here with the rest, renderer, CPU, Embree's ISA).
                if "files" in manifest:
                    for scene, ref in (manifest.get("references") or {}).items():
                        if isinstance(ref, dict) and ref.get("key") != "analytic":
                            self.assertIn("provenance", ref, f"results/{name}: the reference of {scene} records no"
                                          " provenance")
                            for k in ("git_revision", "renderer_version", "cpu", "embree_isa", "spp"):
                                self.assertIn(k, ref["provenance"], f"results/{name}: reference of {scene}: {k}")
                self.assertTrue(found, f"results/{name}/manifest.json records no revision")
                dirty = [f"{p}: {v}" for p, v in found if v.endswith("-dirty") or v == "unknown"]
                if name in PENDING_RERENDER:
                    self.assertNotEqual(dirty, [], f"results/{name} is clean now: remove it from PENDING_RERENDER")
                    continue
                self.assertEqual(dirty, [], f"results/{name} was rendered from a tree with uncommitted changes:"
                                 " render it again from a clean revision")
                checked += 1
        for bench in glob.glob(os.path.join(ROOT, "results", "**", "bench.md"), recursive=True):
            with self.subTest(bench=os.path.relpath(bench, ROOT)):
                text = read(bench)
                self.assertIn("revision ", text)
                self.assertNotIn("-dirty", text, f"{os.path.relpath(bench, ROOT)}: bench from a dirty tree")
        self.assertGreater(checked, 0)

    def test_pending_renders_are_still_of_their_renderer(self):
        """The results the current renderer changed (PENDING_NEW_RENDERER) still record the renderer they were
        rendered by, and only it (the registration records, which date the expectations, aside)."""
        for name, version in PENDING_NEW_RENDERER.items():
            with self.subTest(experiment=name):
                manifest = json.loads(read(os.path.join(ROOT, "results", name, "manifest.json")))
                found = values_of(manifest, "renderer_version", skip=("preregistration", "registrations"))
                self.assertEqual({v for _, v in found}, {version},
                                 f"results/{name} was rendered again: remove it from PENDING_NEW_RENDERER")

    def test_cost_tables_are_what_plot_writes(self):
        checked = 0
        for name, folder in experiment_folders():
            if not os.path.isfile(os.path.join(folder, "plots", "costs.md")):
                continue
            with self.subTest(experiment=name), tempfile.TemporaryDirectory() as out:
                plot.cost_tables(Results(folder), out)
                for table in ("costs.md", "costs.csv"):
                    self.assertEqual(read(os.path.join(out, table)), read(os.path.join(folder, "plots", table)),
                                     f"results/{name}/plots/{table}: regenerate it with `pathlab plot results/{name}`")
                checked += 1
        self.assertGreater(checked, 0)


if __name__ == "__main__":
    unittest.main(verbosity=2)
