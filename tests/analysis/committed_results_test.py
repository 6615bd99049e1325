"""The committed results regenerate from their CSV files: for every experiment folder under results/, the
check's verdicts (check.txt) and the cost tables (plots/costs.md, plots/costs.csv) that analysis/ writes today
are the committed ones, byte for byte, and so is every table a results README quotes between
`<!-- pathlab summarize ARGS -->` and `<!-- end of pathlab summarize -->` (what `pathlab summarize ARGS` prints). A change to check.py or plot.py that changes what they print is then
committed together with the regenerated files."""
import os
import subprocess
import sys
import tempfile
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
ANALYSIS = os.path.join(ROOT, "analysis")
sys.path.insert(0, ANALYSIS)
import plot  # noqa: E402
from results import Results  # noqa: E402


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


class CommittedResultsTest(unittest.TestCase):
    def test_check_txt_is_what_the_check_prints(self):
        checked = 0
        for name, folder in experiment_folders():
            committed = os.path.join(folder, "check.txt")
            if not os.path.isfile(committed):
                continue
            with self.subTest(experiment=name):
                r = subprocess.run([sys.executable, os.path.join(ANALYSIS, "check.py"), folder], capture_output=True,
                                   text=True)
                self.assertEqual(r.stdout, read(committed), f"results/{name}/check.txt: regenerate it with "
                                 f"`pathlab check results/{name} > results/{name}/check.txt`")
                checked += 1
        self.assertGreater(checked, 0)

    def test_readme_tables_are_what_summarize_prints(self):
        import re
        import glob
        block = re.compile(r"<!-- pathlab summarize (.*?) -->\n(.*?)<!-- end of pathlab summarize -->", re.S)
        checked = 0
        for readme in sorted(glob.glob(os.path.join(ROOT, "results", "**", "README.md"), recursive=True)):
            for args, text in block.findall(read(readme)):
                with self.subTest(readme=os.path.relpath(readme, ROOT), args=args):
                    argv = args.split()
                    argv[0] = os.path.join(ROOT, argv[0])
                    r = subprocess.run([sys.executable, os.path.join(ANALYSIS, "summarize.py")] + argv,
                                       capture_output=True, text=True)
                    self.assertEqual(r.returncode, 0, r.stderr)
                    self.assertEqual(r.stdout, text, f"{os.path.relpath(readme, ROOT)}: regenerate the block with"
                                     f" `pathlab summarize {args}`")
                    checked += 1
        self.assertGreater(checked, 0)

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
