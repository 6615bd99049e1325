// The image viewer of pathlab's report pages: per scene, the reference and each label's linear RGB image
// (window.PATHLAB_REPORT[scene], base64 float32), shown split between a left and a right image with one
// zoom and pan, an exposure, and a false-colour map of the per-pixel error against the reference.
// Tone mapping is for display only; the numbers under the cursor are the linear values.
"use strict";
(function () {
  const VIRIDIS = [[68, 1, 84], [59, 82, 139], [33, 145, 140], [94, 201, 98], [253, 231, 37]];

  function decode(b64, n) {
    const bin = atob(b64);
    const bytes = new Uint8Array(bin.length);
    for (let i = 0; i < bin.length; ++i) bytes[i] = bin.charCodeAt(i);
    const f = new Float32Array(bytes.buffer);
    if (f.length !== n) throw new Error("image data of " + f.length + " values, expected " + n);
    return f;
  }
  function srgb(x) {
    x = x <= 0 ? 0 : x >= 1 ? 1 : x;
    return 255 * (x <= 0.0031308 ? 12.92 * x : 1.055 * Math.pow(x, 1 / 2.4) - 0.055);
  }
  function colormap(t) {
    t = Math.min(1, Math.max(0, t)) * (VIRIDIS.length - 1);
    const i = Math.min(VIRIDIS.length - 2, Math.floor(t)), u = t - i;
    return VIRIDIS[i].map((c, k) => c + u * (VIRIDIS[i + 1][k] - c));
  }
  function fmt(v) { return Number(v).toPrecision(9); }

  function Viewer(root, data) {
    const w = data.width, h = data.height, n = 3 * w * h;
    const images = data.images.map((b) => decode(b, n));
    const names = data.names;
    const canvas = root.querySelector("canvas.view"), ctx = canvas.getContext("2d");
    const pickA = root.querySelector(".pick-a"), pickB = root.querySelector(".pick-b");
    const split = root.querySelector(".split"), exposure = root.querySelector(".exposure");
    const errorBox = root.querySelector(".error"), metric = root.querySelector(".metric");
    const info = root.querySelector(".pixel-info"), ev = root.querySelector(".ev");
    const bar = root.querySelector(".colorbar canvas"), lo = root.querySelector(".colorbar .lo"), hi = root.querySelector(".colorbar .hi");
    for (const sel of [pickA, pickB])
      names.forEach((nm, i) => { const o = document.createElement("option"); o.value = i; o.textContent = (i + 1) + ": " + nm; sel.appendChild(o); });
    const state = { a: names.length - 1, b: 0, s: 1, tx: 0, ty: 0 };  // the last label against the reference
    pickA.value = state.a; pickB.value = state.b;

    function errorOf(img, p) {
      let e = 0;
      for (let c = 0; c < 3; ++c) {
        const x = img[3 * p + c], r = images[0][3 * p + c], d = x - r;
        e += metric.value === "rel" ? (d * d) / ((r + 0.01) * (r + 0.01)) : d * d;
      }
      return e / 3;
    }
    let range = [0, 1];
    function errorRange() {
      let mx = 0;
      for (const k of [state.a, state.b]) for (let p = 0; p < w * h; ++p) mx = Math.max(mx, errorOf(images[k], p));
      const top = mx > 0 ? Math.log10(mx) : 0;
      range = [top - 4, top];
      lo.textContent = "1e" + range[0].toFixed(1); hi.textContent = "1e" + range[1].toFixed(1) + (metric.value === "rel" ? " relMSE" : " squared error");
      const bctx = bar.getContext("2d");
      for (let x = 0; x < bar.width; ++x) { const c = colormap(x / (bar.width - 1)); bctx.fillStyle = `rgb(${c[0]},${c[1]},${c[2]})`; bctx.fillRect(x, 0, 1, bar.height); }
    }
    function fit() {
      state.s = Math.min(canvas.width / w, canvas.height / h);
      state.tx = (canvas.width - state.s * w) / 2; state.ty = (canvas.height - state.s * h) / 2;
    }
    function imageAt(cx) { return cx < (split.value / 1000) * canvas.width ? state.a : state.b; }
    function draw() {
      const W = canvas.width, H = canvas.height, out = ctx.createImageData(W, H), px = out.data;
      const scale = Math.pow(2, exposure.value / 10), err = errorBox.checked;
      const cut = (split.value / 1000) * W;
      for (let y = 0; y < H; ++y) {
        const iy = Math.floor((y + 0.5 - state.ty) / state.s);
        for (let x = 0; x < W; ++x) {
          const o = 4 * (y * W + x), ix = Math.floor((x + 0.5 - state.tx) / state.s);
          if (ix < 0 || iy < 0 || ix >= w || iy >= h) { px[o] = px[o + 1] = px[o + 2] = 17; px[o + 3] = 255; continue; }
          const img = images[x < cut ? state.a : state.b], p = iy * w + ix;
          if (err) {
            const e = errorOf(img, p), c = colormap(e > 0 ? (Math.log10(e) - range[0]) / (range[1] - range[0]) : 0);
            px[o] = c[0]; px[o + 1] = c[1]; px[o + 2] = c[2];
          } else {
            px[o] = srgb(img[3 * p] * scale); px[o + 1] = srgb(img[3 * p + 1] * scale); px[o + 2] = srgb(img[3 * p + 2] * scale);
          }
          px[o + 3] = 255;
        }
        const c = Math.floor(cut); if (c >= 0 && c < W) { const o = 4 * (y * W + c); px[o] = px[o + 1] = px[o + 2] = 255; }
      }
      ctx.putImageData(out, 0, 0);
      root.dataset.a = names[state.a]; root.dataset.b = names[state.b];
      root.dataset.shown = names[imageAt(W / 2)];
      ev.textContent = (exposure.value / 10).toFixed(1);
      root.classList.toggle("show-error", err);
    }
    function toCanvas(e) {
      const r = canvas.getBoundingClientRect();
      return [(e.clientX - r.left) * (canvas.width / r.width), (e.clientY - r.top) * (canvas.height / r.height)];
    }
    function showPixel(cx, cy) {
      const ix = Math.floor((cx - state.tx) / state.s), iy = Math.floor((cy - state.ty) / state.s);
      if (ix < 0 || iy < 0 || ix >= w || iy >= h) { info.textContent = "outside the image"; return; }
      const p = iy * w + ix, k = imageAt(cx);
      const line = (i) => names[i] + ": " + [0, 1, 2].map((c) => fmt(images[i][3 * p + c])).join(" ");
      info.textContent = `pixel (${ix}, ${iy}), linear RGB\nshown ${line(k)}\nreference ${[0, 1, 2].map((c) => fmt(images[0][3 * p + c])).join(" ")}  ` +
        `error ${fmt(errorOf(images[k], p))}`;
      root.dataset.pixel = ix + "," + iy; root.dataset.value = [0, 1, 2].map((c) => fmt(images[k][3 * p + c])).join(" ");
    }
    let drag = null;
    canvas.addEventListener("mousedown", (e) => { drag = toCanvas(e); });
    window.addEventListener("mouseup", () => { drag = null; });
    canvas.addEventListener("mousemove", (e) => {
      Viewer.active = api;
      const [cx, cy] = toCanvas(e);
      if (drag && e.buttons) { state.tx += cx - drag[0]; state.ty += cy - drag[1]; drag = [cx, cy]; draw(); }
      showPixel(cx, cy);
    });
    canvas.addEventListener("wheel", (e) => {
      e.preventDefault();
      const [cx, cy] = toCanvas(e), f = e.deltaY < 0 ? 1.25 : 0.8;
      state.tx = cx - f * (cx - state.tx); state.ty = cy - f * (cy - state.ty); state.s *= f; draw();
    }, { passive: false });
    pickA.addEventListener("change", () => { state.a = +pickA.value; errorRange(); draw(); });
    pickB.addEventListener("change", () => { state.b = +pickB.value; errorRange(); draw(); });
    for (const el of [split, exposure, errorBox]) el.addEventListener("input", draw);
    metric.addEventListener("change", () => { errorRange(); draw(); });
    root.querySelector(".reset").addEventListener("click", () => { fit(); draw(); });
    const api = {
      key(e) {
        const m = /^Digit([1-9])$/.exec(e.code);
        if (m && +m[1] <= names.length) {
          if (e.shiftKey) { state.b = +m[1] - 1; pickB.value = state.b; } else { state.a = +m[1] - 1; pickA.value = state.a; }
          errorRange(); draw(); return true;
        }
        if (e.key === "e") { errorBox.checked = !errorBox.checked; draw(); return true; }
        if (e.key === "+" || e.key === "=") { exposure.value = +exposure.value + 5; draw(); return true; }
        if (e.key === "-") { exposure.value = +exposure.value - 5; draw(); return true; }
        if (e.key === "f") { fit(); draw(); return true; }
        return false;
      },
    };
    fit(); errorRange(); draw();
    return api;
  }

  const viewers = [];
  for (const root of document.querySelectorAll(".viewer")) {
    const data = (window.PATHLAB_REPORT || {})[root.dataset.scene];
    if (!data) { root.querySelector(".pixel-info").textContent = "no image data for this scene"; continue; }
    viewers.push(Viewer(root, data));
  }
  Viewer.active = viewers[0] || null;
  document.addEventListener("keydown", (e) => {
    if (e.target && (e.target.tagName === "INPUT" || e.target.tagName === "SELECT") && e.target.type !== "range") return;
    if (Viewer.active && Viewer.active.key(e)) e.preventDefault();
  });
  window.PATHLAB_READY = true;
})();
