"""Results files are inputs too (analysis.results): every analysis command gives one line naming the file and
exit status 2, never a traceback, when a file it reads is cut short, garbled, or not the one the manifest
records."""
import json
import os
import shutil
import sys
import tempfile
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from synthetic import PY, ROOT  # noqa: E402

import subprocess  # noqa: E402

sys.path.insert(0, ROOT)
from analysis import results  # noqa: E402

# A small committed experiment, copied (its inputs only) for each case.
SOURCE = os.path.join(ROOT, "results", "samplers", "box256-direct")
COMMANDS = (["check"], ["plot"], ["report"], ["summarize", "--markdown"])


def analysis(module, *args):
    return subprocess.run([PY, "-m", "analysis." + module, *args], capture_output=True, text=True, cwd=ROOT)


class ResultsFilesTest(unittest.TestCase):
    def copy(self):
        folder = tempfile.mkdtemp()
        self.addCleanup(shutil.rmtree, folder)
        for name in ("runs.csv", "summary.csv", "costs.csv", "columns.json", "manifest.json"):
            if os.path.isfile(os.path.join(SOURCE, name)):
                shutil.copy(os.path.join(SOURCE, name), folder)
        return folder

    def assert_one_line(self, folder, needle):
        for command in COMMANDS:
            with self.subTest(command=command[0]):
                r = analysis(command[0], folder, *command[1:])
                self.assertEqual(r.returncode, 2, r.stderr)
                self.assertNotIn("Traceback", r.stderr)
                self.assertEqual(len(r.stderr.strip().splitlines()), 1, r.stderr)
                self.assertIn(needle, r.stderr)

    def test_a_runs_csv_cut_short(self):
        folder = self.copy()
        path = os.path.join(folder, "runs.csv")
        with open(path) as f:
            text = f.read()
        with open(path, "w") as f:
            f.write(text[: len(text) // 2])
        self.assert_one_line(folder, "runs.csv: line ")

    def test_a_region_means_csv_cut_short(self):
        """agreement reads region_means.csv: cut short, it too gives one line and exit status 2."""
        folder = tempfile.mkdtemp()
        self.addCleanup(shutil.rmtree, folder)
        source = os.path.join(ROOT, "results", "agreement-veach")
        for name in ("region_means.csv", "manifest.json"):
            shutil.copy(os.path.join(source, name), folder)
        path = os.path.join(folder, "region_means.csv")
        with open(path) as f:
            text = f.read()
        with open(path, "w") as f:
            f.write(text[: len(text) // 3])
        r = analysis("agreement", folder)
        self.assertEqual(r.returncode, 2, r.stderr)
        self.assertNotIn("Traceback", r.stderr)
        self.assertEqual(len(r.stderr.strip().splitlines()), 1, r.stderr)
        self.assertIn("region_means.csv: line ", r.stderr)

    def test_a_runs_csv_of_garbage(self):
        folder = self.copy()
        with open(os.path.join(folder, "runs.csv"), "w") as f:
            f.write("q29tcGxldGUgZ2FyYmFnZQ==\nzzzz\n")
        self.assert_one_line(folder, "runs.csv: line 1: expected the columns")

    def test_a_number_that_is_not_one(self):
        folder = self.copy()
        path = os.path.join(folder, "runs.csv")
        with open(path) as f:
            lines = f.read().splitlines()
        header = lines[0].split(",")
        row = lines[1].split(",")
        row[header.index("mse")] = "lots"
        lines[1] = ",".join(row)
        with open(path, "w") as f:
            f.write("\n".join(lines) + "\n")
        self.assert_one_line(folder, "column mse: expected a finite number, got 'lots'")

    def test_a_file_that_is_not_the_one_the_manifest_records(self):
        """A manifest that records its files ("files": bytes and CRC-32, as the driver writes them) catches a
        summary.csv edited by hand, and one left from an earlier render."""
        folder = self.copy()
        manifest_path = os.path.join(folder, "manifest.json")
        with open(manifest_path) as f:
            manifest = json.load(f)
        manifest["files"] = {n: results.file_crc32(os.path.join(folder, n))
                             for n in ("runs.csv", "columns.json", "summary.csv", "costs.csv")}
        with open(manifest_path, "w") as f:
            json.dump(manifest, f)
        self.assertEqual(analysis("summarize", folder, "--markdown").returncode, 0)
        with open(os.path.join(folder, "summary.csv"), "a") as f:
            f.write("\n")
        self.assert_one_line(folder, "summary.csv: expected the file manifest.json records")
        del manifest["files"]["summary.csv"]
        with open(manifest_path, "w") as f:
            json.dump(manifest, f)
        self.assert_one_line(folder, "summary.csv: not written by the render manifest.json describes")

    def test_the_checksum_is_zlibs_crc32(self):
        """CRC-32 of "123456789" is cbf43926 (the check value of IEEE 802.3's CRC), as hash.cpp computes it."""
        with tempfile.NamedTemporaryFile("wb", delete=False) as f:
            f.write(b"123456789")
        self.addCleanup(os.remove, f.name)
        self.assertEqual(results.file_crc32(f.name), {"bytes": 9, "crc32": "cbf43926"})


if __name__ == "__main__":
    unittest.main()
