#!/usr/bin/env python3
"""`pathlab report DIR`: one self-contained HTML page per experiment, DIR/report.html.

It reads only the results folder (like plot and check): the CSV files, the manifest, the plots that `pathlab plot`
wrote, the check's verdicts (computed here by analysis.check's own code) and, when the experiment wrote images, the
reference and each label's EXR at one spp. Linear float data goes to DIR/report/<scene>.js as base64 float32 RGB;
the page tone-maps it for display only (sRGB with an exposure) and shows the linear values under the cursor.
Nothing is fetched over a network; the page opens from the file system.

Usage: python3 -m analysis.report DIR [--spp N]   (default: the experiment's spp nearest 16 for which images exist)
"""
import argparse
import base64
import contextlib
import html
import io
import json
import math
import os
import re
import sys

from . import check
from .results import ArgumentParser, fail, open_results, read_image

HERE = os.path.dirname(os.path.abspath(__file__))


def md_table_to_html(lines):
    rows = [[c.strip() for c in l.strip().strip("|").split("|")] for l in lines if l.strip().startswith("|")]
    rows = [r for r in rows if not all(re.fullmatch(r"-+", c) for c in r)]
    if not rows:
        return ""
    head = "".join(f"<th>{html.escape(c)}</th>" for c in rows[0])
    body = "".join("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in r) + "</tr>" for r in rows[1:])
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def costs_sections(folder):
    """The tables of plots/costs.md (costs, then efficiency), each with the paragraph above it."""
    path = os.path.join(folder, "plots", "costs.md")
    if not os.path.isfile(path):
        return []
    out, para, table = [], [], []
    for line in open(path).read().splitlines() + [""]:
        if line.strip().startswith("|"):
            table.append(line)
            continue
        if table:
            out.append((" ".join(para), table))
            para, table = [], []
        if line.strip():
            para.append(line.strip())
    return out


def filter_rows(table_lines, scene):
    """The header, the separator and the rows of one scene (first column)."""
    keep = table_lines[:2]
    keep += [l for l in table_lines[2:] if l.strip().strip("|").split("|")[0].strip() == scene]
    return keep


def check_output(folder):
    buf = io.StringIO()
    status = 0
    with contextlib.redirect_stdout(buf), contextlib.redirect_stderr(buf):
        try:
            status = check.main([folder])
        except SystemExit as e:
            status = e.code if isinstance(e.code, int) else 1
    return status, buf.getvalue()


def read_exr(path):
    px = read_image(path)
    return px.shape[1], px.shape[0], px


def image_spp(folder, res, scene, wanted):
    """The spp of the comparison: `wanted` if every label has trial 0 there, else the available one nearest 16."""
    d = os.path.join(folder, "images", scene)
    if not os.path.isdir(d):
        return None
    have = None
    for label in res.labels(scene):
        s = {int(m.group(1)) for f in os.listdir(d) for m in [re.fullmatch(re.escape(label) + r"-spp(\d+)-trial0\.exr", f)] if m}
        have = s if have is None else have & s
    if not have:
        return None
    if wanted in have:
        return wanted
    return min(have, key=lambda s: (abs(math.log2(s) - 4), s))


def write_scene_data(folder, res, scene, spp, out_dir):
    d = os.path.join(folder, "images", scene)
    names, arrays = ["reference"], [read_exr(os.path.join(d, "reference.exr"))]
    for label in res.labels(scene):
        names.append(label)
        arrays.append(read_exr(os.path.join(d, f"{label}-spp{spp}-trial0.exr")))
        # An adaptive run's spp map (the executor writes it beside the image), shown as grey scaled to its maximum.
        spp_map = os.path.join(d, f"{label}-spp{spp}-trial0-spp.exr")
        if os.path.isfile(spp_map):
            w, h, px = read_exr(spp_map)
            top = float(px.max())
            names.append(f"{label}: samples per pixel / {top:g}")
            arrays.append((w, h, (px / top if top > 0 else px).astype(px.dtype)))
    w, h = arrays[0][0], arrays[0][1]
    if any(a[0] != w or a[1] != h for a in arrays):
        fail(f"pathlab report: {d}: images of different sizes")
    data = {"scene": scene, "width": w, "height": h, "spp": spp, "names": names,
            "images": [base64.b64encode(a[2].tobytes()).decode("ascii") for a in arrays]}
    name = re.sub(r"[^A-Za-z0-9_-]", "_", scene) + ".js"
    with open(os.path.join(out_dir, name), "w") as f:
        f.write("window.PATHLAB_REPORT = window.PATHLAB_REPORT || {};\n")
        f.write(f"window.PATHLAB_REPORT[{json.dumps(scene)}] = {json.dumps(data)};\n")
    return "report/" + name, names


def machine_line(prov):
    m = prov.get("machine", {})
    if not isinstance(m, dict):
        return str(m)
    return f"{m.get('cpu', '?')}, {m.get('hardware_threads', '?')} threads, host {m.get('host', '?')}"


def positive_int(text):
    """--spp's value: a positive integer."""
    try:
        n = int(text)
    except ValueError:
        n = 0
    if n < 1:
        raise argparse.ArgumentTypeError("expected a positive integer")
    return n


def viewer_html(scene, spp, names):
    """The image viewer of one scene (report.js drives it)."""
    keys = " ".join(f"<kbd>{i + 1}</kbd> {html.escape(n)}" for i, n in enumerate(names[:9]))
    return f'''<h3>Images at {spp} spp (trial 0) against the reference</h3>
<div class="viewer" data-scene="{html.escape(scene)}">
  <div class="controls">
    <label>left <select class="pick-a"></select></label>
    <label>right <select class="pick-b"></select></label>
    <label>split <input class="split" type="range" min="0" max="1000" value="500"></label>
    <label>exposure <input class="exposure" type="range" min="-80" max="80" value="0"> <span class="ev">0.0</span> EV</label>
    <label><input class="error" type="checkbox"> error map</label>
    <select class="metric"><option value="se">squared error</option><option value="rel">relMSE</option></select>
    <button class="reset">fit</button>
  </div>
  <canvas class="view" width="640" height="400" tabindex="0"></canvas>
  <div class="colorbar"><canvas width="256" height="12"></canvas><span class="lo"></span><span class="hi"></span></div>
  <div class="pixel-info">hover a pixel</div>
  <p class="keys">Keys: {keys} pick the left image (shift: the right); <kbd>e</kbd> error map; <kbd>+</kbd>/<kbd>-</kbd>
  exposure; <kbd>f</kbd> fit. Wheel zooms, drag pans (both sides together).</p>
</div>'''


def scene_section(folder, res, si, scene, costs, check_text, wanted):
    """One scene's section of the page (its plots, cost tables, check lines and viewer), and the script of its
    images (None without them)."""
    parts = [f'<section class="scene" id="scene-{si}" data-scene="{html.escape(scene)}"><h2>{html.escape(scene)}</h2>']
    plots = [p for p in (f"{scene}-rmse-spp.png", f"{scene}-time.png", f"{scene}-time-to-error.png")
             if os.path.isfile(os.path.join(folder, "plots", p))]
    if plots:
        parts.append('<div class="plots">' + "".join(
            f'<img src="plots/{html.escape(p)}" alt="{html.escape(p)}">' for p in plots) + "</div>")
    for para, table in costs:
        rows = filter_rows(table, scene)
        if len(rows) > 2:
            parts.append(f'<p class="note">{html.escape(para)}</p>' + md_table_to_html(rows))
    # The check's lines about this scene: its expectations, findings and drift lines all name it first.
    lines = [l for l in check_text.splitlines() if re.search(r"(^|\s)" + re.escape(scene) + r"[ :]", l)]
    if lines:
        parts.append("<h3>Check</h3><pre class=\"check\">" + html.escape("\n".join(lines)) + "</pre>")
    spp = image_spp(folder, res, scene, wanted)
    script = None
    if spp is not None and os.path.isfile(os.path.join(folder, "images", scene, "reference.exr")):
        script, names = write_scene_data(folder, res, scene, spp, os.path.join(folder, "report"))
        parts.append(viewer_html(scene, spp, names))
    else:
        parts.append('<p class="note">No images: run the experiment with <code>"write_images": true</code>.</p>')
    parts.append("</section>")
    return "\n".join(parts), script


def page_html(res, status, check_text, nav, sections, scripts):
    """The whole page: the header (revision, machine, the check's verdict), the config, the check's output, the
    scenes' sections and the scripts."""
    man = res.manifest
    prov = man.get("provenance", {})
    config = json.dumps(man.get("config", {}), indent=1)
    verdict = "passed" if status == 0 else "failed"
    # The check's summary line: how many confirmatory and post hoc expectations hold.
    m = re.search(r"^pathlab check: (confirmatory: [^(]*)", check_text, re.M)
    split = m.group(1).strip() if m else "no confirmatory expectation"
    m = re.search(r"family-wise alpha = ([0-9.eE-]+)", check_text)
    alpha = m.group(1) if m else "?"
    return f'''<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>pathlab report: {html.escape(res.name)}</title>
<style>{open(os.path.join(HERE, "report.css")).read()}</style>
</head><body>
<header><h1>pathlab report: {html.escape(res.name)}</h1>
<p>revision <code>{html.escape(res.revision)}</code>,
machine {html.escape(machine_line(prov))}, {html.escape(str(prov.get("time_utc", "")))},
renderer {html.escape(str(prov.get("renderer_version", "")))};
regression check <b class="verdict {verdict}">{verdict}</b> (paired exact tests, Holm, family-wise alpha = {alpha};
{html.escape(split)}).</p>
<nav>{" ".join(nav)}</nav></header>
<details><summary>Experiment config</summary><pre>{html.escape(config)}</pre></details>
<details><summary>Check output</summary><pre>{html.escape(check_text)}</pre></details>
{"".join(sections)}
{"".join(f'<script src="{html.escape(s)}"></script>' for s in scripts)}
<script>{open(os.path.join(HERE, "report.js")).read()}</script>
</body></html>
'''


def main(argv=None):
    ap = ArgumentParser(prog="pathlab report", description="One self-contained HTML page per experiment.")
    ap.add_argument("dir", help="an experiment's output folder (the page is DIR/report.html)")
    ap.add_argument("--spp", type=positive_int, default=16,
                    help="the spp whose images the page shows (the experiment's nearest with images)")
    a = ap.parse_args(argv)
    folder = a.dir
    res = open_results(folder, "report")
    os.makedirs(os.path.join(folder, "report"), exist_ok=True)
    status, check_text = check_output(folder)
    costs = costs_sections(folder)
    sections, scripts, nav = [], [], []
    for si, scene in enumerate(res.scenes()):
        nav.append(f'<a href="#scene-{si}">{html.escape(scene)}</a>')
        section, script = scene_section(folder, res, si, scene, costs, check_text, a.spp)
        sections.append(section)
        if script is not None:
            scripts.append(script)
    page = page_html(res, status, check_text, nav, sections, scripts)
    path = os.path.join(folder, "report.html")
    with open(path + ".tmp", "w") as f:
        f.write(page)
    os.replace(path + ".tmp", path)
    print(f"report: {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
