"use strict";
// formctl's run viewer: hand-written, no dependencies. The data are in the
// <script id="formctl-data"> element (see formctl_viz::viewer); the drawing
// is formctlDraw's (draw.js, inlined before this script).
(function () {
  const Draw = formctlDraw;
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
  const recordAt = (t) => Draw.recordAt(T, R, t);

  // Arena bounds: every position, and the ghost's reach around the target.
  let reach = 0;
  for (const q of D.formation) reach = Math.max(reach, Math.hypot(q[0], q[1]));
  const fit = Draw.bounds();
  const grown = (x, y) => { fit.grow(x - SAFE, y - SAFE); fit.grow(x + SAFE, y + SAFE); }; // with its safety circle
  for (let r = 0; r < R; r++) {
    const x0 = TG[2 * r], y0 = TG[2 * r + 1];
    fit.grow(x0 - reach, y0 - reach); fit.grow(x0 + reach, y0 + reach);
    for (let k = 0; k < S; k++) grown(px(r, k), py(r, k));
  }
  const box = fit.box();

  // ---- the arena
  const arena = document.getElementById("arena");
  let actx = arena.getContext("2d");
  const view = Draw.viewFor();
  const layoutArena = () => { actx = Draw.layoutArena(arena, view, box); };
  const sx = view.sx, sy = view.sy;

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

  const ghostRotation = (r) => Draw.ghostRotation(D.formation, (k) => [REL[2 * (r * S + k)], REL[2 * (r * S + k) + 1]]);
  const at = (r) => (k) => [px(r, k), py(r, k)];

  function drawArena() {
    const ctx = actx, r = state.frame, rad = RAD;
    Draw.grid(ctx, view);
    Draw.targetPath(ctx, view, R, (q) => [TG[2 * q], TG[2 * q + 1]]);
    const x0 = TG[2 * r], y0 = TG[2 * r + 1];
    // The ghost: the desired formation around the target, best rotation.
    if (ui.ghost.checked && D.formation.length === S && fin(x0) && fin(y0)) {
      const th = ghostRotation(r), c = Math.cos(th), s = Math.sin(th);
      Draw.ghost(ctx, view, D.formation.map((q) => [x0 + c * q[0] - s * q[1], y0 + s * q[0] + c * q[1]]), colour, rad);
    }
    if (ui.edges.checked) Draw.edgeArrows(ctx, view, D.edges.filter(([i, j]) => i !== null && j !== null), at(r), rad);
    if (ui.trails.checked && S <= 200 && r > 0) Draw.trails(ctx, view, S, recordAt(T[r] - D.trailFraction * dur), r, 8, (q, k) => [px(q, k), py(q, k)], colour);
    if (ui.safety && ui.safety.checked) Draw.safetyCircles(ctx, view, S, at(r), colour, SAFE);
    Draw.target(ctx, view, x0, y0);
    Draw.agents(ctx, view, S, at(r), (k) => (HD ? HD[r * S + k] : NaN), colour, rad, state.hover, D.robotGlyph);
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
    for (const p of panels) Draw.panelRange(p, R);
  })();
  let tx = () => 0;
  function layoutPlots() {
    const dpr = window.devicePixelRatio || 1;
    const w = plots.clientWidth || 400, h = Math.max(300, Math.round(w * 1.05));
    plots.style.height = h + "px";
    for (const c of [plots, still]) { c.width = Math.round(w * dpr); c.height = Math.round(h * dpr); }
    const ctx = still.getContext("2d");
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    tx = Draw.panels(ctx, w, h, panels, T, R);
  }
  function drawPlots() {
    const dpr = window.devicePixelRatio || 1;
    pctx.setTransform(1, 0, 0, 1, 0, 0);
    pctx.drawImage(still, 0, 0);
    pctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    const w = plots.width / dpr, h = plots.height / dpr;
    pctx.strokeStyle = "rgba(200,0,0,0.85)"; pctx.lineWidth = 1.5;
    panels.forEach((p, k) => {
      const b = Draw.panelBox(panels.length, k, w, h), x = tx(T[state.frame], b);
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
