#!/usr/bin/env python3
"""The record `pathlab render` writes (FILE.json) against its table in docs/render-files.md, both ways: every key
of the records of four renders (v1.1 on the furnace; guided, which adds its iterations and its last pass; bdpt
with strategy images, which names layer files; v1.1 with adaptive sampling, which adds its spp map and its
settings) is a row of the table, and every row is a key of one of them but
`provenance.git_diff`, which a dirty build alone writes. The algorithm's and the sampler's own parameters (under
`params` and `sampler.params`) are `pathlab algorithms --params`'s and `pathlab samplers`'s, not the table's.
Usage: render_record_test.py SOURCE_DIR PATHLAB_BINARY."""
import json
import os
import re
import subprocess
import sys
import tempfile

DIRTY_ONLY = {"provenance.git_diff"}
OWN_PARAMETERS = ("params.", "sampler.params.")


def keys(node, prefix=""):
    """The dotted paths of an object's members; an array of objects adds its first element's as NAME[].KEY."""
    out = set()
    if isinstance(node, dict):
        for k, v in node.items():
            path = f"{prefix}.{k}" if prefix else k
            out.add(path)
            out |= keys(v, path)
    elif isinstance(node, list) and node and isinstance(node[0], dict):
        out |= keys(node[0], prefix + "[]")
    return out


def table(root):
    text = open(os.path.join(root, "docs/render-files.md")).read()
    block = re.search(r"<!-- render record: begin -->\n(.*?)<!-- render record: end -->", text, re.S)
    if not block:
        sys.exit("docs/render-files.md: expected the table between <!-- render record: begin --> and end -->")
    rows = [line.split("|")[1].strip() for line in block.group(1).splitlines()[2:] if line.startswith("|")]
    return {r.strip("`") for r in rows}


def main(root, binary):
    renders = [("configs/scenes/furnace.json", "v1.1", []),
               ("configs/scenes/cornell-box.json", "guided", []),
               ("configs/scenes/cornell-mirror.json", "bdpt", ["--set", "strategy_images=true"]),
               ("configs/scenes/cornell-box.json", "v1.1", ["--adaptive-mode", "cycles", "--adaptive-min-spp", "4",
                                                          "--adaptive-step", "4"])]
    found, layers = set(), 0
    with tempfile.TemporaryDirectory() as d:
        for i, (scene, algorithm, extra) in enumerate(renders):
            out = os.path.join(d, f"r{i}.exr")
            subprocess.run([binary, "render", "--scene", os.path.join(root, scene), "--algorithm", algorithm,
                            "--spp", "4", "--width", "8", "--threads", "1", "--out", out] + extra,
                           check=True, capture_output=True)
            record = json.load(open(out[:-4] + ".json"))
            found |= {k for k in keys(record) if not k.startswith(OWN_PARAMETERS)}
            layers += len(record["layers"])
    documented = table(root)
    undocumented = sorted(found - documented)
    unwritten = sorted(documented - found - DIRTY_ONLY)
    print(f"docs/render-files.md: {len(found) - len(undocumented)} of {len(found)} keys of the records documented"
          + (f"; missing: {', '.join(undocumented)}" if undocumented else ""))
    print(f"docs/render-files.md: {len(documented) - len(unwritten)} of {len(documented)} rows written by a render"
          + (f"; not written: {', '.join(unwritten)}" if unwritten else ""))
    if layers == 0:
        print("bdpt with strategy_images wrote no layer files")
    return 1 if undocumented or unwritten or layers == 0 else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2]))
