"use strict";
// formctl's run viewer: hand-written, no dependencies. The data are in the
// <script id="formctl-data"> element (see formctl_viz::viewer).
(function () {
  const D = JSON.parse(document.getElementById("formctl-data").textContent);

  function bytes(b64) {
    const s = atob(b64);
    const u = new Uint8Array(s.length);
    for (let i = 0; i < s.length; i++) u[i] = s.charCodeAt(i);
    return u.buffer;
  }
  const T = new Float64Array(bytes(D.t)); // record times
  const TG = new Float64Array(bytes(D.target)); // target x, y per record
  const REL = new Float32Array(bytes(D.rel)); // agent offsets from the target
  const SP = D.spacing ? new Float32Array(bytes(D.spacing)) : null;
  const MP = D.minPair ? new Float64Array(bytes(D.minPair)) : null;
  const HD = D.headings ? new Float32Array(bytes(D.headings)) : null; // unicycles' headings
  const SAFE = D.safety ? D.safety.distance / 2 : 0; // the safety circles' radius
  const R = T.length, S = D.agentNumbers.length, E = D.edges.length;
  const RAD = S > 50 ? 3 : 6; // an agent's dot radius (CSS px); a robot's triangle has its area
  const dur = T[R - 1] - T[0];
  const colour = (k) => D.palette[(D.agentNumbers[k] - 1) % D.palette.length];
  const px = (r, k) => TG[2 * r] + REL[2 * (r * S + k)];
  const py = (r, k) => TG[2 * r + 1] + REL[2 * (r * S + k) + 1];
  const fin = Number.isFinite;

  // The last record at or before t (the first before the run starts).
  function recordAt(t) {
    let lo = 0, hi = R; // first index with T > t
    while (lo < hi) { const m = (lo + hi) >> 1; if (T[m] <= t) lo = m + 1; else hi = m; }
    return Math.max(0, lo - 1);
  }

  // Arena bounds: every position, and the ghost's reach around the target.
  let reach = 0;
  for (const q of D.formation) reach = Math.max(reach, Math.hypot(q[0], q[1]));
  let xmin = Infinity, xmax = -Infinity, ymin = Infinity, ymax = -Infinity;
  const grow = (x, y) => { if (fin(x) && fin(y)) { xmin = Math.min(xmin, x); xmax = Math.max(xmax, x); ymin = Math.min(ymin, y); ymax = Math.max(ymax, y); } };
  const grown = (x, y) => { grow(x - SAFE, y - SAFE); grow(x + SAFE, y + SAFE); }; // with its safety circle
  for (let r = 0; r < R; r++) {
    const x0 = TG[2 * r], y0 = TG[2 * r + 1];
    grow(x0 - reach, y0 - reach); grow(x0 + reach, y0 + reach);
    for (let k = 0; k < S; k++) grown(px(r, k), py(r, k));
  }
  if (!(xmax >= xmin)) { xmin = -1; xmax = 1; ymin = -1; ymax = 1; }
  if (xmax - xmin < 1e-9) { xmin -= 1; xmax += 1; }
  if (ymax - ymin < 1e-9) { ymin -= 1; ymax += 1; }
  const aspect = Math.min(2, Math.max(0.5, (xmax - xmin) / (ymax - ymin)));

  function niceStep(span, n) {
    const raw = Math.abs(span / n);
    if (!(raw > 0) || !fin(raw)) return 1;
    const mag = Math.pow(10, Math.floor(Math.log10(raw)));
    for (const m of [1, 2, 5, 10]) if (m * mag >= raw * (1 - 1e-9)) return m * mag;
    return 10 * mag;
  }
  const label = (v, step) => {
    const d = Math.max(0, -Math.floor(Math.log10(step) + 1e-9));
    return (Math.abs(v) < step * 1e-6 ? 0 : v).toFixed(Math.min(d, 6)).replace(/-/g, "−");
  };

  // ---- the arena
  const arena = document.getElementById("arena");
  const actx = arena.getContext("2d");
  const view = { w: 0, h: 0, scale: 1, cx: 0, cy: 0 };
  const M = 34; // margin (CSS px) for tick labels
  function layoutArena() {
    const dpr = window.devicePixelRatio || 1;
    const w = arena.clientWidth || 600;
    const h = Math.round(Math.min(w / aspect, window.innerHeight * 0.72));
    arena.style.height = h + "px";
    arena.width = Math.round(w * dpr); arena.height = Math.round(h * dpr);
    actx.setTransform(dpr, 0, 0, dpr, 0, 0);
    view.w = w; view.h = h;
    view.scale = Math.min((w - 2 * M) / (xmax - xmin), (h - 2 * M) / (ymax - ymin)) / 1.04;
    view.cx = (xmin + xmax) / 2; view.cy = (ymin + ymax) / 2;
  }
  const sx = (x) => view.w / 2 + (x - view.cx) * view.scale;
  const sy = (y) => view.h / 2 - (y - view.cy) * view.scale;

  const ui = {
    play: document.getElementById("play"),
    back: document.getElementById("step-back"),
    fwd: document.getElementById("step-fwd"),
    slider: document.getElementById("slider"),
    clock: document.getElementById("clock"),
    speed: document.getElementById("speed"),
    trails: document.getElementById("show-trails"),
    ghost: document.getElementById("show-ghost"),
    edges: document.getElementById("show-edges"),
    safety: document.getElementById("show-safety"), // null without a barrier
    tip: document.getElementById("tip"),
  };
  ui.slider.max = String(R - 1);

  const state = { t: T[0], frame: 0, playing: false, last: null, hover: -1 };

  function ghostRotation(r) {
    let c = 0, d = 0;
    for (let k = 0; k < D.formation.length; k++) {
      const ex = REL[2 * (r * S + k)], ey = REL[2 * (r * S + k) + 1];
      if (!fin(ex) || !fin(ey)) continue;
      const q = D.formation[k];
      c += q[0] * ey - q[1] * ex; d += q[0] * ex + q[1] * ey;
    }
    return c === 0 && d === 0 ? 0 : Math.atan2(c, d);
  }

  function drawGrid(ctx) {
    const step = niceStep(Math.max(view.w, view.h) / view.scale, 10);
    ctx.strokeStyle = "#e2e2e2"; ctx.lineWidth = 1; ctx.fillStyle = "#555";
    ctx.font = "11px 'DejaVu Sans', sans-serif";
    const x0 = view.cx - view.w / 2 / view.scale, x1 = view.cx + view.w / 2 / view.scale;
    const y0 = view.cy - view.h / 2 / view.scale, y1 = view.cy + view.h / 2 / view.scale;
    ctx.textAlign = "center"; ctx.textBaseline = "bottom";
    for (let v = Math.ceil(x0 / step) * step; v <= x1; v += step) {
      const x = Math.round(sx(v)) + 0.5;
      ctx.beginPath(); ctx.moveTo(x, 0); ctx.lineTo(x, view.h); ctx.stroke();
      ctx.fillText(label(v, step), x, view.h - 2);
    }
    ctx.textAlign = "left"; ctx.textBaseline = "middle";
    for (let v = Math.ceil(y0 / step) * step; v <= y1; v += step) {
      const y = Math.round(sy(v)) + 0.5;
      ctx.beginPath(); ctx.moveTo(0, y); ctx.lineTo(view.w, y); ctx.stroke();
      ctx.fillText(label(v, step), 3, y);
    }
  }

  function drawArena() {
    const ctx = actx, r = state.frame;
    ctx.fillStyle = "#fff"; ctx.fillRect(0, 0, view.w, view.h);
    drawGrid(ctx);
    // The target's whole path, dashed.
    ctx.strokeStyle = "#999"; ctx.lineWidth = 1.5; ctx.setLineDash([6, 4]);
    ctx.beginPath();
    let pen = false;
    for (let q = 0; q < R; q++) {
      const x = TG[2 * q], y = TG[2 * q + 1];
      if (!fin(x) || !fin(y)) { pen = false; continue; }
      if (pen) ctx.lineTo(sx(x), sy(y)); else ctx.moveTo(sx(x), sy(y));
      pen = true;
    }
    ctx.stroke(); ctx.setLineDash([]);
    const rad = RAD;
    const x0 = TG[2 * r], y0 = TG[2 * r + 1];
    // The ghost: the desired formation around the target, best rotation.
    if (ui.ghost.checked && D.formation.length === S && fin(x0) && fin(y0)) {
      const th = ghostRotation(r), c = Math.cos(th), s = Math.sin(th);
      ctx.lineWidth = 1.5; ctx.globalAlpha = 0.55;
      for (let k = 0; k < S; k++) {
        const q = D.formation[k];
        ctx.strokeStyle = colour(k);
        ctx.beginPath();
        ctx.arc(sx(x0 + c * q[0] - s * q[1]), sy(y0 + s * q[0] + c * q[1]), rad * 1.5, 0, 2 * Math.PI);
        ctx.stroke();
      }
      ctx.globalAlpha = 1;
    }
    // Edges: from the measured agent j to the measuring agent i.
    if (ui.edges.checked) {
      ctx.strokeStyle = "#666"; ctx.fillStyle = "#666"; ctx.lineWidth = 1;
      for (const [i, j] of D.edges) {
        if (i === null || j === null) continue;
        const ax = sx(px(r, j)), ay = sy(py(r, j)), bx = sx(px(r, i)), by = sy(py(r, i));
        const len = Math.hypot(bx - ax, by - ay);
        if (!(len > 2 * rad + 4)) continue;
        const ux = (bx - ax) / len, uy = (by - ay) / len;
        const tx = bx - ux * (rad + 2), ty = by - uy * (rad + 2);
        ctx.beginPath(); ctx.moveTo(ax + ux * rad, ay + uy * rad); ctx.lineTo(tx - ux * 8, ty - uy * 8); ctx.stroke();
        ctx.beginPath(); ctx.moveTo(tx, ty);
        ctx.lineTo(tx - ux * 9 - uy * 4, ty - uy * 9 + ux * 4); ctx.lineTo(tx - ux * 9 + uy * 4, ty - uy * 9 - ux * 4);
        ctx.closePath(); ctx.fill();
      }
    }
    // Trails, fading into the past.
    if (ui.trails.checked && S <= 200 && r > 0) {
      const start = recordAt(T[r] - D.trailFraction * dur), span = r - start, P = 8;
      ctx.lineWidth = 2; ctx.lineJoin = "round";
      for (let k = 0; k < S; k++) {
        ctx.strokeStyle = colour(k);
        for (let p = 0; p < P; p++) {
          const a = start + Math.floor(span * p / P), b = Math.min(r, start + Math.floor(span * (p + 1) / P));
          if (b <= a) continue;
          ctx.globalAlpha = 0.12 + 0.78 * (p + 1) / P;
          ctx.beginPath();
          let on = false;
          for (let q = a; q <= b; q++) {
            const x = px(q, k), y = py(q, k);
            if (!fin(x) || !fin(y)) { on = false; continue; }
            if (on) ctx.lineTo(sx(x), sy(y)); else ctx.moveTo(sx(x), sy(y));
            on = true;
          }
          ctx.stroke();
        }
      }
      ctx.globalAlpha = 1;
    }
    // Safety circles (radius half the distance kept), under the agents.
    if (ui.safety && ui.safety.checked) {
      ctx.lineWidth = 1.25; ctx.setLineDash([5, 3]); ctx.globalAlpha = 0.8;
      for (let k = 0; k < S; k++) {
        const x = px(r, k), y = py(r, k);
        if (!fin(x) || !fin(y)) continue;
        ctx.strokeStyle = colour(k);
        ctx.beginPath(); ctx.arc(sx(x), sy(y), SAFE * view.scale, 0, 2 * Math.PI); ctx.stroke();
      }
      ctx.setLineDash([]); ctx.globalAlpha = 1;
    }
    // The target, then the agents on top (robots: triangles along their headings).
    if (fin(x0) && fin(y0)) { ctx.fillStyle = "#000"; ctx.fillRect(sx(x0) - 5, sy(y0) - 5, 10, 10); }
    for (let k = 0; k < S; k++) {
      const x = px(r, k), y = py(r, k);
      if (!fin(x) || !fin(y)) continue;
      ctx.fillStyle = colour(k);
      ctx.beginPath();
      const th = HD ? HD[r * S + k] : NaN;
      if (fin(th)) robotPath(ctx, sx(x), sy(y), th, rad); else ctx.arc(sx(x), sy(y), rad, 0, 2 * Math.PI);
      ctx.fill();
      if (S <= 50) { ctx.strokeStyle = k === state.hover ? "#000" : "rgba(0,0,0,0.8)"; ctx.lineWidth = k === state.hover ? 2.5 : 1; ctx.stroke(); }
    }
  }

  // A robot: the triangle formctl-viz draws in the GIF (shapes.rs,
  // robot_triangle), its centroid at (cx, cy) in CSS px, pointing along th.
  function robotPath(ctx, cx, cy, th, size) {
    const len = D.robotGlyph.length * size, half = D.robotGlyph.width * size / 2;
    const dx = Math.cos(th), dy = -Math.sin(th); // screen y points down
    const bx = cx - len / 3 * dx, by = cy - len / 3 * dy;
    ctx.moveTo(cx + 2 * len / 3 * dx, cy + 2 * len / 3 * dy);
    ctx.lineTo(bx - half * dy, by + half * dx);
    ctx.lineTo(bx + half * dy, by - half * dx);
    ctx.closePath();
  }

  // ---- the error panels, drawn once; a cursor marks the current time
  const plots = document.getElementById("plots");
  const pctx = plots.getContext("2d");
  const still = document.createElement("canvas");
  const panels = [];
  (function buildPanels() {
    const radial = [];
    for (let k = 0; k < S; k++) {
      const v = new Float64Array(R);
      for (let r = 0; r < R; r++) v[r] = Math.hypot(REL[2 * (r * S + k)], REL[2 * (r * S + k) + 1]) - D.radii[k];
      radial.push({ v: v, colour: colour(k), width: S > 10 ? 1 : 1.6 });
    }
    panels.push({ caption: "radial error ρᵢ − Rᵢ", series: radial });
    if (SP) {
      const sp = [];
      for (let k = 0; k < E; k++) {
        const v = new Float64Array(R);
        for (let r = 0; r < R; r++) v[r] = SP[r * E + k];
        sp.push({ v: v, colour: D.palette[k % D.palette.length], width: E > 10 ? 1 : 1.6 });
      }
      panels.push({ caption: "spacing error α̂ᵢⱼ − dᵢⱼ (rad)", series: sp });
    }
    const dist = [];
    if (S <= 64 && S === D.agents) {
      let n = 0;
      for (let i = 0; i < S; i++) for (let j = i + 1; j < S; j++) {
        const v = new Float64Array(R);
        for (let r = 0; r < R; r++) v[r] = Math.hypot(REL[2 * (r * S + i)] - REL[2 * (r * S + j)], REL[2 * (r * S + i) + 1] - REL[2 * (r * S + j) + 1]);
        dist.push({ v: v, colour: D.palette[n++ % D.palette.length], width: 0.8 });
      }
    }
    if (MP) dist.push({ v: MP, colour: "#000", width: 2.5 });
    if (dist.length) panels.push({ caption: "pairwise distance |pᵢ − pⱼ|" + (MP ? " (bold: the closest pair)" : ""), series: dist });
    for (const p of panels) {
      let lo = 0, hi = 0;
      for (const s of p.series) for (let r = 0; r < R; r++) { const v = s.v[r]; if (fin(v)) { lo = Math.min(lo, v); hi = Math.max(hi, v); } }
      const pad = (hi - lo || 1) * 0.07;
      p.lo = lo - pad; p.hi = hi + pad;
    }
  })();
  const PL = { left: 56, right: 10, top: 22, gap: 30, bottom: 28 };
  function panelBox(k, w, h) {
    const ph = (h - PL.top - PL.bottom - PL.gap * (panels.length - 1)) / panels.length;
    const y0 = PL.top + k * (ph + PL.gap);
    return { x0: PL.left, x1: w - PL.right, y0: y0, y1: y0 + ph };
  }
  const tx = (t, b) => b.x0 + (t - T[0]) / (dur || 1) * (b.x1 - b.x0);
  function layoutPlots() {
    const dpr = window.devicePixelRatio || 1;
    const w = plots.clientWidth || 400, h = Math.max(300, Math.round(w * 1.05));
    plots.style.height = h + "px";
    for (const c of [plots, still]) { c.width = Math.round(w * dpr); c.height = Math.round(h * dpr); }
    const ctx = still.getContext("2d");
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    ctx.fillStyle = "#fff"; ctx.fillRect(0, 0, w, h);
    ctx.font = "11px 'DejaVu Sans', sans-serif";
    const tstep = niceStep(dur || 1, 8);
    panels.forEach((p, k) => {
      const b = panelBox(k, w, h);
      const vy = (v) => b.y1 - (v - p.lo) / (p.hi - p.lo) * (b.y1 - b.y0);
      ctx.strokeStyle = "#e6e6e6"; ctx.lineWidth = 1; ctx.fillStyle = "#555";
      const ystep = niceStep(p.hi - p.lo, 5);
      ctx.textAlign = "right"; ctx.textBaseline = "middle";
      for (let v = Math.ceil(p.lo / ystep) * ystep; v <= p.hi; v += ystep) {
        const y = Math.round(vy(v)) + 0.5;
        ctx.beginPath(); ctx.moveTo(b.x0, y); ctx.lineTo(b.x1, y); ctx.stroke();
        ctx.fillText(label(v, ystep), b.x0 - 4, y);
      }
      ctx.textAlign = "center"; ctx.textBaseline = "top";
      for (let v = Math.ceil(T[0] / tstep) * tstep; v <= T[R - 1] + 1e-9; v += tstep) {
        const x = Math.round(tx(v, b)) + 0.5;
        ctx.beginPath(); ctx.moveTo(x, b.y0); ctx.lineTo(x, b.y1); ctx.stroke();
        if (k === panels.length - 1) ctx.fillText(label(v, tstep), x, b.y1 + 3);
      }
      ctx.save();
      ctx.beginPath(); ctx.rect(b.x0, b.y0, b.x1 - b.x0, b.y1 - b.y0); ctx.clip();
      const every = Math.max(1, Math.floor(R / (2 * (b.x1 - b.x0))));
      for (const s of p.series) {
        ctx.strokeStyle = s.colour; ctx.lineWidth = s.width; ctx.beginPath();
        let on = false;
        for (let r = 0; r < R; r += every) {
          const v = s.v[r];
          if (!fin(v)) { on = false; continue; }
          if (on) ctx.lineTo(tx(T[r], b), vy(v)); else ctx.moveTo(tx(T[r], b), vy(v));
          on = true;
        }
        ctx.stroke();
      }
      ctx.restore();
      ctx.strokeStyle = "#000"; ctx.lineWidth = 1; ctx.strokeRect(b.x0 + 0.5, b.y0 + 0.5, b.x1 - b.x0, b.y1 - b.y0);
      ctx.fillStyle = "#222"; ctx.textAlign = "left"; ctx.textBaseline = "bottom";
      ctx.font = "12px 'DejaVu Sans', sans-serif";
      ctx.fillText(p.caption, b.x0, b.y0 - 4);
      ctx.font = "11px 'DejaVu Sans', sans-serif";
    });
    ctx.textAlign = "center"; ctx.textBaseline = "bottom";
    ctx.fillText("t (s)", (PL.left + w - PL.right) / 2, h - 1);
  }
  function drawPlots() {
    const dpr = window.devicePixelRatio || 1;
    pctx.setTransform(1, 0, 0, 1, 0, 0);
    pctx.drawImage(still, 0, 0);
    pctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    const w = plots.width / dpr, h = plots.height / dpr;
    pctx.strokeStyle = "rgba(200,0,0,0.85)"; pctx.lineWidth = 1.5;
    panels.forEach((p, k) => {
      const b = panelBox(k, w, h), x = tx(T[state.frame], b);
      pctx.beginPath(); pctx.moveTo(x, b.y0); pctx.lineTo(x, b.y1); pctx.stroke();
    });
  }

  // ---- time
  function show() {
    ui.slider.value = String(state.frame);
    ui.clock.textContent = "t = " + T[state.frame].toFixed(2) + " s";
    drawArena();
    drawPlots();
    updateTip();
  }
  function seek(t) {
    const tt = Number(t);
    state.t = fin(tt) ? Math.min(Math.max(tt, T[0]), T[R - 1]) : T[0];
    state.frame = recordAt(state.t);
    show();
    return state.frame;
  }
  function step(n) { pause(); state.frame = Math.min(R - 1, Math.max(0, state.frame + n)); state.t = T[state.frame]; show(); }
  function tick(now) {
    if (!state.playing) return;
    if (state.last !== null) {
      state.t += (now - state.last) / 1000 * Number(ui.speed.value);
      if (state.t >= T[R - 1]) { state.t = T[R - 1]; state.playing = false; ui.play.textContent = "play"; }
      state.frame = recordAt(state.t);
      show();
    }
    state.last = now;
    if (state.playing) requestAnimationFrame(tick);
  }
  function play() {
    if (state.playing) return;
    if (state.frame >= R - 1) state.t = T[0];
    state.playing = true; state.last = null; ui.play.textContent = "pause";
    requestAnimationFrame(tick);
  }
  function pause() { state.playing = false; ui.play.textContent = "play"; }

  ui.play.addEventListener("click", () => (state.playing ? pause() : play()));
  ui.back.addEventListener("click", () => step(-1));
  ui.fwd.addEventListener("click", () => step(1));
  ui.slider.addEventListener("input", () => { pause(); state.frame = Number(ui.slider.value); state.t = T[state.frame]; show(); });
  for (const box of [ui.trails, ui.ghost, ui.edges, ui.safety]) if (box) box.addEventListener("change", show);
  document.addEventListener("keydown", (ev) => {
    const tag = ev.target && ev.target.tagName;
    if (tag === "SELECT" || (tag === "INPUT" && ev.target.type !== "range" && ev.target.type !== "checkbox")) return;
    if (ev.key === " ") { ev.preventDefault(); state.playing ? pause() : play(); }
    else if (ev.key === "ArrowLeft") { ev.preventDefault(); step(ev.shiftKey ? -10 : -1); }
    else if (ev.key === "ArrowRight") { ev.preventDefault(); step(ev.shiftKey ? 10 : 1); }
    else if (ev.key === "Home") { ev.preventDefault(); step(-R); }
    else if (ev.key === "End") { ev.preventDefault(); step(R); }
  });

  // ---- hover: an agent's number, radius and errors
  const fmt = (v) => (fin(v) ? (Math.abs(v) >= 1e-3 && Math.abs(v) < 1e4 ? v.toFixed(4) : v.toExponential(2)) : String(v)).replace(/-/g, "−");
  let mouse = null;
  function updateTip() {
    const prev = state.hover;
    state.hover = -1;
    if (mouse) {
      let best = 12;
      for (let k = 0; k < S; k++) {
        const d = Math.hypot(sx(px(state.frame, k)) - mouse.x, sy(py(state.frame, k)) - mouse.y);
        if (d < best) { best = d; state.hover = k; }
      }
    }
    const k = state.hover, r = state.frame;
    if (k < 0) { ui.tip.hidden = true; if (prev >= 0) drawArena(); return; }
    const rho = Math.hypot(REL[2 * (r * S + k)], REL[2 * (r * S + k) + 1]);
    const lines = [(HD ? "robot " + D.agentNumbers[k] + " (its controlled point)" : "agent " + D.agentNumbers[k]), "ρ = " + fmt(rho) + "   (R = " + fmt(D.radii[k]) + ")", "ρ − R = " + fmt(rho - D.radii[k])];
    if (HD) lines.push("θ = " + fmt(HD[r * S + k]) + " rad");
    if (SP) D.edges.forEach((e, q) => { if (e[0] === k) lines.push("α̂ − d, " + e[2] + "→" + e[3] + ": " + fmt(SP[r * E + q]) + " rad"); });
    ui.tip.textContent = lines.join("\n");
    ui.tip.hidden = false;
    ui.tip.style.left = Math.min(mouse.x + 14, view.w - 180) + "px";
    ui.tip.style.top = (mouse.y + 14) + "px";
    if (prev !== k) drawArena();
  }
  arena.addEventListener("mousemove", (ev) => {
    const b = arena.getBoundingClientRect();
    mouse = { x: ev.clientX - b.left, y: ev.clientY - b.top };
    updateTip();
  });
  arena.addEventListener("mouseleave", () => { mouse = null; updateTip(); });

  // Lay out again whenever a canvas changes size (a scroll bar appearing,
  // the window resized).
  const sized = { a: 0, p: 0 };
  const relayout = () => {
    if (arena.clientWidth === sized.a && plots.clientWidth === sized.p) return;
    sized.a = arena.clientWidth; sized.p = plots.clientWidth;
    layoutArena(); layoutPlots(); show();
  };
  if (window.ResizeObserver) new ResizeObserver(relayout).observe(document.body);
  window.addEventListener("resize", relayout);
  relayout();

  window.formctl = {
    get t() { return T[state.frame]; },
    get frame() { return state.frame; },
    frames: R,
    times: Array.from(T),
    agentNumbers: D.agentNumbers.slice(),
    decimated: D.decimated,
    positions(frame) {
      const r = Math.min(R - 1, Math.max(0, frame | 0)), out = [];
      for (let k = 0; k < S; k++) out.push([px(r, k), py(r, k)]);
      return out;
    },
    target(frame) { const r = Math.min(R - 1, Math.max(0, frame | 0)); return [TG[2 * r], TG[2 * r + 1]]; },
    // Unicycles' headings (rad, wrapped to [-π, π]) of the kept robots, or null.
    headings(frame) {
      if (!HD) return null;
      const r = Math.min(R - 1, Math.max(0, frame | 0));
      return Array.from(HD.subarray(r * S, (r + 1) * S));
    },
    // The safety distance the barrier keeps between points (circles of half of it), or null.
    safetyRadius: D.safety ? D.safety.distance : null,
    // The robots' triangle in CSS px (centroid on the point), or null.
    robotGlyph: HD ? { length: D.robotGlyph.length * RAD, width: D.robotGlyph.width * RAD } : null,
    seek: seek,
    play: play,
    pause: pause,
    toClient(x, y) {
      const b = arena.getBoundingClientRect(), k = b.width / view.w;
      return [b.left + sx(x) * k, b.top + sy(y) * k];
    },
    colour(k) { return colour(k); },
  };
})();
