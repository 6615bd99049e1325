"""Reading the experiment driver's output files (runs.csv, summary.csv, costs.csv, manifest.json).

analysis/ reads only these files: it never renders and never imports the renderer.
"""
import argparse
import csv
import json
import math
import os
import sys
import zlib

from .catalog import Catalog

# The deepest nesting a result file may have (the C++ side's kMaxJsonDepth): the document is level 1.
MAX_JSON_DEPTH = 64


def _too_deep(text):
    """The JSON path of the first container nested deeper than MAX_JSON_DEPTH in `text`, else None.

    One pass over the characters, never recursing: Python's own parser recurses, and a document nested
    deeper than the interpreter's recursion limit would end in a traceback instead of one line."""
    stack = []  # per open container: [is_object, key or index of the current child]
    in_string = escaped = False
    string_start = 0
    expect_key = False
    for i, ch in enumerate(text):
        if in_string:
            if escaped:
                escaped = False
            elif ch == "\\":
                escaped = True
            elif ch == '"':
                in_string = False
                if expect_key and stack and stack[-1][0]:
                    stack[-1][1] = text[string_start + 1:i]
                    expect_key = False
        elif ch == '"':
            in_string, string_start = True, i
        elif ch in "[{":
            if len(stack) >= MAX_JSON_DEPTH:
                return "/" + "/".join(str(step) for _, step in stack)
            stack.append([ch == "{", 0])
            expect_key = ch == "{"
        elif ch in "]}":
            if stack:
                stack.pop()
            expect_key = False
        elif ch == "," and stack:
            if stack[-1][0]:
                expect_key = True
            else:
                stack[-1][1] += 1
    return None


def load_json(path):
    """A result file's JSON; malformed or too deeply nested, it raises ValueError naming the file."""
    with open(path, encoding="utf-8", errors="replace") as f:
        text = f.read()
    where = _too_deep(text)
    if where is not None:
        raise ValueError(f"{path}: {where}: expected at most {MAX_JSON_DEPTH} levels of nesting, got more")
    try:
        return json.loads(text)
    except ValueError as e:
        raise ValueError(f"{path}: expected valid JSON, got {e}") from None


def text_columns(folder):
    path = os.path.join(folder, "columns.json")
    if not os.path.isfile(path):  # a folder from before the driver wrote its schema: the built binary's
        from .catalog import text_columns_of_schema
        return text_columns_of_schema()
    columns = load_json(path)
    try:
        return {c["name"] for c in columns if c["kind"] == "text"}
    except (TypeError, KeyError):
        raise ValueError(f"{path}: expected a list of {{name, meaning, kind}}") from None


def integer_columns(folder):
    """The runs.csv columns whose values the folder's columns.json declares whole ("integer"); none for a folder
    whose schema predates that kind (its spp, trial and seed then read as they always did)."""
    path = os.path.join(folder, "columns.json")
    if not os.path.isfile(path):
        return set()
    try:
        return {c["name"] for c in load_json(path) if c["kind"] == "integer"}
    except (TypeError, KeyError):
        raise ValueError(f"{path}: expected a list of {{name, meaning, kind}}") from None


def _number(v, path, line, column):
    """A numeric field's value; ValueError naming the file, line and column unless it is a finite number."""
    try:
        x = float(v)
    except ValueError:
        x = None
    if x is None or not math.isfinite(x):
        raise ValueError(f"{path}: line {line}: column {column}: expected a finite number, got {v[:40]!r}")
    return x


def read_history(path):
    """The lines of a registration history (registrations.jsonl), [] without one; ValueError naming the file
    and line when one is not a JSON object."""
    if not os.path.isfile(path):
        return []
    lines = []
    with open(path, encoding="utf-8", errors="replace") as f:
        for n, text in enumerate(f, 1):
            if not text.strip():
                continue
            try:
                line = json.loads(text)
            except ValueError:
                line = None
            if not isinstance(line, dict):
                raise ValueError(f"{path}: line {n}: expected one JSON object per line, got something else")
            lines.append(line)
    return lines


# The columns each table must have for the analysis to read it.
REQUIRED = {"runs.csv": ("scene", "label", "algorithm", "spp", "trial", "mse"),
            "summary.csv": ("scene", "label", "algorithm", "mode"),
            "costs.csv": ("scene", "label", "algorithm")}


def read_rows(path, numeric=lambda column: False, required=()):
    """A CSV file's rows as strings, and its header; ValueError naming the file and line when a row is cut
    short or has extra fields, a column numeric(column) names holds something other than a finite number, or
    one of `required` is missing from the header (a table without rows says nothing, whatever its header)."""
    with open(path, newline="", encoding="utf-8", errors="replace") as f:
        reader = csv.DictReader(f)
        rows = []
        try:
            header = reader.fieldnames or []
            missing = [c for c in required if c not in header]
            for r in reader:
                if missing:
                    raise ValueError(f"{path}: line 1: expected the columns {', '.join(missing)} in its header, got"
                                     f" {len(header)} others (not an experiment's table, or garbled)")
                if None in r or None in r.values():
                    got = len(header) - sum(1 for v in r.values() if v is None) + len(r.get(None) or [])
                    raise ValueError(f"{path}: line {reader.line_num}: expected {len(header)} fields, got {got}"
                                     " (the file is cut short or garbled)")
                for k, v in r.items():
                    if numeric(k):
                        _number(v, path, reader.line_num, k)
                rows.append(r)
        except csv.Error as e:
            raise ValueError(f"{path}: line {reader.line_num}: expected CSV, got {e}") from None
    return rows, header


def read_table(path, text, integers=()):
    """A results table's rows (read_rows), every column but the `text` ones converted to a number: an int for
    the `integers` ones (exact, a 64-bit seed included), else a float."""
    rows, _ = read_rows(path, numeric=lambda column: column not in text,
                        required=REQUIRED.get(os.path.basename(path), ()))
    integers = set(integers)

    def whole(v):
        try:
            return int(v)
        except ValueError:
            return int(float(v))

    return [{k: v if k in text else whole(v) if k in integers else float(v) for k, v in r.items()} for r in rows]


def file_crc32(path):
    """{"bytes", "crc32"} of a file, as experiments/hash.cpp's file_record writes them."""
    crc, size = 0, 0
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            crc = zlib.crc32(block, crc)
            size += len(block)
    return {"bytes": size, "crc32": f"{crc:08x}"}


def verify_files(folder, manifest):
    """Every file the manifest records ("files") is there and is what the experiment wrote; a summary.csv or
    costs.csv it does not record (left from an earlier render) is not this render's. ValueError naming the
    file otherwise. A manifest from before the records checks nothing here."""
    records = manifest.get("files")
    if not isinstance(records, dict):
        return
    for name, record in records.items():
        path = os.path.join(folder, name)
        if not os.path.isfile(path):
            raise ValueError(f"{path}: missing (manifest.json records it)")
        if record != file_crc32(path):
            if name.endswith(".json"):
                load_json(path)  # a file that is not even JSON says so, more precisely
            raise ValueError(f"{path}: expected the file manifest.json records ({record}), got another"
                             " (changed, cut short or garbled after the experiment wrote it)")
    for name in ("summary.csv", "costs.csv"):
        if name not in records and os.path.isfile(os.path.join(folder, name)):
            raise ValueError(f"{os.path.join(folder, name)}: not written by the render manifest.json describes"
                             " (its runs are incomplete: rerun the experiment to finish them)")


class Results:
    """One experiment's outputs."""

    def __init__(self, folder):
        self.folder = folder
        for name in ("runs.csv", "summary.csv", "costs.csv"):
            if not os.path.isfile(os.path.join(folder, name)):
                raise FileNotFoundError(f"{folder}: expected {name} (a finished experiment's output folder)")
        manifest = os.path.join(folder, "manifest.json")
        self.manifest = {}
        if os.path.isfile(manifest):
            self.manifest = load_json(manifest)
            if not isinstance(self.manifest, dict):
                raise ValueError(f"{manifest}: expected an object (an experiment's manifest)")
        verify_files(folder, self.manifest)
        text = text_columns(folder)
        self.runs = read_table(os.path.join(folder, "runs.csv"), text)
        # summary.csv and costs.csv carry runs.csv's identifying text columns and numbers
        self.summary = read_table(os.path.join(folder, "summary.csv"), text)
        self.costs = read_table(os.path.join(folder, "costs.csv"), text)
        self.registrations = read_history(os.path.join(folder, "registrations.jsonl"))
        self.name = self.manifest.get("experiment", os.path.basename(os.path.normpath(folder)))
        provenance = self.manifest.get("provenance", {})
        self.revision = provenance.get("git_revision", "unknown")
        if provenance.get("git_diff"):
            # a tree with uncommitted changes: the git hash of its `git diff HEAD`
            self.revision += f" (uncommitted diff {provenance['git_diff']})"
        elif self.revision.endswith("-dirty"):
            self.revision += " (uncommitted changes, not recorded)"
        self.equal_time = bool(self.summary) and self.summary[0]["mode"] == "equal-time"
        self.time_to_error = bool(self.summary) and self.summary[0]["mode"] == "time-to-error"

    def scenes(self):
        seen = []
        for r in self.summary:
            if r["scene"] not in seen:
                seen.append(r["scene"])
        return seen

    def labels(self, scene):
        seen = []
        for r in self.summary:
            if r["scene"] == scene and r["label"] not in seen:
                seen.append(r["label"])
        return seen

    def algorithms(self):
        """The algorithms this experiment ran, in the registry's order (sorted by name)."""
        return sorted({r["algorithm"] for r in self.runs})

    def registered_algorithms(self):
        """Every algorithm registered when the experiment ran (the manifest's list), else the algorithms it ran."""
        return self.manifest.get("registered_versions") or self.algorithms()

    def algorithm_of(self, scene, label):
        for r in self.summary:
            if r["scene"] == scene and r["label"] == label:
                return r["algorithm"]
        return None

    def sampler_of(self, scene, label):
        for r in self.summary:
            if r["scene"] == scene and r["label"] == label:
                return r.get("sampler") or Catalog(self.manifest).fact("defaults", "sampler")
        return None

    def series(self, scene, label):
        """Summary rows of one (scene, label), sorted by spp (or budget)."""
        rows = [r for r in self.summary if r["scene"] == scene and r["label"] == label]
        key = "budget_s" if self.equal_time else "target_relmse" if self.time_to_error else "point_spp"
        return sorted(rows, key=lambda r: r[key])

    def label_for(self, scene, algorithm):
        """The label that runs `algorithm` in `scene`: the one named like it, else the first."""
        labels = [l for l in self.labels(scene) if self.algorithm_of(scene, l) == algorithm]
        if algorithm in labels:
            return algorithm
        return labels[0] if labels else None


def convergence_slope(rows, min_spp=4):
    """Least-squares slope of log RMSE against log spp, RMSE from the trial-mean MSE, spp >= min_spp."""
    pts = [(math.log(r["spp_mean"]), 0.5 * math.log(r["mse_mean"])) for r in rows
           if r["spp_mean"] >= min_spp and r["mse_mean"] > 0]
    if len(pts) < 2:
        return float("nan")
    n = len(pts)
    sx = sum(p[0] for p in pts)
    sy = sum(p[1] for p in pts)
    sxx = sum(p[0] * p[0] for p in pts)
    sxy = sum(p[0] * p[1] for p in pts)
    den = n * sxx - sx * sx
    return (n * sxy - sx * sy) / den if den != 0 else float("nan")


def fail(message):
    print(message, file=sys.stderr)
    sys.exit(2)


def read_image(path):
    """An image's first three channels as float32, rows x columns x 3; IOError naming the file when it cannot
    be read. Through OpenImageIO's Python binding, the library the renderer writes them with (imported here, so
    that the scripts that read only CSV files need neither it nor numpy; never through the pathlab module, which
    imports analysis/)."""
    import numpy as np
    import OpenImageIO as oiio
    img = oiio.ImageInput.open(path)
    if img is None:
        raise IOError(f"{path}: {oiio.geterror()}")
    px = img.read_image(format="float")
    img.close()
    return np.ascontiguousarray(np.asarray(px, dtype=np.float32)[..., :3])


def read_exr(path, what):
    """read_image() as float64; one line naming the file and what it was meant to be, and exit status 2, when
    it cannot be read."""
    import numpy as np
    try:
        return read_image(path).astype(np.float64)
    except IOError as e:
        fail(f"{path}: cannot read the {what} ({e})")


class ArgumentParser(argparse.ArgumentParser):
    """argparse under the rule for bad input: a usage error is one line on stderr, naming the command and what
    it expected, with exit status 2 (argparse's own prints the usage too)."""

    def error(self, message):
        fail(f"{self.prog}: {message}")


def open_results(folder, command):
    """The Results of `pathlab COMMAND DIR`; an unreadable folder exits 2 with one line."""
    try:
        return Results(folder)
    except (FileNotFoundError, KeyError, ValueError) as e:
        fail(f"pathlab {command}: {e}")