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
  };
  const t0 = D.t[0];
  const t1 = D.t[T - 1];
  const TRAIL_SECONDS = 10;
  const state = { t: t0, playing: false, picked: 0, last: null, drawn: [] };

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
  const view = { scale: 1, ox: 0, oy: 0 };
  let background = null;
  function resize() {
    const ratio = window.devicePixelRatio || 1;
    const w = Math.max(canvas.clientWidth, 200);
    const h = Math.max(canvas.clientHeight, 200);
    canvas.width = Math.round(w * ratio);
    canvas.height = Math.round(h * ratio);
    const [x0, x1, y0, y1] = D.limits;
    view.scale = Math.min(canvas.width / (x1 - x0), canvas.height / (y1 - y0));
    view.ox = (canvas.width - view.scale * (x1 - x0)) / 2 - view.scale * x0;
    view.oy = (canvas.height + view.scale * (y1 - y0)) / 2 + view.scale * y0;
    background = drawBackground();
    draw();
  }
  function px(x) { return view.ox + view.scale * x; }
  function py(y) { return view.oy - view.scale * y; }

  function drawBackground() {
    const off = document.createElement("canvas");
    off.width = canvas.width;
    off.height = canvas.height;
    const g = off.getContext("2d");
    g.fillStyle = "#ffffff";
    g.fillRect(0, 0, off.width, off.height);
    // A 1 m grid (coarser when a metre is under 12 px) to read distances off the picture.
    let step = 1;
    while (step * view.scale < 12) step *= 5;
    const [x0, x1, y0, y1] = D.limits;
    g.strokeStyle = "#eeeeee";
    g.lineWidth = 1;
    g.beginPath();
    for (let x = Math.ceil(x0 / step) * step; x <= x1; x += step) { g.moveTo(px(x), py(y0)); g.lineTo(px(x), py(y1)); }
    for (let y = Math.ceil(y0 / step) * step; y <= y1; y += step) { g.moveTo(px(x0), py(y)); g.lineTo(px(x1), py(y)); }
    g.stroke();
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
    return off;
  }

  // ---- one frame ---------------------------------------------------------------------
  function draw() {
    if (!background) return;
    const [k, f] = locate(state.t);
    ctx.drawImage(background, 0, 0);
    const r = D.radius;
    const poses = new Array(N);
    for (let i = 0; i < N; i++) poses[i] = pose(i, k, f);

    if (ui.trails.checked) {
      const from = locate(Math.max(t0, state.t - TRAIL_SECONDS))[0];
      // Width 1: Skia's hairline path, ~8x faster than 1.2 px on a CPU rasteriser.
      ctx.lineWidth = 1;
      ctx.globalAlpha = 0.55;
      // One short path per robot: Skia strokes many small paths far faster than one path
      // of every robot's segments (joins and overlaps of a 10^4-segment path are costly).
      for (let i = 0; i < N; i++) {
        ctx.strokeStyle = D.robot_colours[i];
        ctx.beginPath();
        let pen = false;
        for (let j = from; j <= k; j++) {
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

    if (ui.fans.checked) drawFans(state.picked, poses[state.picked], k);

    // Robots: heading triangles filled in the mode's colour, outlined in the robot's. One
    // path per mode colour and one per robot colour, so a frame is ~20 canvas calls however
    // many robots there are.
    const drawn = [];
    const size = Math.max(r * view.scale, 3);
    const fills = new Map();
    const strokes = new Map();
    for (let i = 0; i < N; i++) {
      const [x, y, th] = poses[i];
      if (!Number.isFinite(x)) continue;
      drawn.push([D.robots[i], x, y, th]);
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
        // A mixed team draws each robot at its own size.
        const s = D.radii ? Math.max(D.radii[i] * view.scale, 3) : size;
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
    const p = poses[state.picked];
    if (p && Number.isFinite(p[0])) {
      ctx.strokeStyle = "#000000";
      ctx.lineWidth = 1.5;
      ctx.beginPath();
      const picked = D.radii ? Math.max(D.radii[state.picked] * view.scale, 3) : size;
      ctx.arc(px(p[0]), py(p[1]), picked * 1.8, 0, 2 * Math.PI);
      ctx.stroke();
    }
    state.drawn = drawn;
    showInfo(k);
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

  function fmt(v, digits) { return Number.isFinite(v) ? v.toFixed(digits) : "-"; }
  function showInfo(k) {
    const i = state.picked;
    const a = k * N + i;
    const m = A.mode[a];
    const deg = 180 / Math.PI;
    const tgt = A.target[a];
    const rows = [
      ["robot", "R" + D.robots[i] + (tgt > 0 ? " \u2192 R" + tgt : " (leader)")],
      ["t", fmt(state.t, 2) + " s"],
      ["mode", m < D.modes.length ? D.modes[m] : "-"],
      ["d", tgt > 0 ? fmt(A.d[a], 3) + " m" : "-"],
      ["beta", tgt > 0 ? fmt(A.beta[a] * deg, 1) + "\u00b0" : "-"],
      ["gamma", tgt > 0 ? fmt(A.gamma[a] * deg, 1) + "\u00b0" : "-"],
      ["target", tgt > 0 ? (A.lost[a] ? "lost" : "seen") : "-"],
      ["x, y", fmt(A.x[a], 2) + ", " + fmt(A.y[a], 2) + " m"],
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
  ui.robot.addEventListener("change", () => { state.picked = Number(ui.robot.value); draw(); });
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
    ui.play.innerHTML = state.playing ? "&#10074;&#10074;" : "&#9654;";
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
    if (best >= 0) { state.picked = best; ui.robot.value = String(best); draw(); }
  });
  ui.legend.replaceChildren(...D.modes.map((m, j) => {
    const div = document.createElement("div");
    const sw = document.createElement("span");
    sw.className = "swatch";
    sw.style.background = D.mode_colours[j];
    div.append(sw, document.createTextNode("mode " + m));
    return div;
  }));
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
  window.fctlView = { drawnAt, frameTimes, setTime, robots: N, ticks: T };

  resize();
  const m = /^#selftest(?:=(.+))?$/.exec(location.hash);
  if (m) {
    const times = (m[1] || "").split(",").filter((s) => s.length).map(Number);
    const report = { robots: N, ticks: T, positions: {} };
    for (const t of times) report.positions[String(t)] = drawnAt(t);
    report.frame = frameTimes(30);
    const out = document.getElementById("selftest");
    out.textContent = JSON.stringify(report);
    out.hidden = false;
  }
})();
