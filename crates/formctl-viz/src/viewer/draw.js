"use strict";
// formctl's drawing on a canvas: one module for the run viewer (view.html,
// inlined by formctl_viz::viewer) and the playground (inlined by
// scripts/build-playground). It draws what it is handed and keeps no state
// of a run: the pages own their data, their controls and their time.
// World coordinates go through a view (viewFor); sizes are CSS px.
const formctlDraw = (function () {
  const fin = Number.isFinite;
  // The matplotlib tab10 palette and the robots' triangle (its length and
  // width per unit of dot radius), as formctl-viz's figures and GIF draw
  // them (plot::PALETTE, shapes::ROBOT_LENGTH and ROBOT_WIDTH; a test of
  // formctl-viz keeps them equal).
  const PALETTE = ["rgb(31,119,180)", "rgb(255,127,14)", "rgb(44,160,44)", "rgb(214,39,40)", "rgb(148,103,189)",
    "rgb(140,86,75)", "rgb(227,119,194)", "rgb(127,127,127)", "rgb(188,189,34)", "rgb(23,190,207)"];
  const ROBOT_GLYPH = { length: 2.9, width: 2.2 };
  const FONT = "11px 'DejaVu Sans', sans-serif";
  const CAPTION_FONT = "12px 'DejaVu Sans', sans-serif";
  const MARGIN = 34; // the arena's margin (CSS px) for tick labels

  // A round step of about span / n: 1, 2 or 5 times a power of ten.
  function niceStep(span, n) {
    const raw = Math.abs(span / n);
    if (!(raw > 0) || !fin(raw)) return 1;
    const mag = Math.pow(10, Math.floor(Math.log10(raw)));
    for (const m of [1, 2, 5, 10]) if (m * mag >= raw * (1 - 1e-9)) return m * mag;
    return 10 * mag;
  }
  // A tick's label, with the decimals its step needs and a true minus.
  function label(v, step) {
    const d = Math.max(0, -Math.floor(Math.log10(step) + 1e-9));
    return (Math.abs(v) < step * 1e-6 ? 0 : v).toFixed(Math.min(d, 6)).replace(/-/g, "−");
  }

  // The last index r with T[r] <= t among the first R (0 before the start).
  function recordAt(T, R, t) {
    let lo = 0, hi = R;
    while (lo < hi) { const m = (lo + hi) >> 1; if (T[m] <= t) lo = m + 1; else hi = m; }
    return Math.max(0, lo - 1);
  }

  // A box that grows to hold points (non-finite ones ignored); box() is
  // at least 2 wide and high when it holds nothing or one point.
  function bounds() {
    let xmin = Infinity, xmax = -Infinity, ymin = Infinity, ymax = -Infinity;
    return {
      grow(x, y) { if (fin(x) && fin(y)) { xmin = Math.min(xmin, x); xmax = Math.max(xmax, x); ymin = Math.min(ymin, y); ymax = Math.max(ymax, y); } },
      box() {
        let b = { xmin, xmax, ymin, ymax };
        if (!(b.xmax >= b.xmin)) b = { xmin: -1, xmax: 1, ymin: -1, ymax: 1 };
        if (b.xmax - b.xmin < 1e-9) { b.xmin -= 1; b.xmax += 1; }
        if (b.ymax - b.ymin < 1e-9) { b.ymin -= 1; b.ymax += 1; }
        return b;
      },
    };
  }

  // A view: world to screen (sx, sy) and back (wx, wy).
  function viewFor() {
    const v = { w: 0, h: 0, scale: 1, cx: 0, cy: 0 };
    v.sx = (x) => v.w / 2 + (x - v.cx) * v.scale;
    v.sy = (y) => v.h / 2 - (y - v.cy) * v.scale;
    v.wx = (x) => v.cx + (x - v.w / 2) / v.scale;
    v.wy = (y) => v.cy - (y - v.h / 2) / v.scale;
    return v;
  }

  // Sizes the canvas to its width (the height from the box's aspect, at
  // most 72% of the window) for the device's pixels, fits the box in `view`
  // and returns the context, scaled to CSS px.
  function layoutArena(canvas, view, box) {
    const dpr = window.devicePixelRatio || 1;
    const w = canvas.clientWidth || 600;
    const aspect = Math.min(2, Math.max(0.5, (box.xmax - box.xmin) / (box.ymax - box.ymin)));
    const h = Math.round(Math.min(w / aspect, window.innerHeight * 0.72));
    canvas.style.height = h + "px";
    canvas.width = Math.round(w * dpr); canvas.height = Math.round(h * dpr);
    const ctx = canvas.getContext("2d");
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    view.w = w; view.h = h;
    view.scale = Math.min((w - 2 * MARGIN) / (box.xmax - box.xmin), (h - 2 * MARGIN) / (box.ymax - box.ymin)) / 1.04;
    view.cx = (box.xmin + box.xmax) / 2; view.cy = (box.ymin + box.ymax) / 2;
    return ctx;
  }

  // A white arena with a grid of round steps, labelled along two edges.
  function grid(ctx, view) {
    ctx.fillStyle = "#fff"; ctx.fillRect(0, 0, view.w, view.h);
    const step = niceStep(Math.max(view.w, view.h) / view.scale, 10);
    ctx.strokeStyle = "#e2e2e2"; ctx.lineWidth = 1; ctx.fillStyle = "#555";
    ctx.font = FONT;
    const x0 = view.wx(0), x1 = view.wx(view.w), y1 = view.wy(0), y0 = view.wy(view.h);
    ctx.textAlign = "center"; ctx.textBaseline = "bottom";
    for (let v = Math.ceil(x0 / step) * step; v <= x1; v += step) {
      const x = Math.round(view.sx(v)) + 0.5;
      ctx.beginPath(); ctx.moveTo(x, 0); ctx.lineTo(x, view.h); ctx.stroke();
      ctx.fillText(label(v, step), x, view.h - 2);
    }
    ctx.textAlign = "left"; ctx.textBaseline = "middle";
    for (let v = Math.ceil(y0 / step) * step; v <= y1; v += step) {
      const y = Math.round(view.sy(v)) + 0.5;
      ctx.beginPath(); ctx.moveTo(0, y); ctx.lineTo(view.w, y); ctx.stroke();
      ctx.fillText(label(v, step), 3, y);
    }
  }

  // A polyline through at(q) = [x, y] for q = 0, every, 2 every, ... < n,
  // lifting the pen at non-finite points.
  function polyline(ctx, view, n, at, every) {
    ctx.beginPath();
    let on = false;
    for (let q = 0; q < n; q += every || 1) {
      const [x, y] = at(q);
      if (!fin(x) || !fin(y)) { on = false; continue; }
      if (on) ctx.lineTo(view.sx(x), view.sy(y)); else ctx.moveTo(view.sx(x), view.sy(y));
      on = true;
    }
    ctx.stroke();
  }

  // The target's whole path (at(q), q < n), dashed grey.
  function targetPath(ctx, view, n, at, every) {
    ctx.strokeStyle = "#999"; ctx.lineWidth = 1.5; ctx.setLineDash([6, 4]);
    polyline(ctx, view, n, at, every);
    ctx.setLineDash([]);
  }

  // The best rotation (rad) of the formation `points` onto the agents'
  // offsets from the target, rel(k) = [dx, dy] (least squares).
  function ghostRotation(points, rel) {
    let c = 0, d = 0;
    points.forEach((q, k) => {
      const [ex, ey] = rel(k);
      if (!fin(ex) || !fin(ey)) return;
      c += q[0] * ey - q[1] * ex; d += q[0] * ex + q[1] * ey;
    });
    return c === 0 && d === 0 ? 0 : Math.atan2(c, d);
  }

  // The ghost: a ring at every desired point (world), agent k's colour.
  function ghost(ctx, view, points, colour, rad) {
    ctx.lineWidth = 1.5; ctx.globalAlpha = 0.55;
    points.forEach((g, k) => {
      if (!fin(g[0]) || !fin(g[1])) return;
      ctx.strokeStyle = colour(k);
      ctx.beginPath(); ctx.arc(view.sx(g[0]), view.sy(g[1]), rad * 1.5, 0, 2 * Math.PI); ctx.stroke();
    });
    ctx.globalAlpha = 1;
  }

  // Edges [i, j] as arrows from the measured agent j to the measuring
  // agent i, at(k) = [x, y] (world) or null; too short ones are left out.
  function edgeArrows(ctx, view, edges, at, rad) {
    ctx.strokeStyle = "#666"; ctx.fillStyle = "#666"; ctx.lineWidth = 1;
    for (const [i, j] of edges) {
      const a = at(j), b = at(i);
      if (!a || !b) continue;
      const ax = view.sx(a[0]), ay = view.sy(a[1]), bx = view.sx(b[0]), by = view.sy(b[1]);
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

  // Trails of n agents over records start..r, fading into the past in
  // `pieces` steps; at(q, k) = [x, y].
  function trails(ctx, view, n, start, r, pieces, at, colour) {
    const span = r - start;
    ctx.lineWidth = 2; ctx.lineJoin = "round";
    for (let k = 0; k < n; k++) {
      ctx.strokeStyle = colour(k);
      for (let p = 0; p < pieces; p++) {
        const a = start + Math.floor(span * p / pieces), b = Math.min(r, start + Math.floor(span * (p + 1) / pieces));
        if (b <= a) continue;
        ctx.globalAlpha = 0.12 + 0.78 * (p + 1) / pieces;
        polyline(ctx, view, b - a + 1, (q) => at(a + q, k));
      }
    }
    ctx.globalAlpha = 1;
  }

  // A dashed circle of `radius` (world) around each agent, under them:
  // half the distance a barrier keeps, so two circles touch at it.
  function safetyCircles(ctx, view, n, at, colour, radius) {
    ctx.lineWidth = 1.25; ctx.setLineDash([5, 3]); ctx.globalAlpha = 0.8;
    for (let k = 0; k < n; k++) {
      const [x, y] = at(k);
      if (!fin(x) || !fin(y)) continue;
      ctx.strokeStyle = colour(k);
      ctx.beginPath(); ctx.arc(view.sx(x), view.sy(y), radius * view.scale, 0, 2 * Math.PI); ctx.stroke();
    }
    ctx.setLineDash([]); ctx.globalAlpha = 1;
  }

  // The target: a black square.
  function target(ctx, view, x, y) {
    if (fin(x) && fin(y)) { ctx.fillStyle = "#000"; ctx.fillRect(view.sx(x) - 5, view.sy(y) - 5, 10, 10); }
  }

  // A robot: the triangle formctl-viz draws in the GIF (shapes.rs,
  // robot_triangle), its centroid at (cx, cy) in CSS px, pointing along th.
  function robotPath(ctx, cx, cy, th, size, glyph) {
    const len = glyph.length * size, half = glyph.width * size / 2;
    const dx = Math.cos(th), dy = -Math.sin(th); // screen y points down
    const bx = cx - len / 3 * dx, by = cy - len / 3 * dy;
    ctx.moveTo(cx + 2 * len / 3 * dx, cy + 2 * len / 3 * dy);
    ctx.lineTo(bx - half * dy, by + half * dx);
    ctx.lineTo(bx + half * dy, by - half * dx);
    ctx.closePath();
  }

  // The agents: robots (heading(k) finite) as triangles along their
  // headings, others as dots of radius `rad`, outlined up to 50 agents
  // (`hover` in bold); above 200 agents without headings, small squares
  // batched by colour. `glyph`: the triangle's proportions.
  function agents(ctx, view, n, at, heading, colour, rad, hover, glyph) {
    if (n > 200 && !fin(heading(0))) {
      for (let c = 0; c < PALETTE.length; c++) {
        ctx.fillStyle = colour(c); ctx.beginPath();
        for (let k = c; k < n; k += PALETTE.length) {
          const [wx, wy] = at(k), x = view.sx(wx), y = view.sy(wy);
          if (x > -2 && x < view.w + 2 && y > -2 && y < view.h + 2) ctx.rect(x - rad, y - rad, 2 * rad, 2 * rad);
        }
        ctx.fill();
      }
      return;
    }
    for (let k = 0; k < n; k++) {
      const [x, y] = at(k);
      if (!fin(x) || !fin(y) || Math.abs(x) > 1e9 || Math.abs(y) > 1e9) continue;
      ctx.fillStyle = colour(k);
      ctx.beginPath();
      const th = heading(k);
      if (fin(th)) robotPath(ctx, view.sx(x), view.sy(y), th, rad, glyph || ROBOT_GLYPH);
      else ctx.arc(view.sx(x), view.sy(y), rad, 0, 2 * Math.PI);
      ctx.fill();
      if (n <= 50) { ctx.strokeStyle = k === hover ? "#000" : "rgba(0,0,0,0.8)"; ctx.lineWidth = k === hover ? 2.5 : 1; ctx.stroke(); }
    }
  }

  // ---- error panels against time, stacked
  const PANEL = { left: 56, right: 10, top: 22, gap: 30, bottom: 28 };
  // Panel k of `count` in a w x h canvas (CSS px).
  function panelBox(count, k, w, h) {
    const ph = (h - PANEL.top - PANEL.bottom - PANEL.gap * (count - 1)) / count;
    const y0 = PANEL.top + k * (ph + PANEL.gap);
    return { x0: PANEL.left, x1: w - PANEL.right, y0, y1: y0 + ph };
  }
  // Sets p.lo and p.hi to hold p's finite values below 1e6 of the first R
  // (and +-p.tol when it has a tolerance), padded by 7%.
  function panelRange(p, R) {
    let lo = p.tol ? -p.tol : 0, hi = p.tol ? p.tol : 0;
    for (const s of p.series) for (let r = 0; r < R; r++) { const v = s.v[r]; if (fin(v) && Math.abs(v) < 1e6) { lo = Math.min(lo, v); hi = Math.max(hi, v); } }
    const pad = (hi - lo || 1) * 0.07;
    p.lo = lo - pad; p.hi = hi + pad;
  }
  // The panels ({caption, series: [{v, colour, width}], lo, hi, tol?}) of
  // the records T[0..R) on a w x h context: grids, ticks, the tolerance
  // band when a panel has one, the series, frames and captions.
  function panels(ctx, w, h, list, T, R) {
    const t0 = R ? T[0] : 0, dur = R ? T[R - 1] - T[0] : 0;
    const tx = (t, b) => b.x0 + (t - t0) / (dur || 1) * (b.x1 - b.x0);
    ctx.fillStyle = "#fff"; ctx.fillRect(0, 0, w, h);
    ctx.font = FONT;
    const tstep = niceStep(dur || 1, 8);
    list.forEach((p, k) => {
      const b = panelBox(list.length, k, w, h);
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
      for (let v = Math.ceil(t0 / tstep) * tstep; v <= t0 + dur + 1e-9; v += tstep) {
        const x = Math.round(tx(v, b)) + 0.5;
        ctx.beginPath(); ctx.moveTo(x, b.y0); ctx.lineTo(x, b.y1); ctx.stroke();
        if (k === list.length - 1) ctx.fillText(label(v, tstep), x, b.y1 + 3);
      }
      ctx.save();
      ctx.beginPath(); ctx.rect(b.x0, b.y0, b.x1 - b.x0, b.y1 - b.y0); ctx.clip();
      if (p.tol) {
        ctx.fillStyle = "rgba(44,160,44,0.12)";
        ctx.fillRect(b.x0, vy(p.tol), b.x1 - b.x0, vy(-p.tol) - vy(p.tol));
        ctx.strokeStyle = "rgba(44,160,44,0.9)"; ctx.setLineDash([4, 3]);
        for (const v of [p.tol, -p.tol]) { ctx.beginPath(); ctx.moveTo(b.x0, vy(v)); ctx.lineTo(b.x1, vy(v)); ctx.stroke(); }
        ctx.setLineDash([]);
      }
      const every = Math.max(1, Math.floor(R / (2 * (b.x1 - b.x0))));
      for (const s of p.series) {
        ctx.strokeStyle = s.colour; ctx.lineWidth = s.width; ctx.beginPath();
        let on = false;
        for (let r = 0; r < R; r += every) {
          const v = s.v[r];
          if (!fin(v)) { on = false; continue; }
          const y = Math.max(-1e4, Math.min(1e4, vy(v)));
          if (on) ctx.lineTo(tx(T[r], b), y); else ctx.moveTo(tx(T[r], b), y);
          on = true;
        }
        ctx.stroke();
      }
      ctx.restore();
      ctx.strokeStyle = "#000"; ctx.lineWidth = 1; ctx.strokeRect(b.x0 + 0.5, b.y0 + 0.5, b.x1 - b.x0, b.y1 - b.y0);
      ctx.fillStyle = "#222"; ctx.textAlign = "left"; ctx.textBaseline = "bottom";
      ctx.font = CAPTION_FONT;
      ctx.fillText(p.caption + (p.tol ? " · tolerance ±" + p.tol : ""), b.x0, b.y0 - 4);
      ctx.font = FONT;
    });
    ctx.textAlign = "center"; ctx.textBaseline = "bottom"; ctx.fillStyle = "#222";
    ctx.fillText("t (s)", (PANEL.left + w - PANEL.right) / 2, h - 1);
    return tx;
  }

  return {
    PALETTE, ROBOT_GLYPH, niceStep, label, recordAt, bounds, viewFor, layoutArena, grid, polyline, targetPath,
    ghostRotation, ghost, edgeArrows, trails, safetyCircles, target, robotPath, agents, panelBox, panelRange, panels,
  };
})();
