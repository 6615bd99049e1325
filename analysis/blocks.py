#!/usr/bin/python3
"""python3 -m analysis.blocks [--check] [FILE ...]: every generated block of the results READMEs (default: every
results/**/README.md), rewritten with what its command prints today. A block is
  <!-- pathlab COMMAND ARGS -->
  ...
  <!-- end of pathlab COMMAND -->
with COMMAND one of summarize, agreement, check and studies.auto_threshold, and ARGS the folder (relative to the repository) then the
options; tests/analysis/committed_results_test.py compares every block with its command's output. --check writes
nothing and exits 1 when a block differs."""
import glob
import os
import re
import subprocess
import sys

from .results import ArgumentParser

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
BLOCK = re.compile(r"(<!-- pathlab (summarize|agreement|check|studies\.auto_threshold) (.*?) -->\n)(.*?)"
                   r"(<!-- end of pathlab \2 -->)", re.S)


def printed(command, args):
    """What `pathlab COMMAND ARGS` prints (its folder taken from the repository's root)."""
    argv = args.split()
    argv[0] = os.path.join(ROOT, argv[0])
    r = subprocess.run([sys.executable, "-m", "analysis." + command, *argv], capture_output=True, text=True, cwd=ROOT)
    if r.returncode not in ((0, 1) if command in ("agreement", "check") else (0,)):
        raise SystemExit(f"pathlab {command} {args}: exit {r.returncode}: {r.stderr.strip()}")
    return r.stdout


def refreshed(text):
    return BLOCK.sub(lambda m: m.group(1) + printed(m.group(2), m.group(3)) + m.group(5), text)


def main(argv=None):
    ap = ArgumentParser(prog="python3 -m analysis.blocks", description=__doc__.splitlines()[0])
    ap.add_argument("files", nargs="*")
    ap.add_argument("--check", action="store_true", help="write nothing; exit 1 when a block is stale")
    a = ap.parse_args(argv)
    files = a.files or sorted(glob.glob(os.path.join(ROOT, "results", "**", "README.md"), recursive=True))
    stale = []
    for f in files:
        with open(f, encoding="utf-8") as fh:
            text = fh.read()
        new = refreshed(text)
        if new != text:
            stale.append(os.path.relpath(f, ROOT))
            if not a.check:
                with open(f, "w", encoding="utf-8") as fh:
                    fh.write(new)
    for f in stale:
        print(("stale: " if a.check else "rewrote: ") + f)
    return 1 if a.check and stale else 0


if __name__ == "__main__":
    sys.exit(main())
