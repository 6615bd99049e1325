"""Compares two experiment output folders: runs.csv, summary.csv and costs.csv must hold the same rows
with the same values in every column except the timing ones (wall and CPU seconds and what is derived
from them), which differ from run to run.

usage: compare_results.py DIR_A DIR_B    exit 0 when equal, 1 otherwise (the differences printed)
"""
import csv
import sys

TIMING = ("wall_s", "cpu_s", "mrays_per_s", "msamples_per_s", "efficiency_time")


def load(path):
    with open(path, newline="") as f:
        return list(csv.reader(f))


def compare(a_dir, b_dir):
    problems = []
    for name in ("runs.csv", "summary.csv", "costs.csv"):
        a, b = load(f"{a_dir}/{name}"), load(f"{b_dir}/{name}")
        if not a or not b or a[0] != b[0]:
            problems.append(f"{name}: the headers differ")
            continue
        if len(a) != len(b):
            problems.append(f"{name}: {len(a) - 1} rows against {len(b) - 1}")
            continue
        header = a[0]
        compared = [i for i, c in enumerate(header) if not any(t in c for t in TIMING)]
        for r, (ra, rb) in enumerate(zip(a[1:], b[1:]), start=1):
            for i in compared:
                if ra[i] != rb[i]:
                    problems.append(f"{name}: row {r}, {header[i]}: {ra[i]} against {rb[i]}")
        print(f"{name}: {len(a) - 1} rows, {len(compared)} of {len(header)} columns compared")
    return problems


if __name__ == "__main__":
    if len(sys.argv) != 3:
        print(__doc__, file=sys.stderr)
        sys.exit(2)
    found = compare(sys.argv[1], sys.argv[2])
    for p in found[:20]:
        print(p)
    sys.exit(1 if found else 0)
