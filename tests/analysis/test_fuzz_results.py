"""A fuzzer of the results files the analysis commands read (the C++ readers have tests/fuzz/results_fuzzer.cpp):
with a fixed seed, each of runs.csv, summary.csv, costs.csv, columns.json, manifest.json, registrations.jsonl and
region_means.csv of two small committed folders is mutated (cut at a random byte, bytes overwritten, a line
dropped or doubled, a field replaced by garbage), and check, plot, report, summarize and agreement run on the
copy in this process. Each must finish or exit through fail() (status 1 or 2, one line on stderr); any other
exception (a traceback) fails the test."""
import contextlib
import io
import os
import random
import shutil
import sys
import tempfile
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from synthetic import ROOT  # noqa: E402

sys.path.insert(0, ROOT)
from analysis import agreement, check, plot, report, summarize  # noqa: E402

FOLDERS = {"experiment": os.path.join(ROOT, "results", "samplers", "box256-direct"),
           "agreement": os.path.join(ROOT, "results", "agreement-veach")}
FILES = ("runs.csv", "summary.csv", "costs.csv", "columns.json", "manifest.json", "registrations.jsonl",
         "region_means.csv")
ROUNDS = 40  # mutations per (file, command)


def mutate(data, rng):
    kind = rng.randrange(5)
    if not data:
        return b"\x00garbage"
    if kind == 0:
        return data[: rng.randrange(len(data))]
    if kind == 1:
        out = bytearray(data)
        for _ in range(rng.randrange(1, 8)):
            out[rng.randrange(len(out))] = rng.randrange(256)
        return bytes(out)
    lines = data.split(b"\n")
    i = rng.randrange(len(lines))
    if kind == 2:
        del lines[i]
    elif kind == 3:
        lines.insert(i, lines[i])
    else:
        fields = lines[i].split(b",")
        fields[rng.randrange(len(fields))] = rng.choice([b"nan", b"-inf", b"x", b"", b"1e999", b'"', b"{"])
        lines[i] = b",".join(fields)
    return b"\n".join(lines)


def run(main, argv):
    """main(argv) in this process: its exit status (0 when it returns None), stdout and stderr discarded."""
    err = io.StringIO()
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
        try:
            status = main(argv)
        except SystemExit as e:
            status = e.code if isinstance(e.code, int) else 2
    return status or 0, err.getvalue()


class ResultsFuzzTest(unittest.TestCase):
    def test_mutated_results_files_give_a_status_never_a_traceback(self):
        rng = random.Random(20261224)
        commands = [("experiment", check.main, []), ("experiment", summarize.main, ["--markdown"]),
                    ("experiment", plot.main, []), ("experiment", report.main, []),
                    ("agreement", agreement.main, [])]
        tried = 0
        for which, main, extra in commands:
            source = FOLDERS[which]
            for name in FILES:
                if not os.path.isfile(os.path.join(source, name)):
                    continue
                with open(os.path.join(source, name), "rb") as f:
                    original = f.read()
                rounds = ROUNDS if main not in (plot.main, report.main) else 6
                for _ in range(rounds):
                    with tempfile.TemporaryDirectory() as d:
                        for n in FILES:
                            if os.path.isfile(os.path.join(source, n)):
                                shutil.copy(os.path.join(source, n), d)
                        with open(os.path.join(d, name), "wb") as f:
                            f.write(mutate(original, rng))
                        with self.subTest(command=main.__module__, file=name):
                            try:
                                status, err = run(main, [d, *extra])
                            except Exception as e:  # a traceback: the failure this test is for
                                self.fail(f"{main.__module__} on a mutated {name}: {type(e).__name__}: {e}")
                            self.assertIn(status, (0, 1, 2))
                            if status == 2:
                                self.assertEqual(len(err.strip().splitlines()), 1, err)
                            tried += 1
        self.assertGreater(tried, 100)


if __name__ == "__main__":
    unittest.main()
