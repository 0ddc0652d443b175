"use strict";
// fctl view: draws one run from the JSON block #fctl-data (see fctl/view/page.py for the
// encoding). No network, no libraries: a 2D canvas redrawn on every frame.
(function () {
  const D = JSON.parse(document.getElementById("fctl-data").textContent);
  const T = D.t.length;
  const N = D.robots.length;

  function bytes(b64) {
    const s = atob(b64);
    const out = new Uint8Array(s.length);
    for (let i = 0; i < s.length; i++) out[i] = s.charCodeAt(i);
    return out.buffer;
  }
  const A = {};
  for (const k of ["x", "y", "theta", "d", "beta", "gamma"]) A[k] = new Float32Array(bytes(D.arrays[k]));
  A.mode = D.mode_dtype === "<u1" ? new Uint8Array(bytes(D.arrays.mode)) : new Uint16Array(bytes(D.arrays.mode));
  A.target = new Uint32Array(bytes(D.arrays.target));
  A.lost = new Uint8Array(bytes(D.arrays.lost));
  const column = new Map(D.robots.map((id, i) => [id, i]));

  const canvas = document.getElementById("canvas");
  const ctx = canvas.getContext("2d");
  const ui = {
    play: document.getElementById("play"),
    speed: document.getElementById("speed"),
    time: document.getElementById("time"),
    clock: document.getElementById("clock"),
    robot: document.getElementById("robot"),
    trails: document.getElementById("trails"),
    fans: document.getElementById("fans"),
    info: document.getElementById("info"),
    legend: document.getElementById("legend"),
    about: document.getElementById("about"),
    overlay: document.getElementById("overlay"),
    axes: document.getElementById("axes"),
    labels: document.getElementById("labels"),
  };
  // The overlay's own namespace: the page names no URL, not even the SVG namespace's.
  const SVG = ui.overlay.namespaceURI;
  const t0 = D.t[0];
  const t1 = D.t[T - 1];
  const TRAIL_SECONDS = 10;
  // Beyond this many robots they are drawn as dots, and trails share a vertex budget per frame.
  const DOT_ROBOTS = 2000;
  const TRAIL_VERTICES = 40000;
  const state = { t: t0, playing: false, picked: 0, last: null, drawn: [], labels: [], frames: 0 };

  // Each robot's mode switches, [t, from, to, guard] in time order, for the info panel.
  const switches = new Map();
  for (const [t, id, from, to, guard] of D.transitions) {
    if (!switches.has(id)) switches.set(id, []);
    switches.get(id).push([t, from, to, guard]);
  }

  // ---- time -> (tick, fraction) and interpolated poses -------------------------------
  function locate(t) {
    if (t <= t0 || T === 1) return [0, 0];
    if (t >= t1) return [T - 1, 0];
    let lo = 0;
    let hi = T - 1;
    while (hi - lo > 1) {
      const mid = (lo + hi) >> 1;
      if (D.t[mid] <= t) lo = mid; else hi = mid;
    }
    return [lo, (t - D.t[lo]) / (D.t[hi] - D.t[lo])];
  }
  function lerpAngle(a, b, f) {
    let d = b - a;
    d -= 2 * Math.PI * Math.round(d / (2 * Math.PI));
    return a + f * d;
  }
  // The pose of robot i at time t: linear between logged ticks (shortest turn for theta).
  function pose(i, k, f) {
    const a = k * N + i;
    if (f === 0 || k + 1 >= T) return [A.x[a], A.y[a], A.theta[a]];
    const b = a + N;
    if (!Number.isFinite(A.x[b])) return [A.x[a], A.y[a], A.theta[a]];
    return [A.x[a] + f * (A.x[b] - A.x[a]), A.y[a] + f * (A.y[b] - A.y[a]), lerpAngle(A.theta[a], A.theta[b], f)];
  }

  // ---- the view transform: world metres -> canvas pixels, y up, equal scale ------------
  // D.limits holds every pose and every sensor fan of the run (fctl/view/bounds.py); the plot
  // is the canvas less the gutters where the axes' tick labels go (CSS pixels).
  const GUTTER = { left: 64, right: 10, top: 10, bottom: 28 };
  const TICK_SPACING = 64; // CSS pixels between tick labels, at least: "-12.5 m" fits
  const view = { scale: 1, ox: 0, oy: 0, ratio: 1, plot: [0, 0, 1, 1], step: 1 };
  let background = null;
  function resize() {
    const ratio = window.devicePixelRatio || 1;
    const w = Math.max(canvas.clientWidth, 200);
    const h = Math.max(canvas.clientHeight, 200);
    canvas.width = Math.round(w * ratio);
    canvas.height = Math.round(h * ratio);
    const left = GUTTER.left * ratio;
    const right = canvas.width - GUTTER.right * ratio;
    const top = GUTTER.top * ratio;
    const bottom = canvas.height - GUTTER.bottom * ratio;
    const [x0, x1, y0, y1] = D.limits;
    view.ratio = ratio;
    view.plot = [left, top, right, bottom];
    view.scale = Math.min((right - left) / (x1 - x0), (bottom - top) / (y1 - y0));
    view.ox = (left + right - view.scale * (x0 + x1)) / 2;
    view.oy = (top + bottom + view.scale * (y0 + y1)) / 2;
    view.step = tickStep(TICK_SPACING * ratio);
    background = drawBackground();
    drawAxes();
    draw();
  }
  function px(x) { return view.ox + view.scale * x; }
  function py(y) { return view.oy - view.scale * y; }
  // The world rectangle the plot shows: D.limits, widened along one axis by the aspect ratio.
  function shown() {
    const [left, top, right, bottom] = view.plot;
    return [(left - view.ox) / view.scale, (right - view.ox) / view.scale,
      (view.oy - bottom) / view.scale, (view.oy - top) / view.scale];
  }
  // The smallest of 1, 2, 5 x 10^k metres that is at least minPx pixels long.
  function tickStep(minPx) {
    const base = Math.pow(10, Math.floor(Math.log10(minPx / view.scale)));
    for (const m of [1, 2, 5, 10]) if (m * base * view.scale >= minPx) return m * base;
    return 10 * base;
  }
  // Multiples of the tick step within [lo, hi], as integers times the step (no drift).
  function ticks(lo, hi) {
    const out = [];
    for (let j = Math.ceil(lo / view.step - 1e-9); j * view.step <= hi + 1e-9 * view.step; j++) out.push(j * view.step);
    return out;
  }
  function metres(v) {
    const digits = Math.max(0, -Math.floor(Math.log10(view.step) + 1e-9));
    return (Math.abs(v) < view.step * 1e-6 ? 0 : v).toFixed(digits) + " m";
  }

  function svgText(parent, cls, x, y, anchor, text) {
    const el = document.createElementNS(SVG, "text");
    el.setAttribute("class", cls);
    el.setAttribute("x", x.toFixed(1));
    el.setAttribute("y", y.toFixed(1));
    el.setAttribute("text-anchor", anchor);
    el.setAttribute("font-size", String(11 * view.ratio));
    el.textContent = text;
    parent.append(el);
    return el;
  }
  // Tick labels in metres below and left of the plot (the tick marks and grid are on the canvas).
  function drawAxes() {
    ui.overlay.setAttribute("viewBox", "0 0 " + canvas.width + " " + canvas.height);
    ui.overlay.setAttribute("preserveAspectRatio", "none");
    const [left, , , bottom] = view.plot;
    const [wx0, wx1, wy0, wy1] = shown();
    const r = view.ratio;
    ui.axes.replaceChildren();
    for (const v of ticks(wx0, wx1)) svgText(ui.axes, "tick x", px(v), bottom + 17 * r, "middle", metres(v)).dataset.value = String(v);
    for (const v of ticks(wy0, wy1)) svgText(ui.axes, "tick y", left - 7 * r, py(v) + 4 * r, "end", metres(v)).dataset.value = String(v);
    buildLabels();
  }

  // Every robot of a small team is labelled; in a big one the leaders (no target at the
  // first tick, at most MAX_LABELS of them) and the picked robot, so labels stay legible.
  const MAX_LABELS = 30;
  function buildLabels() {
    let cols = [];
    if (N <= MAX_LABELS) cols = D.robots.map((_, i) => i);
    else {
      for (let i = 0; i < N && cols.length < MAX_LABELS; i++) if (A.target[i] === 0) cols.push(i);
      if (!cols.includes(state.picked)) cols.push(state.picked);
    }
    ui.labels.replaceChildren();
    state.labels = cols.map((i) => {
      const el = svgText(ui.labels, "robot-label", 0, 0, "start", "R" + D.robots[i]);
      el.dataset.robot = String(D.robots[i]);
      return [i, el];
    });
  }
  function robotSize(i) {
    // A mixed team draws each robot at its own size.
    return Math.max((D.radii ? D.radii[i] : D.radius) * view.scale, 3);
  }
  function placeLabels(poses) {
    const gap = 2 * view.ratio;
    for (const [i, el] of state.labels) {
      const p = poses[i];
      if (!p || !Number.isFinite(p[0])) { el.setAttribute("display", "none"); continue; }
      const s = robotSize(i);
      el.removeAttribute("display");
      // Up and right, outside the picked robot's ring (1.8 sizes round its centre).
      el.setAttribute("x", (px(p[0]) + 1.4 * s + gap).toFixed(1));
      el.setAttribute("y", (py(p[1]) - 1.4 * s - gap).toFixed(1));
    }
  }

  function drawBackground() {
    const off = document.createElement("canvas");
    off.width = canvas.width;
    off.height = canvas.height;
    const g = off.getContext("2d");
    g.fillStyle = "#ffffff";
    g.fillRect(0, 0, off.width, off.height);
    // A grid at the axes' ticks, to read distances off the picture.
    const [left, top, right, bottom] = view.plot;
    const [wx0, wx1, wy0, wy1] = shown();
    const tick = 5 * view.ratio;
    g.strokeStyle = "#eeeeee";
    g.lineWidth = 1;
    g.beginPath();
    for (const x of ticks(wx0, wx1)) { g.moveTo(px(x), top); g.lineTo(px(x), bottom); }
    for (const y of ticks(wy0, wy1)) { g.moveTo(left, py(y)); g.lineTo(right, py(y)); }
    g.stroke();
    g.strokeStyle = "#9e9e9e";
    g.strokeRect(left, top, right - left, bottom - top);
    g.beginPath();
    for (const x of ticks(wx0, wx1)) { g.moveTo(px(x), bottom); g.lineTo(px(x), bottom + tick); }
    for (const y of ticks(wy0, wy1)) { g.moveTo(left, py(y)); g.lineTo(left - tick, py(y)); }
    g.stroke();
    // The world's bounds may reach past the view (they are not part of D.limits): keep the
    // world inside the plot, off the axes.
    g.save();
    g.beginPath();
    g.rect(left, top, right - left, bottom - top);
    g.clip();
    g.fillStyle = "#9e9e9e";
    g.strokeStyle = "#424242";
    for (const poly of D.world.polygons) {
      g.beginPath();
      poly.forEach(([x, y], j) => (j ? g.lineTo(px(x), py(y)) : g.moveTo(px(x), py(y))));
      g.closePath();
      g.fill();
      g.stroke();
    }
    for (const [x, y, r] of D.world.circles) {
      g.beginPath();
      g.arc(px(x), py(y), r * view.scale, 0, 2 * Math.PI);
      g.fill();
      g.stroke();
    }
    if (D.world.bounds) {
      const [bx0, by0, bx1, by1] = D.world.bounds;
      g.setLineDash([6, 4]);
      g.strokeStyle = "#616161";
      g.strokeRect(px(bx0), py(by1), (bx1 - bx0) * view.scale, (by1 - by0) * view.scale);
      g.setLineDash([]);
    }
    g.restore();
    return off;
  }

  // ---- one frame ---------------------------------------------------------------------
  function draw() {
    if (!background) return;
    const [k, f] = locate(state.t);
    ctx.drawImage(background, 0, 0);
    const poses = new Array(N);
    for (let i = 0; i < N; i++) poses[i] = pose(i, k, f);

    if (N > DOT_ROBOTS) drawSwarm(poses, k);
    else if (ui.trails.checked) drawTrails(poses, k);

    if (ui.fans.checked) drawFans(state.picked, poses[state.picked], k);

    const drawn = [];
    for (let i = 0; i < N; i++) {
      const [x, y, th] = poses[i];
      if (Number.isFinite(x)) drawn.push([D.robots[i], x, y, th]);
    }
    if (N <= DOT_ROBOTS) drawTriangles(poses, k);
    const p = poses[state.picked];
    if (p && Number.isFinite(p[0])) {
      ctx.strokeStyle = "#000000";
      ctx.lineWidth = 1.5;
      ctx.beginPath();
      ctx.arc(px(p[0]), py(p[1]), robotSize(state.picked) * 1.8, 0, 2 * Math.PI);
      ctx.stroke();
    }
    placeLabels(poses);
    state.drawn = drawn;
    showInfo(k);
    // A mark in the DOM that frames were drawn (what the headless-Chromium tests read).
    canvas.dataset.frames = String(++state.frames);
  }

  // Robots: heading triangles filled in the mode's colour, outlined in the robot's. One
  // path per mode colour and one per robot colour, so a frame is ~20 canvas calls however
  // many robots there are.
  function drawTriangles(poses, k) {
    const fills = new Map();
    const strokes = new Map();
    for (let i = 0; i < N; i++) {
      if (!Number.isFinite(poses[i][0])) continue;
      const m = A.mode[k * N + i];
      const fill = m < D.modes.length ? D.mode_colours[m] : "#ffffff";
      if (!fills.has(fill)) fills.set(fill, []);
      fills.get(fill).push(i);
      const c = D.robot_colours[i];
      if (!strokes.has(c)) strokes.set(c, []);
      strokes.get(c).push(i);
    }
    function triangles(members) {
      ctx.beginPath();
      for (const i of members) {
        const [x, y, th] = poses[i];
        const s = robotSize(i);
        const c = Math.cos(th);
        const sn = Math.sin(th);
        const X = px(x);
        const Y = py(y);
        ctx.moveTo(X + s * c, Y - s * sn);
        ctx.lineTo(X + s * (-0.6 * c - 0.65 * sn), Y - s * (-0.6 * sn + 0.65 * c));
        ctx.lineTo(X + s * (-0.6 * c + 0.65 * sn), Y - s * (-0.6 * sn - 0.65 * c));
        ctx.closePath();
      }
    }
    for (const [fill, members] of fills) {
      ctx.fillStyle = fill;
      triangles(members);
      ctx.fill();
    }
    ctx.lineWidth = 1;
    for (const [colour, members] of strokes) {
      ctx.strokeStyle = colour;
      triangles(members);
      ctx.stroke();
    }
  }

  // A swarm (beyond DOT_ROBOTS robots) is drawn into one pixel buffer, composited in one
  // call: trails as 1-pixel lines in grey, robots as square dots in their mode's colour. Skia
  // on a CPU strokes 10^4 trails in ~100 ms and fills 10^4 anti-aliased triangles in ~150 ms;
  // and there a robot is a few pixels across (10^4 robots 0.8 m apart span 80 m), too small
  // to show its heading anyway.
  let layer = null;
  function swarmLayer() {
    if (!layer || layer.canvas.width !== canvas.width || layer.canvas.height !== canvas.height) {
      const off = document.createElement("canvas");
      off.width = canvas.width;
      off.height = canvas.height;
      const g = off.getContext("2d");
      const image = g.createImageData(off.width, off.height);
      layer = { canvas: off, ctx: g, image, pixels: new Uint32Array(image.data.buffer) };
    }
    return layer;
  }
  // "#rrggbb" as one little-endian RGBA pixel.
  function packed(hex) {
    const v = parseInt(hex.slice(1), 16);
    return ((255 << 24) | ((v & 0xff) << 16) | (v & 0xff00) | ((v >> 16) & 0xff)) >>> 0;
  }
  const dotColours = [...D.mode_colours, "#ffffff"].map(packed);
  const TRAIL_PIXEL = packed("#b0bec5");
  function drawSwarm(poses, k) {
    const g = swarmLayer();
    const w = g.canvas.width;
    const [left, top, right, bottom] = view.plot.map(Math.round);
    g.pixels.fill(0);
    if (ui.trails.checked) pixelTrails(poses, k, g.pixels, w, TRAIL_PIXEL);
    for (let i = 0; i < N; i++) {
      const p = poses[i];
      if (!Number.isFinite(p[0])) continue;
      const colour = dotColours[Math.min(A.mode[k * N + i], D.modes.length)];
      const half = Math.max(1, Math.round(0.7 * robotSize(i)));
      const X = Math.round(px(p[0]));
      const Y = Math.round(py(p[1]));
      const x0 = Math.max(left, X - half);
      const x1 = Math.min(right - 1, X + half);
      if (x1 < x0) continue;
      for (let y = Math.max(top, Y - half); y <= Math.min(bottom - 1, Y + half); y++) {
        g.pixels.fill(colour, y * w + x0, y * w + x1 + 1);
      }
    }
    g.ctx.putImageData(g.image, 0, 0);
    ctx.drawImage(g.canvas, 0, 0);
  }

  // Which logged ticks the trails at tick k go through, as [first, step]: the last
  // TRAIL_SECONDS, with at most TRAIL_VERTICES vertices in all (a big team's trails keep every
  // few logged ticks; each still ends at its robot).
  function trailTicks(k) {
    const from = locate(Math.max(t0, state.t - TRAIL_SECONDS))[0];
    const step = Math.max(1, Math.ceil(((k - from + 1) * N) / TRAIL_VERTICES));
    return [k - Math.floor((k - from) / step) * step, step];
  }
  function drawTrails(poses, k) {
    const [first, step] = trailTicks(k);
    // Width 1: Skia's hairline path, ~8x faster than 1.2 px on a CPU rasteriser.
    ctx.lineWidth = 1;
    ctx.globalAlpha = 0.55;
    // One short path per robot: Skia strokes many small paths far faster than one path
    // of every robot's segments (joins and overlaps of a 10^4-segment path are costly).
    for (let i = 0; i < N; i++) {
      ctx.strokeStyle = D.robot_colours[i];
      ctx.beginPath();
      let pen = false;
      for (let j = first; j <= k; j += step) {
        const a = j * N + i;
        if (!Number.isFinite(A.x[a])) { pen = false; continue; }
        if (pen) ctx.lineTo(px(A.x[a]), py(A.y[a])); else ctx.moveTo(px(A.x[a]), py(A.y[a]));
        pen = true;
      }
      if (pen) ctx.lineTo(px(poses[i][0]), py(poses[i][1]));
      ctx.stroke();
    }
    ctx.globalAlpha = 1;
  }
  // The same trails as 1-pixel DDA lines into a swarm layer's pixels (see drawSwarm),
  // clipped to the plot.
  function pixelTrails(poses, k, pixels, w, colour) {
    const [first, step] = trailTicks(k);
    const [left, top, right, bottom] = view.plot.map(Math.round);
    const line = (x0, y0, x1, y1) => {
      const n = Math.ceil(Math.max(Math.abs(x1 - x0), Math.abs(y1 - y0)));
      const dx = n ? (x1 - x0) / n : 0;
      const dy = n ? (y1 - y0) / n : 0;
      let x = x0 + 0.5;
      let y = y0 + 0.5;
      for (let j = 0; j <= n; j++, x += dx, y += dy) {
        const X = x | 0;
        const Y = y | 0;
        if (X >= left && X < right && Y >= top && Y < bottom) pixels[Y * w + X] = colour;
      }
    };
    for (let i = 0; i < N; i++) {
      let pen = false;
      let X = 0;
      let Y = 0;
      for (let j = first; j <= k; j += step) {
        const a = j * N + i;
        if (!Number.isFinite(A.x[a])) { pen = false; continue; }
        const x = px(A.x[a]);
        const y = py(A.y[a]);
        if (pen) line(X, Y, x, y);
        X = x;
        Y = y;
        pen = true;
      }
      if (pen) line(X, Y, px(poses[i][0]), py(poses[i][1]));
    }
  }

  function drawFans(i, p, k) {
    if (!p || !Number.isFinite(p[0])) return;
    const [x, y, th] = p;
    const nb = D.sensors.neighbour;
    const nbMount = nb.mounts ? nb.mounts[i] : nb.mount; // a mixed team's are per robot
    const mx = x + nbMount * Math.cos(th);
    const my = y + nbMount * Math.sin(th);
    ctx.fillStyle = "rgba(33, 150, 243, 0.10)";
    ctx.strokeStyle = "rgba(33, 150, 243, 0.5)";
    ctx.beginPath();
    ctx.moveTo(px(mx), py(my));
    // canvas angles run clockwise with y down: negate the world's.
    ctx.arc(px(mx), py(my), nb.range * view.scale, -(th + nb.fov / 2), -(th - nb.fov / 2));
    ctx.closePath();
    ctx.fill();
    ctx.stroke();
    const ob = D.sensors.obstacle;
    if (ob.enabled && ob.rays > 0) {
      const obMount = ob.mounts ? ob.mounts[i] : ob.mount;
      const ox = x + obMount * Math.cos(th);
      const oy = y + obMount * Math.sin(th);
      ctx.strokeStyle = "rgba(244, 67, 54, 0.45)";
      ctx.beginPath();
      for (let j = 0; j < ob.rays; j++) {
        const a = ob.rays === 1 ? th : th - ob.fov / 2 + (ob.fov * j) / (ob.rays - 1);
        ctx.moveTo(px(ox), py(oy));
        ctx.lineTo(px(ox + ob.range * Math.cos(a)), py(oy + ob.range * Math.sin(a)));
      }
      ctx.stroke();
    }
    const tgt = A.target[k * N + i];
    if (tgt > 0 && column.has(tgt)) {
      const q = pose(column.get(tgt), k, 0);
      ctx.setLineDash([3, 3]);
      ctx.strokeStyle = A.lost[k * N + i] ? "#d32f2f" : "#424242";
      ctx.beginPath();
      ctx.moveTo(px(x), py(y));
      ctx.lineTo(px(q[0]), py(q[1]));
      ctx.stroke();
      ctx.setLineDash([]);
    }
  }

  function lastSwitch(id, t) {
    let last = null;
    for (const sw of switches.get(id) || []) if (sw[0] <= t) last = sw; else break;
    return last;
  }
  function fmt(v, digits) { return Number.isFinite(v) ? v.toFixed(digits) : "-"; }
  function showInfo(k) {
    const i = state.picked;
    const a = k * N + i;
    const m = A.mode[a];
    const deg = 180 / Math.PI;
    const tgt = A.target[a];
    const last = lastSwitch(D.robots[i], state.t);
    const rows = [
      ["robot", "R" + D.robots[i] + (tgt > 0 ? " \u2192 R" + tgt : " (leader)")],
      ["t", fmt(state.t, 2) + " s"],
      ["mode", m < D.modes.length ? D.modes[m] : "-"],
      ["d", tgt > 0 ? fmt(A.d[a], 3) + " m" : "-"],
      ["beta", tgt > 0 ? fmt(A.beta[a] * deg, 1) + "\u00b0" : "-"],
      ["gamma", tgt > 0 ? fmt(A.gamma[a] * deg, 1) + "\u00b0" : "-"],
      ["target", tgt > 0 ? (A.lost[a] ? "lost" : "seen") : "-"],
      ["x, y", fmt(A.x[a], 2) + ", " + fmt(A.y[a], 2) + " m"],
      ["switched", last ? last[1] + " \u2192 " + last[2] + " at " + fmt(last[0], 2) + " s" : "-"],
      ["guard", last ? last[3] : "-"],
    ];
    ui.info.replaceChildren(...rows.map(([key, value]) => {
      const tr = document.createElement("tr");
      const td1 = document.createElement("td");
      const td2 = document.createElement("td");
      td1.textContent = key;
      td2.textContent = value;
      td2.dataset.key = key;
      tr.append(td1, td2);
      return tr;
    }));
    ui.clock.textContent = "t = " + state.t.toFixed(2) + " s";
  }

  function setTime(t) {
    state.t = Math.min(Math.max(t, t0), t1);
    ui.time.value = String(t1 > t0 ? (1000 * (state.t - t0)) / (t1 - t0) : 0);
    draw();
  }

  // ---- controls ----------------------------------------------------------------------
  for (let i = 0; i < N; i++) {
    const o = document.createElement("option");
    o.value = String(i);
    o.textContent = "R" + D.robots[i];
    ui.robot.append(o);
  }
  function pick(i) {
    state.picked = i;
    ui.robot.value = String(i);
    if (N > MAX_LABELS) buildLabels();
    draw();
  }
  ui.robot.addEventListener("change", () => pick(Number(ui.robot.value)));
  ui.time.addEventListener("input", () => {
    state.t = t0 + (Number(ui.time.value) / 1000) * (t1 - t0);
    draw();
  });
  ui.trails.addEventListener("change", draw);
  ui.fans.addEventListener("change", draw);
  function tick(now) {
    if (!state.playing) return;
    if (state.last !== null) {
      const t = state.t + ((now - state.last) / 1000) * Number(ui.speed.value);
      if (t >= t1) { setTime(t1); togglePlay(false); return; }
      setTime(t);
    }
    state.last = now;
    requestAnimationFrame(tick);
  }
  function togglePlay(on) {
    state.playing = on === undefined ? !state.playing : on;
    ui.play.textContent = state.playing ? "\u275a\u275a" : "\u25b6";
    state.last = null;
    if (state.playing) {
      if (state.t >= t1) state.t = t0;
      requestAnimationFrame(tick);
    }
  }
  ui.play.addEventListener("click", () => togglePlay());
  document.addEventListener("keydown", (e) => {
    if (e.key === " " && e.target === document.body) { e.preventDefault(); togglePlay(); }
  });
  canvas.addEventListener("click", (e) => {
    const rect = canvas.getBoundingClientRect();
    const ratio = canvas.width / rect.width;
    const cx = (e.clientX - rect.left) * ratio;
    const cy = (e.clientY - rect.top) * ratio;
    let best = -1;
    let bestD = Infinity;
    for (const [id, x, y] of state.drawn) {
      const d = (px(x) - cx) ** 2 + (py(y) - cy) ** 2;
      if (d < bestD) { bestD = d; best = column.get(id); }
    }
    if (best >= 0) pick(best);
  });
  ui.legend.replaceChildren(...D.modes.map((m, j) => {
    const div = document.createElement("div");
    const sw = document.createElement("span");
    sw.className = "swatch";
    sw.style.background = D.mode_colours[j];
    div.append(sw, document.createTextNode("mode " + m));
    return div;
  }));
  // A big run's page holds every stride-th logged tick (fctl/view/page.py): say so.
  const frames = D.stride > 1 ? "frames: 1 in " + D.stride + " of " + D.logged_ticks + " logged ticks" : "";
  ui.about.textContent = [["mission", D.about.mission], ["world", D.about.world], ["robot", D.about.robot], ["", frames]]
    .filter(([, v]) => v).map(([k, v]) => (k ? k + " " : "") + v).join(" \u00b7 ");
  window.addEventListener("resize", resize);

  // ---- test hook: what was drawn, and how long a frame takes --------------------------
  function drawnAt(t) {
    setTime(t);
    return state.drawn.map((r) => r.slice());
  }
  function frameTimes(frames) {
    const out = [];
    for (let j = 0; j < frames; j++) {
      const start = performance.now();
      setTime(t0 + ((t1 - t0) * (j + 0.5)) / frames);
      // Reading a pixel back makes the browser rasterise the frame now, so the time is the
      // frame's whole cost (not only recording the canvas calls).
      ctx.getImageData(0, 0, 1, 1);
      out.push(performance.now() - start);
    }
    out.sort((a, b) => a - b);
    const mean = out.reduce((a, b) => a + b, 0) / out.length;
    return { frames, mean_ms: mean, median_ms: out[out.length >> 1], max_ms: out[out.length - 1] };
  }
  // The share of the plot's pixels darker than the grid: robots, trails, fans, obstacles.
  function ink() {
    const [left, top, right, bottom] = view.plot.map(Math.round);
    const px4 = ctx.getImageData(left, top, right - left, bottom - top).data;
    let dark = 0;
    for (let j = 0; j < px4.length; j += 4) if (Math.min(px4[j], px4[j + 1], px4[j + 2]) < 200) dark++;
    return dark / (px4.length / 4);
  }
  window.fctlView = { drawnAt, frameTimes, setTime, robots: N, ticks: T };

  resize();
  const m = /^#selftest(?:=(.+))?$/.exec(location.hash);
  if (m) {
    const times = (m[1] || "").split(",").filter((s) => s.length).map(Number);
    const report = { robots: N, ticks: T, positions: {} };
    for (const t of times) report.positions[String(t)] = drawnAt(t);
    // Milliseconds from navigation to a drawn page: parsing the page and its data, decoding.
    report.load_ms = performance.now();
    report.frame = frameTimes(30);
    report.ink = ink();
    report.plot = view.plot;
    report.shown = shown();
    const out = document.getElementById("selftest");
    out.textContent = JSON.stringify(report);
    out.hidden = false;
  }
})();
