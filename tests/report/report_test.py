#!/usr/bin/env python3
"""The report page in a real headless Chromium (Debian's), driven over its DevTools protocol.

Usage: report_test.py PATHLAB_BINARY RESULTS_DIR SCREENSHOT_DIR

Writes RESULTS_DIR/report.html with `pathlab plot` and `pathlab report`, opens it from the file system and asserts:
a folder without results gives one line and exit status 2; every scene's section is there; no console error or uncaught exception occurs; pressing a number key changes the
left image and moving the split slider changes which image is shown; hovering a pixel shows its linear value
exactly as the EXR holds it (float32); at 480 px wide nothing overflows the window. It prints how long the page
took to be ready and saves screenshots (the top, the first viewer, the hovered pixel at 1280 x 800; 480 x 800) under
SCREENSHOT_DIR. Exit 0 when all hold.
Needs chromium, python3-websocket, python3-numpy and python3-openimageio (the launcher installs them).
"""
import base64
import csv
import json
import os
import shutil
import struct
import subprocess
import sys
import tempfile
import time
import urllib.request

import numpy as np
import OpenImageIO as oiio
import websocket


class Page:
    def __init__(self, url):
        self.ws = websocket.create_connection(url, timeout=60, suppress_origin=True)
        self.next_id = 0
        self.events = []

    def call(self, method, **params):
        self.next_id += 1
        my = self.next_id
        self.ws.send(json.dumps({"id": my, "method": method, "params": params}))
        while True:
            msg = json.loads(self.ws.recv())
            if msg.get("id") == my:
                if "error" in msg:
                    raise RuntimeError(f"{method}: {msg['error']}")
                return msg.get("result", {})
            self.events.append(msg)

    def eval(self, expr):
        r = self.call("Runtime.evaluate", expression=expr, returnByValue=True, awaitPromise=True)
        if "exceptionDetails" in r:
            raise RuntimeError(f"{expr}: {r['exceptionDetails']}")
        return r["result"].get("value")

    def wait_for(self, expr, timeout=30.0):
        t0 = time.time()
        while time.time() - t0 < timeout:
            if self.eval(expr):
                return time.time() - t0
            time.sleep(0.02)
        raise AssertionError(f"timed out waiting for {expr}")

    def key(self, code, key, vk, shift=False):
        mods = 8 if shift else 0
        for t in ("keyDown", "keyUp"):
            self.call("Input.dispatchKeyEvent", type=t, code=code, key=key, windowsVirtualKeyCode=vk, modifiers=mods)

    def mouse(self, kind, x, y, buttons=0, button="none"):
        self.call("Input.dispatchMouseEvent", type=kind, x=x, y=y, buttons=buttons, button=button, clickCount=1)

    def screenshot(self, path):
        png = self.call("Page.captureScreenshot", format="png")["data"]
        with open(path, "wb") as f:
            f.write(base64.b64decode(png))


def start_chromium(profile, width, height):
    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    if not exe:
        sys.exit("report_test: chromium not found (apt-get install chromium)")
    proc = subprocess.Popen([exe, "--headless=new", "--no-sandbox", "--disable-gpu", "--no-first-run",
                             "--remote-debugging-port=0", "--remote-allow-origins=*", f"--user-data-dir={profile}",
                             f"--window-size={width},{height}", "about:blank"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    port_file = os.path.join(profile, "DevToolsActivePort")
    for _ in range(600):
        if os.path.isfile(port_file) and open(port_file).read().strip():
            break
        time.sleep(0.05)
    port = int(open(port_file).read().split()[0])
    for _ in range(100):
        try:
            targets = json.load(urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list"))
            pages = [t for t in targets if t.get("type") == "page"]
            if pages:
                return proc, pages[0]["webSocketDebuggerUrl"]
        except OSError:
            pass
        time.sleep(0.05)
    raise RuntimeError("no page target")


def read_exr(path):
    img = oiio.ImageInput.open(path)
    a = np.asarray(img.read_image(format="float"), dtype=np.float32)[..., :3]
    img.close()
    return a


def main(argv):
    binary, results, shots = argv[1], os.path.abspath(argv[2]), os.path.abspath(argv[3])
    os.makedirs(shots, exist_ok=True)
    subprocess.run([binary, "plot", results], check=True, stdout=subprocess.DEVNULL)
    subprocess.run([binary, "report", results], check=True, stdout=subprocess.DEVNULL)
    with open(os.path.join(results, "summary.csv")) as f:
        scenes = list(dict.fromkeys(r["scene"] for r in csv.DictReader(f)))
    failures = []

    def check(ok, what):
        print(("ok    " if ok else "FAIL  ") + what)
        if not ok:
            failures.append(what)

    # Bad input: a folder without results gives one line and exit status 2.
    empty = tempfile.mkdtemp(prefix="pathlab-report-empty-")
    bad = subprocess.run([binary, "report", empty], capture_output=True, text=True)
    lines = (bad.stdout + bad.stderr).strip().splitlines()
    check(bad.returncode == 2 and len(lines) == 1, f"report on a folder without results: exit {bad.returncode}, {lines}")
    shutil.rmtree(empty, ignore_errors=True)

    profile = tempfile.mkdtemp(prefix="pathlab-chromium-")
    proc, url = start_chromium(profile, 1280, 800)
    try:
        page = Page(url)
        for d in ("Runtime.enable", "Log.enable", "Page.enable"):
            page.call(d)
        page.call("Emulation.setDeviceMetricsOverride", width=1280, height=800, deviceScaleFactor=1, mobile=False)
        t0 = time.time()
        page.call("Page.navigate", url="file://" + os.path.join(results, "report.html"))
        page.wait_for("window.PATHLAB_READY === true")
        ready = time.time() - t0
        print(f"report ready {ready:.2f} s after navigation ({len(scenes)} scenes)")

        page.screenshot(os.path.join(shots, "report-top-1280x800.png"))
        page.eval("document.querySelector('.viewer').scrollIntoView({block: 'start'})")
        page.screenshot(os.path.join(shots, "report-viewer-1280x800.png"))
        shown = page.eval("Array.from(document.querySelectorAll('section.scene')).map(s => s.dataset.scene)")
        check(shown == scenes, f"every scene has its section: {shown}")

        v = "document.querySelector('.viewer')"
        names = page.eval(f"window.PATHLAB_REPORT[{v}.dataset.scene].names")
        canvas_sum = f"(() => {{ const c = {v}.querySelector('canvas.view'); const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data; let s = 0; for (let i = 0; i < d.length; i += 7) s = (s * 31 + d[i]) % 1000000007; return s; }})()"
        a0, pix0 = page.eval(f"{v}.dataset.a"), page.eval(canvas_sum)
        page.key("Digit1", "1", 49)
        a1, pix1 = page.eval(f"{v}.dataset.a"), page.eval(canvas_sum)
        check(a0 != names[0] and a1 == names[0] and pix0 != pix1, f"number key 1 shows {names[0]} (was {a0}) and redraws")
        page.key("Digit2", "2", 50)

        # Drag the split slider from its middle to its right end: the centre then shows the left image.
        page.eval(f"{v}.querySelector('.split').scrollIntoView({{block: 'center'}})")
        r = page.eval(f"(() => {{ const b = {v}.querySelector('.split').getBoundingClientRect(); return [b.left, b.top, b.width, b.height]; }})()")
        before = page.eval(f"{v}.dataset.shown")
        y = r[1] + r[3] / 2
        page.mouse("mousePressed", r[0] + r[2] / 2, y, buttons=1, button="left")
        page.mouse("mouseMoved", r[0] + r[2] * 0.75, y, buttons=1, button="left")
        page.mouse("mouseMoved", r[0] + r[2] + 20, y, buttons=1, button="left")
        page.mouse("mouseReleased", r[0] + r[2] + 20, y, buttons=0, button="left")
        after = page.eval(f"{v}.dataset.shown")
        check(before == names[0] and after == names[1], f"moving the slider shows {after} instead of {before}")

        # Hover a known pixel of the fitted view and compare the linear value shown with the EXR's.
        data = page.eval(f"(() => {{ const d = window.PATHLAB_REPORT[{v}.dataset.scene]; return [d.scene, d.width, d.height, d.spp]; }})()")
        scene, w, h, spp = data
        page.eval(f"{v}.querySelector('canvas.view').scrollIntoView({{block: 'center'}})")
        page.key("KeyF", "f", 70)
        ix, iy = w // 3, h // 2
        c = page.eval(f"(() => {{ const c = {v}.querySelector('canvas.view'); const b = c.getBoundingClientRect(); return [b.left, b.top, b.width, b.height, c.width, c.height]; }})()")
        s = min(c[4] / w, c[5] / h)
        tx, ty = (c[4] - s * w) / 2, (c[5] - s * h) / 2
        cx, cy = tx + (ix + 0.5) * s, ty + (iy + 0.5) * s
        page.mouse("mouseMoved", c[0] + cx * c[2] / c[4], c[1] + cy * c[3] / c[5])
        got_pixel = page.eval(f"{v}.dataset.pixel")
        got = [float(x) for x in page.eval(f"{v}.dataset.value").split()]
        exr = read_exr(os.path.join(results, "images", scene, f"{names[1]}-spp{spp}-trial0.exr"))[iy, ix]
        same = all(struct.pack("f", g) == struct.pack("f", float(e)) for g, e in zip(got, exr))
        check(got_pixel == f"{ix},{iy}" and same,
              f"hovering pixel ({ix}, {iy}) of {names[1]} shows {got} (EXR {list(map(float, exr))}, pixel {got_pixel})")

        page.screenshot(os.path.join(shots, "report-hover-1280x800.png"))
        page.call("Emulation.setDeviceMetricsOverride", width=480, height=800, deviceScaleFactor=1, mobile=False)
        time.sleep(0.2)
        overflow = page.eval("document.documentElement.scrollWidth - window.innerWidth")
        check(overflow <= 0, f"at 480 px wide nothing overflows the window ({overflow} px)")
        page.screenshot(os.path.join(shots, "report-480x800.png"))

        errors = [e for e in page.events if e.get("method") == "Runtime.exceptionThrown"
                  or (e.get("method") == "Runtime.consoleAPICalled" and e["params"].get("type") == "error")
                  or (e.get("method") == "Log.entryAdded" and e["params"]["entry"].get("level") == "error")]
        check(not errors, f"no console error ({len(errors)}: {json.dumps(errors)[:400]})")
    finally:
        proc.terminate()
        proc.wait(timeout=10)
        shutil.rmtree(profile, ignore_errors=True)
    print(f"screenshots in {shots}")
    if failures:
        print(f"report_test: {len(failures)} failed")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
