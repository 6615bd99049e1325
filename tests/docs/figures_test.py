"""Prose that cannot go stale: a figure quoted in README.md or a results README that comes from committed data is
written with its source beside it, in an HTML comment the rendered page does not show:

  VALUE<!-- = FILE /REGEX/ -->          REGEX's first group in FILE's text
  VALUE<!-- = FILE#/json/pointer -->    the value at that JSON pointer in FILE (a string or a number)
  VALUE<!-- = FILE:COLUMN:STAT[:K=V,...] -->
                                        STAT (min, max, mean or median) of a CSV column over the rows whose
                                        columns K equal V (numerically where both are numbers)

FILE is relative to the repository's root. A numeric VALUE holds when the source rounds to it at VALUE's
decimals (0.989 holds for 0.989192); any other VALUE must be a prefix of the source's text (a revision 1104de5
of 1104de5ca9b1). This test checks every such figure, and shows on a fixture that a figure edited by hand fails.

  python3 tests/docs/figures_test.py ROOT"""
import csv
import glob
import json
import os
import re
import statistics
import sys
import tempfile
import unittest

ROOT = os.path.abspath(sys.argv[1]) if len(sys.argv) > 1 and os.path.isdir(sys.argv[1]) else os.path.normpath(
    os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
FIGURE = re.compile(r"(\S+?)<!--\s*=\s+(.+?)\s*-->", re.S)  # a comment may wrap onto the next line
NUMBER = re.compile(r"^[-+]?\d+(\.\d+)?$")


def _as_number(text):
    try:
        return float(text)
    except (TypeError, ValueError):
        return None


def source_value(spec, root):
    """The text of the figure a source names; ValueError saying what is wrong with the source."""
    m = re.fullmatch(r"(\S+) /(.*)/", spec)
    if m:
        with open(os.path.join(root, m.group(1)), encoding="utf-8") as f:
            found = re.search(m.group(2), f.read(), re.M)
        if not found:
            raise ValueError(f"{m.group(1)}: /{m.group(2)}/ matches nothing")
        return found.group(1)
    m = re.fullmatch(r"(\S+?)#(/\S*)", spec)
    if m:
        with open(os.path.join(root, m.group(1)), encoding="utf-8") as f:
            node = json.load(f)
        for step in m.group(2).strip("/").split("/"):
            node = node[int(step)] if isinstance(node, list) else node[step]
        return str(node)
    m = re.fullmatch(r"(\S+?\.csv):(\w+):(min|max|mean|median)(?::(\S+))?", spec)
    if m:
        filters = [kv.split("=", 1) for kv in (m.group(4) or "").split(",") if kv]
        with open(os.path.join(root, m.group(1)), newline="", encoding="utf-8") as f:
            rows = list(csv.DictReader(f))

        def matches(r):
            for k, v in filters:
                a, b = _as_number(r.get(k)), _as_number(v)
                if not (a == b if a is not None and b is not None else r.get(k) == v):
                    return False
            return True
        values = [float(r[m.group(2)]) for r in rows if matches(r)]
        if not values:
            raise ValueError(f"{m.group(1)}: no row matches {m.group(4)}")
        stat = {"min": min, "max": max, "mean": statistics.mean, "median": statistics.median}[m.group(3)]
        return repr(stat(values))
    raise ValueError(f"expected FILE /REGEX/, FILE#/pointer or FILE.csv:COLUMN:STAT[:K=V,...], got {spec!r}")


def holds(value, source):
    """Whether a quoted VALUE is its source's figure (see the module's text)."""
    if NUMBER.match(value) and _as_number(source) is not None:
        decimals = len(value.split(".")[1]) if "." in value else 0
        return round(float(source), decimals) == round(float(value), decimals)
    return source.startswith(value)


def problems(markdown_files, root):
    """One line per quoted figure that is not its source's, or whose source cannot be read."""
    out = []
    for path in markdown_files:
        with open(path, encoding="utf-8") as f:
            text = f.read()
        for m in FIGURE.finditer(text):
            where = f"{os.path.relpath(path, root)}:{text.count(chr(10), 0, m.start()) + 1}"
            value = m.group(1).strip("*`([,;:.").rstrip("*`),;:")
            spec = " ".join(m.group(2).split())
            try:
                source = source_value(spec, root)
            except (OSError, ValueError, KeyError, IndexError) as e:
                out.append(f"{where}: {value}: its source cannot be read ({e})")
                continue
            if not holds(value, source):
                out.append(f"{where}: {value}: expected {source} ({spec})")
    return out


def prose_files(root):
    return [os.path.join(root, "README.md")] + sorted(
        glob.glob(os.path.join(root, "results", "**", "README.md"), recursive=True))


class FiguresTest(unittest.TestCase):
    def test_every_quoted_figure_is_its_sources(self):
        self.assertEqual(problems(prose_files(ROOT), ROOT), [])

    def test_there_are_quoted_figures(self):
        text = "".join(open(p, encoding="utf-8").read() for p in prose_files(ROOT))
        self.assertGreater(len(FIGURE.findall(text)), 5)

    def test_a_figure_edited_by_hand_fails(self):
        with tempfile.TemporaryDirectory() as d:
            with open(os.path.join(d, "bench.md"), "w") as f:
                f.write("| sobol | 1.49942 | 0.989192 |\n")
            with open(os.path.join(d, "m.json"), "w") as f:
                json.dump({"provenance": {"git_revision": "1104de5ca9b1", "renderer_version": "0.8.1"}}, f)
            with open(os.path.join(d, "runs.csv"), "w") as f:
                f.write("algorithm,budget_s,wall_s\nguided,4,3.9\nguided,4,4.1\nv1.1,4,3.0\n")
            good = ("at 0.989<!-- = bench.md /\\| sobol \\| [0-9.]+ \\| ([0-9.]+) \\|/ --> of its samples/s, "
                    "renderer 0.8.1<!-- = m.json#/provenance/renderer_version -->, revision 1104de5<!-- = "
                    "m.json#/provenance/git_revision -->, a median of 4.0<!-- = runs.csv:wall_s:median:algorithm="
                    "guided,budget_s=4 --> s\n")
            readme = os.path.join(d, "README.md")
            with open(readme, "w") as f:
                f.write(good)
            self.assertEqual(problems([readme], d), [])
            for edited in (good.replace("0.989<", "0.96<"), good.replace("0.8.1<", "0.8.0<"),
                           good.replace("1104de5<", "1b0ced2<"), good.replace("4.0<", "3.8<")):
                with open(readme, "w") as f:
                    f.write(edited)
                self.assertEqual(len(problems([readme], d)), 1, edited)


if __name__ == "__main__":
    unittest.main(argv=[sys.argv[0]])
