"use strict";
// formctl's playground: hand-written, no dependencies. Everything formctl
// computes (validation, the check report, the runs) comes from the wasm
// module (formctl-web); this script only edits the scenario through it,
// draws (with formctlDraw, the viewer's drawing: draw.js, inlined before
// this script), and keeps the scenario in the URL.
(async function () {
  const $ = (id) => document.getElementById(id);
  const fin = Number.isFinite;
  const Draw = formctlDraw, PALETTE = Draw.PALETTE;
  const colour = (k) => PALETTE[k % PALETTE.length];
  const TRAIL_FRACTION = 0.12; // of the run's duration, as the viewer's trails

  // ---- the module: gzip'd wasm, base64, inflated by the browser itself
  async function wasmBytes() {
    const b64 = $("formctl-wasm").textContent.trim();
    const s = atob(b64);
    const u = new Uint8Array(s.length);
    for (let i = 0; i < s.length; i++) u[i] = s.charCodeAt(i);
    const stream = new Blob([u]).stream().pipeThrough(new DecompressionStream("gzip"));
    return new Response(stream).arrayBuffer();
  }
  const wasmModule = await WebAssembly.compile(await wasmBytes());
  await wasm_bindgen({ module_or_path: wasmModule });
  const W = wasm_bindgen;
  const PRESETS = JSON.parse(W.presets());
  const pg = new W.Playground();

  // ---- the true stability boundaries of a large formation: in a worker
  // (the same module), so that the page keeps answering while they are
  // computed (seconds at 100 agents); a newer edit restarts it.
  const WORKER_MAIN = `
    let ready = null;
    self.onmessage = async (ev) => {
      const m = ev.data;
      if (m.module) { ready = wasm_bindgen({ module_or_path: m.module }); return; }
      await ready;
      const pg = new wasm_bindgen.Playground();
      const r = JSON.parse(pg.load(m.toml));
      const t0 = performance.now();
      const analysis = r.ok ? pg.analysis() : null;
      self.postMessage({ id: m.id, analysis: analysis, ms: performance.now() - t0 });
      pg.free();
    };`;
  const workerUrl = URL.createObjectURL(new Blob([$("formctl-glue").textContent, WORKER_MAIN], { type: "text/javascript" }));
  const boundaries = { worker: null, busy: false, id: 0, ms: 0 };
  function computeBoundaries() {
    if (boundaries.busy && boundaries.worker) { boundaries.worker.terminate(); boundaries.worker = null; }
    if (!boundaries.worker) {
      boundaries.worker = new Worker(workerUrl);
      boundaries.worker.postMessage({ module: wasmModule });
      boundaries.worker.onmessage = (ev) => {
        if (ev.data.id !== boundaries.id) return;
        boundaries.busy = false; boundaries.ms = ev.data.ms;
        if (ev.data.analysis) { S.analysis = JSON.parse(ev.data.analysis); S.pending = false; showAnalysis(); }
      };
      boundaries.worker.onerror = (e) => { boundaries.busy = false; $("took").textContent = "the boundaries could not be computed: " + e.message; };
    }
    boundaries.id++; boundaries.busy = true;
    boundaries.worker.postMessage({ id: boundaries.id, toml: pg.toml() });
  }

  // ---- the state the page draws: the last valid scenario and its run
  const S = {
    values: null, analysis: null, summary: null,
    T: new Float64Array(0), TG: new Float64Array(0), P: new Float64Array(0),
    RAD: new Float64Array(0), SPC: new Float64Array(0), HD: null, report: null, SAFE: 0,
    starts: [], formation: [], edges: [], weights: [], N: 0, E: 0, R: 0,
    t: 0, frame: 0, playing: false, last: null,
    runMs: 0, checkMs: 0,
  };

  // Numbers as TOML floats (an integer-looking value gets ".0").
  const fl = (x) => { const s = String(x); return /^-?\d+$/.test(s) ? s + ".0" : s; };
  const pair = (x, y) => "[" + fl(x) + ", " + fl(y) + "]";

  // ---- the one way the scenario changes: `--set` overrides through formctl
  const pending = new Map();
  let pendingFrame = 0;
  function edit(key, value, fromControl) {
    pending.set(key, { value: value, control: fromControl });
    if (!pendingFrame) pendingFrame = requestAnimationFrame(flush);
  }
  function flush() {
    pendingFrame = 0;
    if (!pending.size) return;
    const sets = Array.from(pending, ([k, v]) => k + "=" + v.value);
    pending.clear();
    apply(sets);
  }
  // Applies every `key=value` at once (all or nothing); shows the errors
  // next to their fields. Returns the module's answer.
  function apply(sets) {
    const r = JSON.parse(pg.set(sets.join("\n")));
    if (!r.ok) { showErrors(r.errors, sets); return r; }
    clearErrors();
    refresh(false);
    return r;
  }
  function load(text, fit) {
    const r = JSON.parse(pg.load(text));
    $("status").textContent = "";
    const list = $("load-errors");
    if (!r.ok) {
      list.replaceChildren(...r.errors.map((e) => li(e.field + ": " + e.message)));
      list.hidden = false;
      return r;
    }
    list.hidden = true;
    clearErrors();
    refresh(fit !== false);
    return r;
  }
  const li = (text) => { const e = document.createElement("li"); e.textContent = text; return e; };

  // ---- errors next to their fields
  function knobFor(field) {
    let best = null, len = -1;
    for (const k of document.querySelectorAll(".knob[data-key]")) {
      const key = k.dataset.key;
      if ((field === key || field.startsWith(key + ".") || field.startsWith(key + "[")) && key.length > len) { best = k; len = key.length; }
    }
    return best;
  }
  function showErrors(errors, sets) {
    clearErrors();
    const other = [];
    for (const e of errors) {
      let field = e.field;
      // A malformed override is reported on `--set`: put it on its key.
      if (field === "--set" && sets && sets.length === 1) field = sets[0].split("=")[0];
      const knob = knobFor(field);
      const table = field.split(/[.[]/)[0];
      const slot = knob ? knob.querySelector(".err")
        : document.querySelector('fieldset[data-table="' + table + '"] .table-err') || document.querySelector('[data-table-err="' + table + '"]');
      const text = e.field + ": " + e.message;
      if (slot) { slot.textContent = (slot.textContent ? slot.textContent + "\n" : "") + text; if (knob) knob.classList.add("bad"); }
      else other.push(text);
    }
    const list = $("other-errors");
    list.replaceChildren(...other.map(li));
    list.hidden = other.length === 0;
    S.errors = errors;
  }
  function clearErrors() {
    for (const e of document.querySelectorAll("aside .err")) e.textContent = "";
    for (const k of document.querySelectorAll(".knob.bad")) k.classList.remove("bad");
    $("other-errors").hidden = true;
    S.errors = [];
  }

  // ---- after every accepted change: values, analysis, the run, the URL
  function refresh(fit) {
    let t0 = performance.now();
    S.values = JSON.parse(pg.values());
    S.analysis = JSON.parse(pg.analysis_live());
    S.checkMs = performance.now() - t0;
    S.pending = !S.values.live_boundaries;
    if (S.pending) computeBoundaries();
    t0 = performance.now();
    S.summary = JSON.parse(pg.run());
    S.runId = (S.runId || 0) + 1;
    S.runMs = performance.now() - t0;
    // metrics.json of the run, its wall_time_s the time measured here.
    S.report = JSON.parse(pg.report(S.runMs / 1000));
    const hd = pg.headings();
    S.HD = hd.length ? hd : null;
    S.SAFE = S.report && S.report.safety ? S.report.safety.radius / 2 : 0;
    S.T = pg.times(); S.TG = pg.targets(); S.P = pg.positions();
    S.RAD = pg.radial_errors(); S.SPC = pg.spacing_errors();
    const st = pg.starts(), fm = pg.formation(), ed = pg.edges(), wt = pg.weights();
    S.N = S.values.agents; S.E = S.values.edges; S.R = S.T.length;
    S.starts = []; S.formation = []; S.edges = []; S.weights = Array.from(wt);
    for (let k = 0; k < S.N; k++) { S.starts.push([st[2 * k], st[2 * k + 1]]); S.formation.push([fm[2 * k], fm[2 * k + 1]]); }
    for (let k = 0; k < S.E; k++) S.edges.push([ed[2 * k], ed[2 * k + 1]]);
    S.frame = recordAt(S.t);
    if (fit || !view.fitted) fitView();
    showValues();
    showAnalysis();
    showSafety();
    buildPlots();
    saveToUrl();
    show();
  }

  // The last record at or before t.
  const recordAt = (t) => Draw.recordAt(S.T, S.R, t);
  const px = (r, k) => S.P[2 * (r * S.N + k)];
  const py = (r, k) => S.P[2 * (r * S.N + k) + 1];
  const duration = () => (S.R ? S.T[S.R - 1] - S.T[0] : 0);

  // ---- the controls show the scenario's values
  const shapeSel = document.querySelector('[data-key="formation.preset"] select');
  const graphSel = document.querySelector('[data-key="topology.preset"] select');
  const motionSel = document.querySelector('[data-key="target.motion"] select');
  const option = (sel, value, text) => { const o = document.createElement("option"); o.value = value; o.textContent = text || value; sel.append(o); };
  for (const s of PRESETS.shapes) option(shapeSel, s.name);
  option(shapeSel, "points", "points (custom)");
  for (const g of PRESETS.graphs) option(graphSel, g.name);
  option(graphSel, "measures", "edges (custom)");
  for (const m of PRESETS.motions) option(motionSel, m.name);
  for (const n of PRESETS.shipped) option($("shipped"), n);

  function setControl(key, value) {
    const knob = document.querySelector('.knob[data-key="' + key + '"]');
    if (!knob) return;
    for (const input of knob.querySelectorAll("input, select")) {
      if (input === document.activeElement && input.type !== "range") continue; // the user is typing
      if (input.type === "checkbox") input.checked = !!value;
      else input.value = value === null || value === undefined ? "" : String(value);
    }
  }
  function showValues() {
    const v = S.values, doc = v.doc || {};
    $("name").textContent = v.name;
    $("shipped").value = PRESETS.shipped.includes(v.name) && W.shipped(v.name) && sameAsShipped(v.name) ? v.name : "";
    for (const k of ["lambda", "gamma", "mu", "c"]) setControl("controller." + k, v[k]);
    setControl("simulation.mode", v.mode);
    setControl("simulation.period", v.period);
    document.querySelector('[data-key="simulation.period"]').hidden = v.mode !== "sampled";
    document.querySelector('[data-key="controller.compensate_hold"]').hidden = v.mode !== "sampled";
    setControl("controller.angle_error", v.angle_error);
    setControl("controller.compensate_hold", v.compensate_hold);
    const f = doc.formation || {};
    const shape = f.preset || "points";
    setControl("formation.preset", shape);
    setControl("formation.count", shape === "polygon" ? f.count : v.agents);
    setControl("formation.radius", f.radius === undefined ? "" : f.radius);
    document.querySelector('[data-key="formation.count"]').hidden = shape !== "polygon";
    document.querySelector('[data-key="formation.radius"]').hidden = shape !== "polygon";
    const t = doc.topology || {};
    setControl("topology.preset", t.preset || "measures");
    setControl("target.motion", v.motion);
    motionParams(v.motion, doc.target || {});
    setControl("simulation.duration", v.duration);
    setControl("simulation.tolerance", v.tolerance);
    const rnd = doc.initial && doc.initial.random;
    setControl("initial.random.seed", rnd ? rnd.seed : "");
    document.querySelector('[data-key="initial.random.seed"]').hidden = !rnd;
    const s = S.summary;
    $("run-line").textContent = s.ok
      ? S.N + " agents, " + S.E + " edges · " + v.mode + " law, " + s.engine + " engine · " + s.records + " records in " + S.runMs.toFixed(1) + " ms"
        + (s.diverged ? " · diverged at t = " + s.diverged.t + ": " + s.diverged.reason : "")
        + (s.convergence_time !== null && s.convergence_time !== undefined ? " · converged at t = " + s.convergence_time + " s" : " · not converged within tolerance")
      : "run failed: " + s.error;
  }

  // Whether the document is the shipped file of that name, unedited.
  const shippedDocs = new Map();
  function sameAsShipped(name) {
    if (!shippedDocs.has(name)) { const p = new W.Playground(); p.load(W.shipped(name)); shippedDocs.set(name, p.document()); p.free(); }
    return shippedDocs.get(name) === pg.document();
  }

  // The target's parameters: one field per key of the motion.
  let shownMotion = null;
  function motionParams(motion, target) {
    const box = $("motion-params");
    const m = PRESETS.motions.find((x) => x.name === motion);
    if (!m) { box.replaceChildren(); shownMotion = null; return; }
    if (shownMotion !== motion) {
      box.replaceChildren();
      for (const key of m.required.concat(m.optional)) {
        const knob = document.createElement("div");
        knob.className = "knob"; knob.dataset.key = "target." + key;
        const label = document.createElement("label");
        label.textContent = key + " ";
        const input = document.createElement("input");
        input.type = "text"; input.spellcheck = false;
        input.title = "a TOML value: a number, or [x, y]" + (key === "points" ? ", or [[x, y], ...]" : "");
        label.append(input);
        const err = document.createElement("span"); err.className = "err";
        knob.append(label, err);
        box.append(knob);
        input.addEventListener("input", () => { if (input.value.trim()) edit("target." + key, input.value.trim()); });
      }
      shownMotion = motion;
    }
    for (const key of m.required.concat(m.optional)) {
      const v = target[key];
      setControl("target." + key, v === undefined ? "" : tomlValue(v));
    }
  }
  const tomlValue = (v) => Array.isArray(v) ? "[" + v.map(tomlValue).join(", ") + "]" : typeof v === "number" ? fl(v) : JSON.stringify(v);

  // Default parameters for a newly chosen motion (the user edits them).
  const MOTION_DEFAULTS = {
    static: [], linear: ["target.velocity=[0.2, 0.0]"],
    sine: ["target.speed=0.2", "target.amplitude=1.0", "target.omega=0.2"],
    circle: ["target.center=[0.0, 0.0]", "target.radius=1.0", "target.omega=0.2"],
    waypoints: ["target.points=[[0.0, 0.0], [4.0, 0.0], [4.0, 3.0]]", "target.speed=0.2"],
  };

  // ---- control events
  for (const knob of document.querySelectorAll("aside .knob[data-key]")) {
    const key = knob.dataset.key;
    if (key === "formation.count") continue;
    const num = knob.querySelector("input[type=number]"), range = knob.querySelector("input[type=range]");
    const sel = knob.querySelector("select"), box = knob.querySelector("input[type=checkbox]");
    if (num) num.addEventListener("input", () => { if (num.value !== "" && num.validity.valid) { if (range) range.value = num.value; edit(key, numberValue(key, num.value), num); } else if (num.value !== "") showErrors([{ field: key, message: "not a number" }]); });
    if (range) range.addEventListener("input", () => { num.value = range.value; edit(key, numberValue(key, range.value), range); });
    if (box) box.addEventListener("change", () => edit(key, box.checked ? "true" : "false", box));
  }
  // Whole numbers where the file wants integers, floats elsewhere.
  const INTEGER_KEYS = new Set(["formation.count", "initial.random.seed"]);
  const numberValue = (key, s) => INTEGER_KEYS.has(key) ? String(Math.round(Number(s))) : fl(Number(s));
  document.querySelector('[data-key="simulation.mode"] select').addEventListener("change", (ev) => {
    const sets = ["simulation.mode=" + JSON.stringify(ev.target.value)];
    if (ev.target.value === "sampled" && S.values.period === null) sets.push("simulation.period=0.1");
    apply(sets);
  });
  document.querySelector('[data-key="controller.angle_error"] select').addEventListener("change", (ev) => apply(["controller.angle_error=" + JSON.stringify(ev.target.value)]));
  shapeSel.addEventListener("change", () => {
    const v = shapeSel.value;
    if (v === "points") { apply(["formation.points=" + pointsToml(S.formation)]); return; }
    const sets = ["formation.preset=" + JSON.stringify(v)];
    if (v === "polygon") sets.push("formation.count=" + S.N, "formation.radius=" + fl(Math.max(1, maxRadius())));
    apply(withStarts(sets, v === "big-dipper" ? 7 : S.N));
  });
  graphSel.addEventListener("change", () => {
    if (graphSel.value === "measures") { apply(["topology.measures=" + measuresToml(S.edges, S.weights)]); return; }
    apply(["topology.preset=" + JSON.stringify(graphSel.value)]);
  });
  motionSel.addEventListener("change", () => apply(["target.motion=" + JSON.stringify(motionSel.value)].concat(MOTION_DEFAULTS[motionSel.value] || [])));
  const maxRadius = () => S.formation.reduce((m, q) => Math.max(m, Math.hypot(q[0], q[1])), 0);

  // A change of the number of agents with explicit starts: draw them again
  // (the file's seed, or 7) in a square that holds the formation.
  function withStarts(sets, n) {
    const doc = S.values.doc || {};
    if (n !== S.N && doc.initial && doc.initial.positions) {
      const g = doc.initial.generated_from;
      sets.push(g ? "initial.random=" + inlineTable(g) : "initial.random={ region = \"square\", half_width = 3.0, seed = 7 }");
    }
    return sets;
  }
  // An inline table; the keys in `ints` are whole numbers in the file.
  const INT_KEYS = new Set(["agent", "seed", "stream"]);
  const inlineTable = (o) => "{ " + Object.entries(o).map(([k, v]) => k + " = " + (INT_KEYS.has(k) && typeof v === "number" ? String(Math.round(v)) : tomlValue(v))).join(", ") + " }";
  // formation.count goes through withStarts (not the generic handler).
  const countKnob = document.querySelector('[data-key="formation.count"]');
  countKnob.querySelector("input").addEventListener("change", () => {
    const n = Math.round(Number(countKnob.querySelector("input").value));
    if (fin(n)) apply(withStarts(["formation.count=" + n], n));
  });

  const pointsToml = (pts) => "[" + pts.map((q) => pair(q[0], q[1])).join(", ") + "]";
  const measuresToml = (edges, w) => "[" + edges.map((e, k) => "[" + (e[0] + 1) + ", " + (e[1] + 1) + (w[k] === 1 ? "" : ", " + fl(w[k])) + "]").join(", ") + "]";

  // ---- the analysis beside the arena
  function showAnalysis() {
    const a = S.analysis, b = a.bounds || {}, an = a.analysis || {}, st = a.spanning_tree || {};
    const yes = (ok, text) => '<span class="' + (ok ? "yes" : "no") + '">' + text + "</span>";
    const num = (v, d) => (v === null || v === undefined ? "—" : typeof v === "number" ? (Math.abs(v) >= 1e-3 && Math.abs(v) < 1e5 ? v.toFixed(d === undefined ? 4 : d) : v.toExponential(3)) : String(v));
    const rows = [
      ["admissible (Definition 1)", a.admissible === null ? "—" : yes(a.admissible, a.admissible ? "yes" : "no")],
      ["spanning tree", st.exists === undefined ? "—" : st.exists ? yes(true, "yes") + " · roots " + st.roots.join(", ") : yes(false, "no") + " · unreachable " + st.unreachable.join(", ")],
      ["Theorem 1: c > c_min", b.c_satisfied === undefined ? "—" : yes(b.c_satisfied, b.c_satisfied ? "satisfied" : "not satisfied") + " · c = " + num(b.c) + ", c_min = " + num(b.c_min)],
      ["Theorem 2: h < h_max", b.period === null || b.period === undefined ? "continuous law · h_max = " + num(b.h_max_paper) : yes(b.period_within_h_max, b.period_within_h_max ? "satisfied" : "not satisfied") + " · h = " + num(b.period) + ", h_max = " + num(b.h_max_paper, 6)],
      ["true boundary h*", S.pending ? "computing (" + S.N + " agents)…" : num(an.stability_boundary, 6) + (an.variant_boundary ? " · " + an.variant_boundary.law + ": " + num(an.variant_boundary.h, 6) : "")],
      ["settled radius ρ* − R (max)", an.settled_radius_offset_max === null || an.settled_radius_offset_max === undefined ? "— (continuous law: ρ* = R)" : num(an.settled_radius_offset_max, 6)],
      ["winding", an.winding_consistent === null || an.winding_consistent === undefined ? "—" : yes(an.winding_consistent, an.winding_consistent ? "can reach the formation" : "cannot reach the formation")],
      ["rotation λμc", num(b.rotation_rate) + " rad/s" + (b.direction ? " · " + b.direction : "")],
      ["engine", (an.engine || "—") + (an.fast_engine_not_covering ? " (fast engine: " + an.fast_engine_not_covering + ")" : "")],
    ];
    const table = $("analysis");
    table.replaceChildren();
    for (const [k, v] of rows) {
      const tr = document.createElement("tr");
      const th = document.createElement("td"); th.textContent = k;
      const td = document.createElement("td"); td.innerHTML = v;
      tr.append(th, td); table.append(tr);
    }
    $("warnings").replaceChildren(...a.warnings.map(li));
    $("took").textContent = "checked in " + S.checkMs.toFixed(1) + " ms" + (S.pending ? "; h* in the background" : !S.values.live_boundaries ? "; h* in " + (boundaries.ms / 1000).toFixed(1) + " s" : "");
  }

  // ---- the barrier's counts and the testbed's verdict, from the run's
  // metrics.json (its `safety` and `robotarium` objects), beside the analysis
  const SAFETY_SHOWN = new Set(["barrier", "radius", "steps", "active_fraction", "min_distance", "min_distance_t", "min_distance_agents"]);
  function showSafety() {
    const m = S.report || {}, sf = m.safety, rb = m.robotarium;
    const num = (v) => (v === null || v === undefined ? "—" : typeof v === "number" ? (Number.isInteger(v) ? String(v) : Math.abs(v) >= 1e-3 && Math.abs(v) < 1e5 ? v.toFixed(4) : v.toExponential(3)) : JSON.stringify(v));
    const rows = [];
    if (sf) {
      rows.push(["barrier", sf.barrier + " · keeps " + num(sf.radius) + " between points"]);
      rows.push(["barrier active", num(100 * sf.active_fraction) + "% of " + sf.steps + " steps"]);
      rows.push(["closest approach", num(sf.min_distance) + (sf.min_distance === null ? "" : " at t = " + num(sf.min_distance_t) + " s, robots " + sf.min_distance_agents.join(" and "))]);
      // Every other count the barrier reports, by its metrics.json name.
      for (const [k, v] of Object.entries(sf)) if (!SAFETY_SHOWN.has(k)) rows.push([k.replace(/_/g, " "), num(v)]);
    }
    if (rb) {
      const ok = rb.verdict === "accepted";
      rows.push(["Robotarium (" + rb.profile + ")", '<span class="' + (ok ? "yes" : "no") + '" id="verdict">' + rb.verdict + "</span> · " + rb.too_close + " too close, " + rb.outside + " outside, " + rb.actuator + " actuator errors in " + rb.iterations + " iterations of " + rb.robots + " robots"]);
    }
    const table = $("safety");
    table.replaceChildren();
    for (const [k, v] of rows) {
      const tr = document.createElement("tr");
      const th = document.createElement("td"); th.textContent = k;
      const td = document.createElement("td"); td.innerHTML = v;
      tr.append(th, td); table.append(tr);
    }
    $("robots").hidden = rows.length === 0;
    $("safety-toggle").hidden = !sf;
  }

  // ---- the arena
  const arena = $("arena");
  let actx = arena.getContext("2d");
  const view = Draw.viewFor();
  view.fitted = false;
  const { sx, sy, wx, wy } = view;
  let box = { xmin: -1, xmax: 1, ymin: -1, ymax: 1 };
  // The view holds the run (every position with its safety circle, a
  // swarm's sampled), the ghost around the target and the starts.
  function fitView() {
    const reach = maxRadius(), d = S.SAFE;
    const fit = Draw.bounds();
    const step = Math.max(1, Math.floor(S.R * S.N / 200000));
    for (let r = 0; r < S.R; r += step) {
      const x0 = S.TG[2 * r], y0 = S.TG[2 * r + 1];
      if (Math.hypot(x0, y0) < 1e6) { fit.grow(x0 - reach, y0 - reach); fit.grow(x0 + reach, y0 + reach); }
      for (let k = 0; k < S.N; k++) {
        const x = px(r, k), y = py(r, k);
        if (Math.abs(x) < 1e6 && Math.abs(y) < 1e6) { fit.grow(x - d, y - d); fit.grow(x + d, y + d); }
      }
    }
    for (const q of S.starts) fit.grow(q[0], q[1]);
    box = fit.box();
    view.fitted = true;
    layoutArena();
  }
  const layoutArena = () => { actx = Draw.layoutArena(arena, view, box); };
  const ghostRotation = (r) => {
    const x0 = S.TG[2 * r], y0 = S.TG[2 * r + 1];
    return Draw.ghostRotation(S.formation, (k) => [px(r, k) - x0, py(r, k) - y0]);
  };
  const tool = () => document.querySelector('input[name="tool"]:checked').value;
  const ui = {
    trails: $("show-trails"), ghost: $("show-ghost"), edges: $("show-edges"), safety: $("show-safety"),
    play: $("play"), slider: $("slider"), clock: $("clock"), speed: $("speed"), tip: $("tip"),
  };
  // Where agent k is drawn: its start while it is dragged, else the record.
  function agentXY(r, k) {
    if (drag && drag.kind === "start" && drag.k === k) return drag.at;
    return [px(r, k), py(r, k)];
  }
  // Robot k's heading in record r (its start's while it is dragged), or NaN.
  const headingAt = (r, k) => (S.HD ? S.HD[(drag && drag.kind === "start" && drag.k === k ? 0 : r) * S.N + k] : NaN);
  function ghostPoints(r) {
    const x0 = S.TG[2 * r], y0 = S.TG[2 * r + 1];
    const th = tool() === "formation" ? 0 : ghostRotation(r), c = Math.cos(th), s = Math.sin(th);
    return S.formation.map((q, k) => {
      const p = drag && drag.kind === "formation" && drag.k === k ? [drag.at[0] - x0, drag.at[1] - y0] : q;
      return [x0 + c * p[0] - s * p[1], y0 + s * p[0] + c * p[1]];
    });
  }
  // The still part of the arena (grid, labels, the target's dashed path),
  // painted once per run and layout, then copied under every frame.
  const still = document.createElement("canvas");
  let stillKey = "";
  function drawStill() {
    const dpr = window.devicePixelRatio || 1;
    const key = [arena.width, arena.height, view.scale, view.cx, view.cy, S.runId].join(",");
    if (key === stillKey) return;
    stillKey = key;
    still.width = arena.width; still.height = arena.height;
    const ctx = still.getContext("2d");
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    Draw.grid(ctx, view);
    if (S.R) Draw.targetPath(ctx, view, S.R, (q) => [S.TG[2 * q], S.TG[2 * q + 1]], Math.max(1, Math.floor(S.R / 2000)));
  }
  function drawArena() {
    const ctx = actx, r = S.frame, N = S.N;
    drawStill();
    ctx.setTransform(1, 0, 0, 1, 0, 0);
    ctx.drawImage(still, 0, 0);
    ctx.setTransform(window.devicePixelRatio || 1, 0, 0, window.devicePixelRatio || 1, 0, 0);
    if (!S.R) return;
    const rad = N > 50 ? (N > 200 ? 1.5 : 3) : 6;
    const at = (k) => agentXY(r, k);
    if (ui.ghost.checked && N <= 1000) Draw.ghost(ctx, view, ghostPoints(r), colour, rad);
    if (ui.edges.checked && S.E <= 2000) {
      Draw.edgeArrows(ctx, view, S.edges, at, rad);
      if (edgeFrom !== null) {
        const a = agentXY(r, edgeFrom);
        ctx.strokeStyle = "#000"; ctx.lineWidth = 2.5; ctx.beginPath(); ctx.arc(sx(a[0]), sy(a[1]), rad + 4, 0, 2 * Math.PI); ctx.stroke();
      }
    }
    // Fading in eight steps for a few agents, three for many.
    if (ui.trails.checked && N <= 200 && r > 0) Draw.trails(ctx, view, N, recordAt(S.T[r] - TRAIL_FRACTION * duration()), r, N <= 20 ? 8 : 3, (q, k) => [px(q, k), py(q, k)], colour);
    if (S.SAFE > 0 && ui.safety.checked && N <= 1000) Draw.safetyCircles(ctx, view, N, at, colour, S.SAFE);
    Draw.target(ctx, view, S.TG[2 * r], S.TG[2 * r + 1]);
    Draw.agents(ctx, view, N, at, (k) => headingAt(r, k), colour, rad, hover);
  }

  // ---- the error panels: every record of the run, the tolerance marked
  const plots = $("plots");
  const cursors = Array.from(document.querySelectorAll(".plots .cursor"));
  let panels = [];
  function buildPlots() {
    const R = S.R, N = S.N, E = S.E, tol = S.values.tolerance;
    const series = (count, get, name) => {
      const out = [];
      if (count <= 64) {
        for (let k = 0; k < count; k++) { const v = new Float64Array(R); for (let r = 0; r < R; r++) v[r] = get(r, k); out.push({ v, colour: colour(k), width: count > 10 ? 1 : 1.6 }); }
      } else {
        // Many agents or edges: the largest and smallest value per record.
        const lo = new Float64Array(R), hi = new Float64Array(R);
        for (let r = 0; r < R; r++) {
          let a = Infinity, b = -Infinity;
          for (let k = 0; k < count; k++) { const x = get(r, k); if (fin(x)) { a = Math.min(a, x); b = Math.max(b, x); } }
          lo[r] = a; hi[r] = b;
        }
        out.push({ v: hi, colour: PALETTE[0], width: 1.4 }, { v: lo, colour: PALETTE[1], width: 1.4 });
        name += " (largest and smallest of " + count + ")";
      }
      return { series: out, name };
    };
    const rad = series(N, (r, k) => S.RAD[r * N + k], "radial error ρᵢ − Rᵢ");
    const spc = series(E, (r, k) => S.SPC[r * E + k], "spacing error α̂ᵢⱼ − dᵢⱼ (rad)");
    panels = [
      { caption: rad.name, series: rad.series, tol },
      { caption: spc.name, series: spc.series, tol },
    ];
    for (const p of panels) Draw.panelRange(p, R);
    layoutPlots();
  }
  let tx = () => 0;
  function layoutPlots() {
    const dpr = window.devicePixelRatio || 1;
    const w = plots.clientWidth || 400, h = Math.max(260, Math.round(w * 0.42));
    plots.style.height = h + "px";
    plots.width = Math.round(w * dpr); plots.height = Math.round(h * dpr);
    const ctx = plots.getContext("2d");
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    tx = Draw.panels(ctx, w, h, panels, S.T, S.R);
  }
  // The cursor at the current time, one per panel.
  function drawPlots() {
    const w = plots.clientWidth, h = plots.clientHeight;
    panels.forEach((p, k) => {
      const b = Draw.panelBox(panels.length, k, w, h), c = cursors[k];
      if (!c) return;
      c.style.top = b.y0 + "px"; c.style.height = (b.y1 - b.y0) + "px";
      c.style.transform = "translateX(" + tx(S.R ? S.T[S.frame] : 0, b).toFixed(1) + "px)";
    });
  }

  // ---- time
  function show() {
    ui.slider.max = String(Math.max(0, S.R - 1));
    ui.slider.value = String(S.frame);
    ui.clock.textContent = "t = " + (S.R ? S.T[S.frame] : 0).toFixed(2) + " s";
    drawArena();
    drawPlots();
  }
  function seek(t) {
    const end = S.R ? S.T[S.R - 1] : 0;
    S.t = fin(t) ? Math.min(Math.max(t, 0), end) : 0;
    S.frame = recordAt(S.t);
    show();
  }
  const frames = { count: 0, since: 0, fps: 0, drawMs: 0, drawn: 0 };
  function tick(now) {
    if (!S.playing) return;
    if (S.last !== null) {
      S.t += (now - S.last) / 1000 * Number(ui.speed.value);
      const end = S.R ? S.T[S.R - 1] : 0;
      if (S.t >= end) { S.t = end; pause(); }
      S.frame = recordAt(S.t);
      const d0 = performance.now();
      show();
      frames.drawMs += performance.now() - d0; frames.drawn++;
      frames.count++;
      if (now - frames.since >= 1000) { frames.fps = frames.count * 1000 / (now - frames.since); frames.count = 0; frames.since = now; $("status").textContent = frames.fps.toFixed(0) + " frames/s"; }
    } else { frames.count = 0; frames.since = now; }
    S.last = now;
    if (S.playing) requestAnimationFrame(tick);
  }
  function play() {
    if (S.playing) return;
    if (S.frame >= S.R - 1) S.t = 0;
    S.playing = true; S.last = null; ui.play.textContent = "pause";
    requestAnimationFrame(tick);
  }
  function pause() { S.playing = false; ui.play.textContent = "play"; }
  function step(n) { pause(); S.frame = Math.min(S.R - 1, Math.max(0, S.frame + n)); S.t = S.T[S.frame]; show(); }
  ui.play.addEventListener("click", () => (S.playing ? pause() : play()));
  $("step-back").addEventListener("click", () => step(-1));
  $("step-fwd").addEventListener("click", () => step(1));
  $("reset").addEventListener("click", () => { pause(); seek(0); });
  $("fit").addEventListener("click", () => { fitView(); show(); });
  ui.slider.addEventListener("input", () => { pause(); S.frame = Number(ui.slider.value); S.t = S.T[S.frame]; show(); });
  for (const box of [ui.trails, ui.ghost, ui.edges, ui.safety]) box.addEventListener("change", show);
  for (const r of document.querySelectorAll('input[name="tool"]')) r.addEventListener("change", () => { edgeFrom = null; show(); });
  document.addEventListener("keydown", (ev) => {
    const tag = ev.target && ev.target.tagName;
    if (tag === "SELECT" || tag === "TEXTAREA" || (tag === "INPUT" && ev.target.type !== "range" && ev.target.type !== "checkbox" && ev.target.type !== "radio")) return;
    if (ev.key === " ") { ev.preventDefault(); S.playing ? pause() : play(); }
    else if (ev.key === "ArrowLeft") { ev.preventDefault(); step(ev.shiftKey ? -10 : -1); }
    else if (ev.key === "ArrowRight") { ev.preventDefault(); step(ev.shiftKey ? 10 : 1); }
    else if (ev.key === "Home") { ev.preventDefault(); step(-S.R); }
    else if (ev.key === "End") { ev.preventDefault(); step(S.R); }
  });

  // ---- the pointer: drag starts or formation points, click edges and events
  let drag = null, hover = -1, edgeFrom = null;
  const pointer = (ev) => { const b = arena.getBoundingClientRect(); return { x: (ev.clientX - b.left) * view.w / b.width, y: (ev.clientY - b.top) * view.h / b.height }; };
  function nearest(points, p) {
    let best = -1, d = 14;
    points.forEach((q, k) => { const e = Math.hypot(sx(q[0]) - p.x, sy(q[1]) - p.y); if (e < d) { d = e; best = k; } });
    return best;
  }
  const agentsAt = (r) => { const out = []; for (let k = 0; k < S.N; k++) out.push([px(r, k), py(r, k)]); return out; };
  arena.addEventListener("pointerdown", (ev) => {
    const p = pointer(ev), mode = tool();
    if (mode === "start") {
      const k = nearest(agentsAt(S.frame), p);
      if (k < 0) return;
      pause(); seek(0);
      drag = { kind: "start", k, at: [wx(p.x), wy(p.y)] };
    } else if (mode === "formation") {
      const k = nearest(ghostPoints(S.frame), p);
      if (k < 0) return;
      pause();
      drag = { kind: "formation", k, at: [wx(p.x), wy(p.y)] };
    } else {
      const k = nearest(agentsAt(S.frame), p);
      if (k < 0) return;
      if (mode === "edge") {
        if (edgeFrom === null) { edgeFrom = k; show(); return; }
        toggleEdge(edgeFrom, k); edgeFrom = null;
      } else addEvent(mode, k);
      return;
    }
    try { arena.setPointerCapture(ev.pointerId); } catch (e) { /* a synthetic pointer has nothing to capture */ }
    ev.preventDefault();
    show();
  });
  arena.addEventListener("pointermove", (ev) => {
    const p = pointer(ev);
    if (!drag) { const k = nearest(agentsAt(S.frame), p); if (k !== hover) { hover = k; drawArena(); } return; }
    drag.at = [wx(p.x), wy(p.y)];
    commitDrag(false);
    drawArena();
  });
  const endDrag = () => { if (!drag) return; commitDrag(true); drag = null; show(); };
  arena.addEventListener("pointerup", endDrag);
  arena.addEventListener("pointercancel", endDrag);
  // A drag edits live (at most once a frame); its end edits once more.
  function commitDrag(now) {
    const d = drag;
    if (d.kind === "start") {
      const pts = S.starts.map((q, k) => (k === d.k ? d.at : q));
      edit("initial.positions", pointsToml(pts));
    } else {
      const r = S.frame, x0 = S.TG[2 * r], y0 = S.TG[2 * r + 1];
      const pts = S.formation.map((q, k) => (k === d.k ? [d.at[0] - x0, d.at[1] - y0] : q));
      edit("formation.points", pointsToml(pts));
    }
    if (now) { if (pendingFrame) cancelAnimationFrame(pendingFrame); flush(); }
  }
  function toggleEdge(i, j) {
    if (i === j) return;
    const at = S.edges.findIndex((e) => e[0] === i && e[1] === j);
    const edges = S.edges.slice(), w = S.weights.slice();
    if (at >= 0) { edges.splice(at, 1); w.splice(at, 1); } else { edges.push([i, j]); w.push(1); }
    apply(["topology.measures=" + measuresToml(edges, w)]);
  }
  function addEvent(kind, k) {
    const events = ((S.values.doc || {}).events || []).slice();
    events.push({ t: S.R ? S.T[S.frame] : 0, agent: k + 1, kind });
    events.sort((a, b) => a.t - b.t);
    const t = S.t;
    const r = apply(["events=[" + events.map(inlineTable).join(", ") + "]"]);
    if (r.ok) seek(t);
    return r;
  }

  // ---- files: download, open, drop; the URL keeps the scenario
  function download() {
    const blob = new Blob([pg.toml()], { type: "application/toml" });
    const a = document.createElement("a");
    a.href = URL.createObjectURL(blob);
    a.download = (S.values.name || "scenario") + ".toml";
    document.body.append(a); a.click(); a.remove();
    setTimeout(() => URL.revokeObjectURL(a.href), 1000);
  }
  $("download").addEventListener("click", download);
  $("open").addEventListener("click", () => $("file").click());
  $("file").addEventListener("change", async () => { const f = $("file").files[0]; if (f) load(await f.text()); $("file").value = ""; });
  $("shipped").addEventListener("change", () => load(W.shipped($("shipped").value)));
  document.addEventListener("dragover", (ev) => { ev.preventDefault(); document.body.classList.add("dropping"); });
  document.addEventListener("dragleave", () => document.body.classList.remove("dropping"));
  document.addEventListener("drop", async (ev) => {
    ev.preventDefault(); document.body.classList.remove("dropping");
    const f = ev.dataTransfer && ev.dataTransfer.files[0];
    if (f) load(await f.text());
  });
  // The fragment is `#scenario=` and the document, UTF-8 in base64url.
  const toB64 = (text) => { const u = new TextEncoder().encode(text); let s = ""; for (const b of u) s += String.fromCharCode(b); return btoa(s).replace(/\+/g, "-").replace(/\//g, "_").replace(/=+$/, ""); };
  const fromB64 = (b) => { const s = atob(b.replace(/-/g, "+").replace(/_/g, "/")); const u = new Uint8Array(s.length); for (let i = 0; i < s.length; i++) u[i] = s.charCodeAt(i); return new TextDecoder().decode(u); };
  function link() { return location.href.split("#")[0] + "#scenario=" + toB64(pg.document()); }
  function saveToUrl() { try { history.replaceState(null, "", link()); } catch (e) { /* a file: URL in some browsers */ } }
  $("link").addEventListener("click", async () => {
    try { await navigator.clipboard.writeText(link()); $("status").textContent = "link copied"; }
    catch (e) { $("status").textContent = "the link is in the address bar"; }
  });
  function fromUrl() {
    const m = /[#&]scenario=([A-Za-z0-9_-]+)/.exec(location.hash);
    if (!m) return false;
    let text;
    try { text = fromB64(m[1]); } catch (e) { showLoadError("the link's scenario is not readable: " + e.message); return false; }
    return load(text).ok;
  }
  const showLoadError = (text) => { const list = $("load-errors"); list.replaceChildren(li(text)); list.hidden = false; };

  // ---- layout
  const sized = { a: 0, p: 0 };
  const relayout = () => {
    if (arena.clientWidth === sized.a && plots.clientWidth === sized.p) return;
    sized.a = arena.clientWidth; sized.p = plots.clientWidth;
    layoutArena(); layoutPlots(); show();
  };
  if (window.ResizeObserver) new ResizeObserver(relayout).observe(document.body);
  window.addEventListener("resize", relayout);

  // ---- start: the link's scenario, else the paper's sampled case
  if (!fromUrl()) { $("shipped").value = "paper-sampled"; refresh(true); }
  relayout();

  // ---- for scripts and tests
  window.formctl = {
    load: (text) => load(text),
    // `value`: a TOML value as text, or a number (a whole one is a TOML
    // integer, which float keys take too).
    set: (key, value) => apply([key + "=" + String(value)]),
    set_all: (sets) => apply(sets.slice()),
    run_to: (t) => { pause(); seek(Number(t)); return { t: S.R ? S.T[S.frame] : 0, frame: S.frame }; },
    positions: () => agentsAt(S.frame),
    // Unicycles' headings at the current time (rad, as trajectory.csv's
    // theta), or null.
    headings: () => (S.HD ? Array.from(S.HD.subarray(S.frame * S.N, (S.frame + 1) * S.N)) : null),
    // The run's metrics.json (`formctl run`'s, from the same function;
    // wall_time_s measured by this page), or null after a failed run.
    report: () => S.report,
    // The distance the barrier keeps between points (circles of half of it), or null.
    get safetyRadius() { return S.report && S.report.safety ? S.report.safety.radius : null; },
    target: () => [S.TG[2 * S.frame], S.TG[2 * S.frame + 1]],
    starts: () => S.starts.map((q) => q.slice()),
    formation: () => S.formation.map((q) => q.slice()),
    analysis: () => JSON.parse(pg.analysis()),
    // What the page shows, once the background boundaries (if any) are in.
    shown_analysis: () => new Promise((done) => { const wait = () => (S.pending ? setTimeout(wait, 20) : done(S.analysis)); wait(); }),
    toml: () => pg.toml(),
    document: () => pg.document(),
    link: () => link(),
    errors: () => (S.errors || []).slice(),
    summary: () => S.summary,
    timings: () => ({ run_ms: S.runMs, check_ms: S.checkMs, boundaries_ms: boundaries.ms, pending: S.pending }),
    get t() { return S.R ? S.T[S.frame] : 0; },
    get frame() { return S.frame; },
    get frames() { return S.R; },
    toClient(x, y) { const b = arena.getBoundingClientRect(), k = b.width / view.w; return [b.left + sx(x) * k, b.top + sy(y) * k]; },
    play, pause,
    // Plays at `speed` for `ms` and counts the frames drawn.
    measureFps(ms, speed) {
      return new Promise((done) => {
        ui.speed.value = String(speed); seek(0);
        frames.drawMs = 0; frames.drawn = 0;
        let n = 0, first = null, worst = 0, prev = null;
        const count = (now) => {
          if (first === null) first = now;
          if (prev !== null) worst = Math.max(worst, now - prev);
          prev = now; n++;
          if (now - first < ms) requestAnimationFrame(count);
          else { pause(); done({ fps: (n - 1) * 1000 / (now - first), frames: n, worst_ms: worst, draw_ms: frames.drawMs / Math.max(1, frames.drawn), t: S.T[S.frame] }); }
        };
        play();
        requestAnimationFrame(count);
      });
    },
  };
  document.body.dataset.ready = "1";
})().catch((e) => {
  document.body.dataset.ready = "error";
  const p = document.createElement("p"); p.className = "errors"; p.textContent = "The playground could not start: " + e;
  document.body.prepend(p);
  throw e;
});
