#!/usr/bin/env python3
"""No link leaves the repository: every relative Markdown link of README.md, docs/*.md and results/**/README.md,
and every path a scene file's comment cites as `docs/...` or `../...`, names a file or folder inside the source
tree that exists. Usage: links_test.py SOURCE_DIR."""
import glob
import json
import os
import re
import sys

LINK = re.compile(r"\]\(([^)\s]+)\)")
CITED = re.compile(r"(?<![\w/.])((?:\.\./)+[\w./-]+|docs/[\w./-]+\.md)")


def inside(root, path):
    real = os.path.realpath(path)
    return real == root or real.startswith(root + os.sep)


def main(root):
    root = os.path.realpath(root)
    bad = []
    pages = [os.path.join(root, "README.md")] + glob.glob(os.path.join(root, "docs", "*.md")) + glob.glob(
        os.path.join(root, "results", "**", "README.md"), recursive=True)
    for page in pages:
        for target in LINK.findall(open(page).read()):
            if re.match(r"[a-z]+:", target) or target.startswith("#"):
                continue  # a URL or an anchor
            path = os.path.normpath(os.path.join(os.path.dirname(page), target.split("#")[0]))
            if not inside(root, path) or not os.path.exists(path):
                bad.append(f"{os.path.relpath(page, root)}: ({target})")
    for scene in glob.glob(os.path.join(root, "configs", "scenes", "*.json")):
        comment = json.load(open(scene)).get("comment", "")
        for target in CITED.findall(comment):
            base = root if target.startswith("docs/") else os.path.dirname(scene)
            path = os.path.normpath(os.path.join(base, target.rstrip(".")))
            if not inside(root, path) or not os.path.exists(path):
                bad.append(f"{os.path.relpath(scene, root)}: /comment: {target}")
    for b in bad:
        print(f"link outside the repository or to nothing: {b}")
    print(f"{len(pages)} pages and the scene comments: {len(bad)} bad links")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
