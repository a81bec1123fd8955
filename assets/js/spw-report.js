// spw report page: builds the views from the JSON that spw embedded in
// <script id="spw-data">. Every number drawn is spw's own (computed in Rust);
// this script decodes, lays out and looks up, nothing more. The hooks it keeps
// up to date (data-time, data-platform-position, data-run) are a contract:
// docs/report.md.
"use strict";
(function () {
  const DATA = JSON.parse(document.getElementById("spw-data").textContent);
  const app = document.getElementById("app");
  const COLOURS = ["#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#000000"];
  const CONFIG = { displaylogo: false, scrollZoom: true, responsive: true };
  const FONT = { family: "DejaVu Sans, Verdana, sans-serif", size: 12 };
  const DASH = ["solid", "dash", "dot", "dashdot"];

  function bytes(b64) {
    const bin = atob(b64);
    const out = new Uint8Array(bin.length);
    for (let i = 0; i < bin.length; i++) out[i] = bin.charCodeAt(i);
    return out.buffer;
  }
  const f32 = (b64) => new Float32Array(bytes(b64));
  const f64 = (b64) => new Float64Array(bytes(b64));
  const u16 = (b64) => new Uint16Array(bytes(b64));

  function el(tag, attrs, children) {
    const e = document.createElement(tag);
    for (const [k, v] of Object.entries(attrs || {})) {
      if (k === "text") e.textContent = v;
      else e.setAttribute(k, v);
    }
    for (const c of children || []) e.appendChild(c);
    return e;
  }

  function fmt(v, scale, digits) {
    return v === null || v === undefined ? "never" : (v * scale).toFixed(digits);
  }

  // Log-axis ticks on a colour bar: decades and 2, 5 between, as real values.
  function logTicks(lo, hi) {
    const vals = [], text = [];
    for (let d = Math.floor(lo) - 1; d <= Math.ceil(hi) + 1; d++) {
      for (const m of [1, 2, 5]) {
        const v = Math.log10(m) + d;
        if (v >= lo - 1e-9 && v <= hi + 1e-9) {
          vals.push(v);
          text.push(String(Number((m * Math.pow(10, d)).toPrecision(3))));
        }
      }
    }
    if (vals.length < 2) {
      vals.splice(0, vals.length, lo, hi);
      text.splice(0, text.length, Math.pow(10, lo).toPrecision(3), Math.pow(10, hi).toPrecision(3));
    }
    return { tickvals: vals, ticktext: text };
  }

  // When, after navigation started (ms): what the start-up benchmark reads
  // (docs/report.md defines each).
  function mark(name) {
    if (document.body.hasAttribute("data-" + name)) return;
    document.body.setAttribute("data-" + name + "-ms", String(Math.round(performance.now())));
    document.body.setAttribute("data-" + name, "1");
  }
  // The page's controls and hooks work (nothing drawn by WebGL yet).
  const markInteractive = () => mark("interactive");
  // The 3D view (or, on a sweep's page, every plot) is drawn too.
  const markReady = () => { markInteractive(); mark("ready"); };

  // Drawing one view at a time, in the order given, but those on screen
  // first: each plotly graph (the WebGL scenes above all) holds the page's
  // thread while it is created, so the page paints its controls first and
  // creates what is off screen last. Which graphs are on screen (or within
  // 200 px of it) is read when the next one is chosen, so a graph scrolled
  // into view jumps the queue. Each job: { div, draw } (draw returns a
  // promise), and `then`, run when it is drawn.
  function lazyQueue() {
    const jobs = [];
    let busy = false;
    const onScreen = (div) => {
      const r = div.getBoundingClientRect();
      return r.bottom >= -200 && r.top <= window.innerHeight + 200;
    };
    function pump() {
      if (busy) return;
      busy = true;
      // A frame first, so the browser paints what is there (and applies a
      // scroll) before the next graph holds the thread.
      requestAnimationFrame(() => setTimeout(() => {
        const left = jobs.filter((j) => !j.done);
        const job = left.find((j) => onScreen(j.div)) || left[0];
        if (!job) { busy = false; return; }
        job.draw().then(() => {
          job.done = true;
          busy = false;
          if (job.then) job.then();
          pump();
        });
      }, 0));
    }
    return {
      add(div, draw, then) { jobs.push({ div: div, draw: draw, then: then, done: false }); },
      start: pump,
    };
  }

  // ------------------------------------------------------------- runs

  function runsPage() {
    const runs = DATA.runs.map((r) => {
      const times = r.t_text.split(";");
      return {
        name: r.name,
        label: r.label,
        summary: r.summary,
        stopped: r.stopped,
        mech: r.mechanism,
        times: times,
        tnum: times.map(Number),
        pos: r.p_text.split(";"),
        frames: f32(r.frames),
        ref: f32(r.ref_path),
        traceT: f32(r.trace_t),
        fuzzy: r.fuzzy,
      };
    });
    app.appendChild(summaryTable(runs));
    const row = el("div", { class: "row" });
    const view = el("div", { class: "view3d", id: "view3d" });
    const side = el("div", { class: "panel" });
    row.appendChild(view);
    row.appendChild(side);
    app.appendChild(row);

    const t0 = runs[0].tnum[0];
    const t1 = Math.max(...runs.map((r) => r.tnum[r.tnum.length - 1]));
    const slider = el("input", {
      type: "range", id: "time", "aria-label": "time", min: String(t0), max: String(t1),
      step: "any", value: String(t0),
    });
    const label = el("label", { for: "time", text: "time" });
    const play = el("button", { id: "play", type: "button", text: "Play" });
    const speed = el("select", { id: "speed", "aria-label": "speed" });
    for (const s of [0.1, 0.25, 0.5, 1, 2, 5]) {
      const o = el("option", { value: String(s), text: s + "×" });
      if (s === 1) o.selected = true;
      speed.appendChild(o);
    }
    const tShow = el("span", { class: "state", id: "time-text" });
    side.appendChild(el("div", { class: "controls" }, [play, el("span", { text: "speed" }), speed]));
    side.appendChild(el("div", { class: "controls" }, [label, slider, tShow]));
    const states = runs.map((r, i) => {
      const s = el("div", { class: "state", "data-run": r.name });
      const swatch = el("span", { text: "■ ", style: "color:" + COLOURS[i % 7] });
      side.appendChild(el("div", {}, [swatch, el("span", { text: r.label + ": " }), s]));
      return s;
    });
    if (runs.length > 1) {
      side.appendChild(el("p", { text: "The first run is drawn solid, the others ghosted; click a name in the 3D view's legend to hide a run." }));
    }
    for (const r of runs) {
      if (r.stopped) {
        side.appendChild(el("p", { class: "stopped", text: r.label + " stopped at t = " + r.stopped.t + " s: " + r.stopped.message }));
      }
    }

    // The 3D mechanism: fixed base, then per run its moving parts.
    const traces = [];
    const mech = runs[0].mech;
    const B = mech.base_joints.map((b) => b.map((v) => v * 1e3));
    traces.push({
      type: "scatter3d", mode: "lines+markers", name: "base and actuated joints",
      x: [B[0][0], B[1][0], B[2][0], B[0][0]], y: [B[0][1], B[1][1], B[2][1], B[0][1]],
      z: [B[0][2], B[1][2], B[2][2], B[0][2]],
      line: { color: "#555", width: 6 }, marker: { size: 6, color: "#333", symbol: "square" },
      hoverinfo: "name",
    });
    const r0 = runs[0];
    const nRef = r0.ref.length / 3;
    const refX = [], refY = [], refZ = [];
    for (let k = 0; k < nRef; k++) {
      refX.push(r0.ref[3 * k] * 1e3); refY.push(r0.ref[3 * k + 1] * 1e3); refZ.push(r0.ref[3 * k + 2] * 1e3);
    }
    traces.push({
      type: "scatter3d", mode: "lines", name: "reference path", x: refX, y: refY, z: refZ,
      line: { color: "#000", width: 2, dash: "dash" }, hoverinfo: "name",
    });
    const moving = []; // per run: indices of its traces
    runs.forEach((r, i) => {
      const c = COLOURS[i % 7];
      const ghost = i > 0 ? 0.45 : 1.0;
      const g = r.name;
      const base = traces.length;
      const common = { type: "scatter3d", legendgroup: g, opacity: ghost, hoverinfo: "name" };
      traces.push(Object.assign({}, common, { mode: "lines", name: r.label + ": master links", line: { color: c, width: 8 } }));
      traces.push(Object.assign({}, common, { mode: "lines", name: r.label + ": driven links", line: { color: c, width: 5 }, showlegend: false }));
      traces.push(Object.assign({}, common, { mode: "markers", name: r.label + ": spherical joints", marker: { size: 5, color: c, line: { color: "#000", width: 1 } }, showlegend: false }));
      traces.push(Object.assign({}, common, { mode: "lines+markers", name: r.label + ": platform", line: { color: "#222", width: 5 }, marker: { size: 3, color: "#222" }, showlegend: false }));
      traces.push({ type: "mesh3d", name: r.label + ": platform", legendgroup: g, opacity: 0.35 * ghost, color: c, i: [0], j: [1], k: [2], x: [0, 0, 0], y: [0, 0, 0], z: [0, 0, 0], hoverinfo: "skip" });
      for (const [a, col] of [[0, "#d62728"], [1, "#2ca02c"], [2, "#1f77b4"]]) {
        traces.push(Object.assign({}, common, { mode: "lines", name: r.label + ": platform " + "xyz"[a] + " axis", line: { color: col, width: 6 }, showlegend: false }));
      }
      traces.push(Object.assign({}, common, { mode: "lines", name: r.label + ": travelled path", line: { color: c, width: 3 }, showlegend: false }));
      moving.push(base);
    });
    const span = 1e3 * (mech.link + mech.radius);
    const layout3d = {
      font: FONT, margin: { l: 0, r: 0, t: 30, b: 0 }, uirevision: "keep",
      title: { text: "the wrist (mm), drag to orbit, right-drag to pan, wheel to zoom" },
      legend: { x: 0, y: 1, bgcolor: "rgba(255,255,255,0.7)" },
      scene: {
        aspectmode: "data",
        // Few ticks: the scene turns every label into a mesh at its creation,
        // a good part of its set-up time under software WebGL.
        xaxis: { title: { text: "x [mm]" }, range: [-span, span], nticks: 5 },
        yaxis: { title: { text: "y [mm]" }, range: [-span, span], nticks: 5 },
        zaxis: { title: { text: "z [mm]" }, range: [-10, 1.1 * span], nticks: 5 },
        aspectratio: { x: 1, y: 1, z: 1 },
        camera: { eye: { x: 1.5, y: -1.5, z: 0.9 } },
      },
    };
    layout3d.scene.aspectmode = "manual";
    layout3d.scene.aspectratio = { x: 1, y: 1, z: (1.1 * span + 10) / (2 * span) };

    const plotDivs = [];
    let current = t0;

    function nearest(r, t) {
      const a = r.tnum;
      let lo = 0, hi = a.length - 1;
      if (t <= a[0]) return 0;
      if (t >= a[hi]) return hi;
      while (hi - lo > 1) {
        const mid = (lo + hi) >> 1;
        if (a[mid] <= t) lo = mid; else hi = mid;
      }
      return t - a[lo] <= a[hi] - t ? lo : hi;
    }

    let viewDrawn = false;
    function frameUpdate() {
      const { upd, idx } = frameArrays();
      tShow.textContent = "t = " + runs[0].times[nearest(runs[0], current)] + " s";
      if (viewDrawn) Plotly.restyle(view, upd, idx);
    }

    // The moving parts at the current time, for Plotly.restyle (and the
    // first drawing); sets each run's state hooks.
    function frameArrays() {
      const upd = { x: [], y: [], z: [] };
      const idx = [];
      const push = (i, xs, ys, zs) => { idx.push(i); upd.x.push(xs); upd.y.push(ys); upd.z.push(zs); };
      runs.forEach((r, ri) => {
        const k = nearest(r, current);
        const f = r.frames.subarray(30 * k, 30 * k + 30);
        const v = (o) => [f[o] * 1e3, f[o + 1] * 1e3, f[o + 2] * 1e3];
        const S = [v(0), v(3), v(6)], D = [v(9), v(12), v(15)], p = v(18);
        const seg = (a, b) => {
          const xs = [], ys = [], zs = [];
          for (let i = 0; i < 3; i++) {
            xs.push(a[i][0], b[i][0], null); ys.push(a[i][1], b[i][1], null); zs.push(a[i][2], b[i][2], null);
          }
          return [xs, ys, zs];
        };
        const m = moving[ri];
        push(m, ...seg(B, S));
        push(m + 1, ...seg(S, D));
        push(m + 2, S.map((s) => s[0]), S.map((s) => s[1]), S.map((s) => s[2]));
        push(m + 3, [D[0][0], D[1][0], D[2][0], D[0][0]], [D[0][1], D[1][1], D[2][1], D[0][1]], [D[0][2], D[1][2], D[2][2], D[0][2]]);
        push(m + 4, D.map((d) => d[0]), D.map((d) => d[1]), D.map((d) => d[2]));
        const len = 0.6 * r.mech.radius * 1e3;
        for (let a = 0; a < 3; a++) {
          const o = 21 + 3 * a;
          push(m + 5 + a, [p[0], p[0] + len * f[o]], [p[1], p[1] + len * f[o + 1]], [p[2], p[2] + len * f[o + 2]]);
        }
        const xs = [], ys = [], zs = [];
        for (let j = 0; j <= k; j++) {
          xs.push(r.frames[30 * j + 18] * 1e3); ys.push(r.frames[30 * j + 19] * 1e3); zs.push(r.frames[30 * j + 20] * 1e3);
        }
        push(m + 8, xs, ys, zs);
        states[ri].setAttribute("data-time", r.times[k]);
        states[ri].setAttribute("data-platform-position", r.pos[k]);
        states[ri].textContent = "t = " + r.times[k] + " s, p = [" +
          r.pos[k].split(" ").map((s) => (Number(s) * 1e3).toFixed(4)).join(", ") + "] mm";
      });
      return { upd: upd, idx: idx };
    }

    const fuzzyUpdates = [];
    function cursorUpdate() {
      for (const d of plotDivs) {
        if (d.layout) Plotly.relayout(d, { "shapes[0].x0": current, "shapes[0].x1": current });
      }
      for (const f of fuzzyUpdates) f(current);
    }

    let lastCursor = 0;
    function setTime(t, fromPlay) {
      current = Math.min(Math.max(t, t0), t1);
      frameUpdate();
      const now = performance.now();
      if (!fromPlay || now - lastCursor > 150) {
        lastCursor = now;
        cursorUpdate();
      }
    }

    slider.addEventListener("input", () => setTime(Number(slider.value), false));
    slider.addEventListener("change", () => setTime(Number(slider.value), false));

    let playing = false, lastWall = 0;
    function tick(now) {
      if (!playing) return;
      const dt = (now - lastWall) / 1000;
      lastWall = now;
      let t = current + dt * Number(speed.value);
      if (t >= t1) { t = t1; stop(); }
      slider.value = String(t);
      setTime(t, true);
      if (playing) requestAnimationFrame(tick);
    }
    function stop() { playing = false; play.textContent = "Play"; cursorUpdate(); }
    play.addEventListener("click", () => {
      if (playing) { stop(); return; }
      if (current >= t1) current = t0;
      playing = true;
      play.textContent = "Pause";
      lastWall = performance.now();
      requestAnimationFrame(tick);
    });

    const queue = lazyQueue();
    // The 3D view, drawn at the current time (no redraw after it).
    const waiting = el("p", { class: "waiting", text: "drawing the 3D view…" });
    view.appendChild(waiting);
    queue.add(view, () => {
      waiting.remove();
      const { upd, idx } = frameArrays();
      idx.forEach((n, k) => Object.assign(traces[n], { x: upd.x[k], y: upd.y[k], z: upd.z[k] }));
      return Plotly.newPlot(view, traces, layout3d, CONFIG);
    }, () => {
      viewDrawn = true;
      frameUpdate(); // the scrubber may have moved while it was drawn
      markReady();
    });

    // The 2D plots: their frames laid out at once, each drawn when its turn
    // or its scrolling into view comes.
    const grid = el("div", { class: "plots" });
    app.appendChild(el("h2", { text: "Plots (drag to zoom, double-click to reset, click a legend entry to hide a trace)" }));
    app.appendChild(grid);
    const stopShapes = runs.filter((r) => r.stopped).map((r) => ({
      type: "line", xref: "x", yref: "paper", x0: r.stopped.t, x1: r.stopped.t, y0: 0, y1: 1,
      line: { color: "#b00020", width: 2, dash: "dot" },
    }));
    const specs = DATA.plots;
    let plotsLeft = specs.length;
    for (const s of specs) {
      const div = el("div", { class: "plot", id: "plot-" + s.id });
      grid.appendChild(el("div", { class: "panel" }, [div]));
      const draw = () => {
        const data = s.traces.map((tr, k) => ({
          type: "scatter", mode: "lines", name: tr.name, x: runs[tr.run].traceT, y: f32(tr.y),
          line: { dash: tr.dash, width: 1.8, color: tr.group === "desired" ? "#000" : COLOURS[(runs.length > 1 ? tr.run : k) % 7] },
          legendgroup: tr.group || undefined,
          hovertemplate: "%{y:.6g}<extra>" + tr.name + "</extra>",
        }));
        const layout = {
          font: FONT, title: { text: s.title, font: { size: 14 } }, margin: { l: 70, r: 20, t: 40, b: 45 },
          xaxis: { title: { text: "time t [s]" } },
          yaxis: { title: { text: s.y_title }, type: s.log ? "log" : "linear", exponentformat: "power" },
          hovermode: "x unified", legend: { orientation: "h", y: -0.22 },
          shapes: [{ type: "line", xref: "x", yref: "paper", x0: current, x1: current, y0: 0, y1: 1, line: { color: "#888", width: 1.5 } }].concat(stopShapes),
        };
        if (s.log) {
          layout.updatemenus = [{
            type: "buttons", direction: "right", x: 1, y: 1.18, xanchor: "right", showactive: true, active: 0,
            buttons: [
              { label: "log", method: "relayout", args: [{ "yaxis.type": "log" }] },
              { label: "linear", method: "relayout", args: [{ "yaxis.type": "linear" }] },
            ],
          }];
        }
        return Plotly.newPlot(div, data, layout, CONFIG);
      };
      queue.add(div, draw, () => {
        plotDivs.push(div);
        // The cursor where the scrubber is now.
        Plotly.relayout(div, { "shapes[0].x0": current, "shapes[0].x1": current });
        if (--plotsLeft === 0) document.body.setAttribute("data-plots-ready", "1");
      });
    }

    // The rule viewer and control surfaces of each fuzzy run, after the plots.
    const fuzzyRuns = runs.map((r, i) => [r, i]).filter(([r]) => r.fuzzy);
    const fuzzyJobs = [];
    for (const [r, i] of fuzzyRuns) {
      const section = el("div", {});
      app.appendChild(section);
      fuzzyJobs.push(...fuzzyView(r, i, section, runs.length > 1, fuzzyUpdates));
    }
    // The hooks and the controls work before anything is drawn: the page
    // is interactive once plotly.js is parsed and this script has run.
    setTime(t0, false);
    markInteractive();
    let fuzzyLeft = fuzzyJobs.length;
    for (const job of fuzzyJobs) {
      queue.add(job.div, job.draw, () => {
        job.after(current);
        if (--fuzzyLeft === 0) document.body.setAttribute("data-fuzzy-ready", "1");
      });
    }
    if (!fuzzyJobs.length) document.body.setAttribute("data-fuzzy-ready", "1");
    queue.start();
  }

  function summaryTable(runs) {
    const head = ["run", "status", "RMS task error [mm]", "max task error [mm]", "final task error [mm]",
      "settling time [s]", "RMS after settling [mm]", "peak torque [N m]", "control energy [N² m² s]"];
    const t = el("table", {}, [el("tr", {}, head.map((h) => el("th", { text: h })))]);
    for (const r of runs) {
      const m = r.summary;
      const cells = [r.label, m.status, fmt(m.rms_task_error, 1e3, 4), fmt(m.max_task_error, 1e3, 4),
        fmt(m.final_task_error, 1e3, 4), fmt(m.settling_time, 1, 4), fmt(m.settled_rms_task_error, 1e3, 4),
        fmt(m.peak_torque, 1, 4), fmt(m.control_energy, 1, 6)];
      t.appendChild(el("tr", {}, cells.map((c) => el("td", { text: String(c) }))));
    }
    return el("div", { class: "panel" }, [t]);
  }

  // ------------------------------------------------------------- fuzzy

  // MATLAB's Rule Viewer at the scrubbed time and the control surfaces, for
  // one fuzzy run: spw computed every number at evenly spread logged samples
  // (docs/report.md); the viewer shows the sample nearest the scrubbed time.
  // Returns the drawing jobs; pushes its update function into `updates`.
  function fuzzyView(run, ri, section, several, updates) {
    const F = run.fuzzy;
    const times = F.t_text.split(";");
    const tnum = times.map(Number);
    const R = F.n_rules, NI = F.inputs.length, NO = F.outputs.length;
    const inp = f64(F.frame_inputs);
    const out = f64(F.frame_outputs), gains = f64(F.frame_gains);
    const outX = F.outputs.map((o) => f32(o.x));
    const NP = outX[0].length;
    // Firing strengths travel sparse (the rules that fire): made dense here.
    const fir = new Float64Array(F.frames * 3 * R);
    {
      const count = u16(F.frame_fired), rule = u16(F.frame_fired_rules), w = f64(F.frame_firing);
      let n = 0;
      count.forEach((c, fj) => { for (let i = 0; i < c; i++, n++) fir[fj * R + rule[n]] = w[n]; });
    }
    // Aggregated sets travel as their non-zero spans: made whole here.
    const spans = F.frame_set_spans ? u16(F.frame_set_spans) : new Uint16Array(0);
    const hasSets = spans.length === F.frames * 3 * NO * 2;
    const sets = new Uint16Array(hasSets ? F.frames * 3 * NO * NP : 0);
    if (hasSets) {
      const packed = u16(F.frame_sets);
      let n = 0;
      for (let s = 0; s < spans.length / 2; s++) {
        const first = spans[2 * s], len = spans[2 * s + 1];
        sets.set(packed.subarray(n, n + len), s * NP + first);
        n += len;
      }
    }
    // Sugeno: every rule's crisp output z per frame, joint and output.
    const ruleZ = F.frame_rule_outputs ? f32(F.frame_rule_outputs) : new Float32Array(0);
    const sugeno = F.kind === "sugeno" && ruleZ.length === F.frames * 3 * NO * R;
    const zAt = (k, j, o) => ruleZ.subarray(((3 * k + j) * NO + o) * R, ((3 * k + j) * NO + o + 1) * R);
    const JOINTS = [0, 1, 2];
    const who = several ? " (" + run.label + ")" : "";
    section.appendChild(el("h2", {
      text: "Rule viewer of '" + F.system + "'" + who + ": " + R + " rules, " + F.kind + ", " +
        F.defuzzification + " defuzzification (" + F.resolution + ")",
    }));
    section.appendChild(el("p", {
      text: "At the logged sample nearest the scrubbed time (" + F.frames + " samples spread over the run): " +
        "per joint the inputs E = k_e e and EC = k_ec de (clamped to the universe), every rule's firing " +
        "strength, the aggregated output sets and the crisp outputs, which set the logged gains " +
        "K_P = K_P0 + g_p dKp and K_D = K_D0 + g_d dKd.",
    }));
    const state = el("div", { class: "state", id: "rules-" + ri, "data-rule-run": run.name });
    const table = el("table", {});
    const head = ["joint"].concat(F.inputs.map((v) => v.name), F.outputs.map((v) => v.name), ["K_P (logged)", "K_D (logged)"]);
    table.appendChild(el("tr", {}, head.map((h) => el("th", { text: h }))));
    const cells = JOINTS.map((j) => {
      const row = head.map((_, c) => el("td", { text: c === 0 ? "joint " + (j + 1) : "" }));
      table.appendChild(el("tr", {}, row));
      return row;
    });
    section.appendChild(el("div", { class: "panel" }, [state, table]));
    const grid = el("div", { class: "plots" });
    section.appendChild(grid);
    const divs = [];
    const mk = (id, height) => {
      const d = el("div", { class: "plot", id: id, style: "height: " + height + "px" });
      grid.appendChild(el("div", { class: "panel" }, [d]));
      divs.push(d);
      return d;
    };
    const base = { font: FONT, margin: { l: 70, r: 20, t: 40, b: 95 } };
    // Each graph drawn when its turn comes (lazyQueue), then brought to the
    // shown sample.
    const jobs = [];
    const job = (div, draw) => jobs.push({ div: div, draw: draw, after: (t) => { shown = -1; update(t); } });
    const rgba = (hex, a) => "rgba(" + [1, 3, 5].map((i) => parseInt(hex.slice(i, i + 2), 16)).join(",") + "," + a + ")";

    // Firing strengths: one row of cells per joint, one column per rule.
    const firingDiv = mk("rules-firing-" + ri, 260);
    const ruleNo = Array.from({ length: R }, (_, k) => k + 1);
    job(firingDiv, () => Plotly.newPlot(firingDiv, JOINTS.map((j) => ({
      type: "scatter", mode: "markers", name: "joint " + (j + 1), x: ruleNo, y: ruleNo.map(() => "joint " + (j + 1)),
      customdata: F.rules, showlegend: false,
      marker: { symbol: "square", size: Math.max(4, Math.min(14, 560 / R)), color: new Array(R).fill(0), cmin: 0, cmax: 1,
        colorscale: "Viridis", showscale: j === 0, colorbar: { title: { text: "firing" }, len: 0.9 } },
      hovertemplate: "rule %{x}: %{customdata}<br>joint " + (j + 1) + ": firing %{marker.color:.6g}<extra></extra>",
    })), Object.assign({}, base, {
      title: { text: "firing strength of each rule, per joint", font: { size: 14 } },
      xaxis: { title: { text: "rule" }, range: [0.5, R + 0.5] },
      yaxis: { type: "category", autorange: "reversed" },
    }), CONFIG));

    // Inputs: the terms and each joint's value.
    const inputDivs = F.inputs.map((v, a) => {
      const d = mk("rules-input-" + ri + "-" + a, 300);
      const x = f32(v.x);
      const terms = v.terms.map((t) => ({
        type: "scatter", mode: "lines", name: t.name, x: x, y: f32(t.y), line: { color: "#999", width: 1.2 },
        hovertemplate: t.name + ": %{y:.4f}<extra></extra>", legendgroup: "terms", showlegend: false,
      }));
      const marks = JOINTS.map((j) => ({
        type: "scatter", mode: "lines", name: "joint " + (j + 1), x: [0, 0], y: [0, 1],
        line: { color: COLOURS[j], width: 2.5, dash: DASH[j] }, hovertemplate: v.name + " = %{x:.6g}<extra>joint " + (j + 1) + "</extra>",
      }));
      job(d, () => Plotly.newPlot(d, terms.concat(marks), Object.assign({}, base, {
        title: { text: "input " + (a + 1) + " '" + v.name + "': its terms and each joint's value", font: { size: 14 } },
        xaxis: { title: { text: v.name + " (scaled, universe [" + v.range.join(", ") + "])" }, range: v.range },
        yaxis: { title: { text: "degree of membership" }, range: [0, 1.12] },
        legend: { orientation: "h", y: -0.3 },
        annotations: v.terms.map((t, k) => {
          const y = f32(t.y);
          let best = 0;
          for (let i = 1; i < y.length; i++) if (y[i] > y[best]) best = i;
          return { x: x[best], y: 1.08, text: t.name, showarrow: false, font: { size: 10, color: "#666" } };
        }),
      }), CONFIG));
      return { div: d, first: terms.length };
    });

    // Outputs: each joint's aggregated set and crisp value.
    const outputDivs = F.outputs.map((v, o) => {
      const d = mk("rules-output-" + ri + "-" + o, 300);
      const x = outX[o];
      // Sugeno: each rule's output z as a spike of its firing strength.
      const areas = sugeno ? JOINTS.map((j) => ({
        type: "scatter", mode: "lines+markers", name: "joint " + (j + 1) + " rule outputs", x: [], y: [],
        line: { color: COLOURS[j], width: 2 }, marker: { size: 5, color: COLOURS[j] }, connectgaps: false,
        hovertemplate: "z = %{x:.6g}, firing %{y:.4f}<extra>joint " + (j + 1) + "</extra>",
      })) : JOINTS.map((j) => ({
        type: "scatter", mode: "lines", name: "joint " + (j + 1) + " aggregate", x: x, y: new Array(NP).fill(0),
        fill: "tozeroy", fillcolor: rgba(COLOURS[j], 0.18), line: { color: COLOURS[j], width: 1.5, dash: DASH[j] },
        hovertemplate: "%{y:.4f}<extra>joint " + (j + 1) + "</extra>", visible: hasSets ? true : "legendonly",
      }));
      // A linear consequent may leave the output's range: show every z.
      let range = v.range.slice();
      if (sugeno) {
        for (let k = 0; k < F.frames; k++) {
          for (const j of JOINTS) {
            for (const z of zAt(k, j, o)) {
              if (Number.isFinite(z)) { range[0] = Math.min(range[0], z); range[1] = Math.max(range[1], z); }
            }
          }
        }
      }
      const marks = JOINTS.map((j) => ({
        type: "scatter", mode: "lines", name: "joint " + (j + 1) + " " + v.name, x: [0, 0], y: [0, 1],
        line: { color: COLOURS[j], width: 2.5, dash: DASH[j] }, hovertemplate: v.name + " = %{x:.6g}<extra>joint " + (j + 1) + "</extra>",
      }));
      job(d, () => Plotly.newPlot(d, areas.concat(marks), Object.assign({}, base, {
        title: { text: sugeno
          ? "output " + (o + 1) + " '" + v.name + "': each rule's output, height its firing strength; the " + F.defuzzification + " of them"
          : "output " + (o + 1) + " '" + v.name + "': aggregated set and crisp value (" + F.defuzzification + ")", font: { size: 14 } },
        xaxis: { title: { text: v.name + " (universe [" + v.range.join(", ") + "])" }, range: range },
        yaxis: { title: { text: sugeno ? "firing strength" : "degree of membership" }, range: [0, 1.12] },
        legend: { orientation: "h", y: -0.3 },
      }), CONFIG));
      return d;
    });

    // Control surfaces in 3D, each joint's operating point on them.
    const surfaceDivs = F.surfaces.map((s, o) => {
      const d = mk("surface-" + ri + "-" + o, 460);
      const z = f32(s.z), nx = s.x.length, zs = [];
      for (let j = 0; j < s.y.length; j++) zs.push(Array.from(z.subarray(j * nx, (j + 1) * nx)));
      const v = F.outputs[o], a = F.inputs[0].name, b = F.inputs[1].name;
      job(d, () => Plotly.newPlot(d, [
        { type: "surface", name: v.name, x: s.x, y: s.y, z: zs, colorscale: "Viridis", opacity: 0.9,
          colorbar: { title: { text: v.name }, len: 0.8 },
          hovertemplate: a + " %{x:.3g}, " + b + " %{y:.3g}: " + v.name + " %{z:.4g}<extra></extra>" },
        { type: "scatter3d", mode: "markers", name: "joints now", x: [0, 0, 0], y: [0, 0, 0], z: [0, 0, 0],
          marker: { size: 6, color: JOINTS.map((j) => COLOURS[j]), line: { color: "#000", width: 1 } },
          text: JOINTS.map((j) => "joint " + (j + 1)), hovertemplate: "%{text}: " + a + " %{x:.4g}, " + b + " %{y:.4g}, " + v.name + " %{z:.5g}<extra></extra>" },
      ], {
        font: FONT, margin: { l: 0, r: 0, t: 40, b: 0 }, showlegend: false,
        title: { text: "control surface " + v.name + "(" + a + ", " + b + "); dots: the joints now", font: { size: 14 } },
        scene: { aspectmode: "cube", xaxis: { title: { text: a } }, yaxis: { title: { text: b } }, zaxis: { title: { text: v.name } },
          camera: { eye: { x: -1.6, y: -1.6, z: 1.1 } } },
      }, CONFIG));
      return d;
    });

    function nearestFrame(t) {
      let lo = 0, hi = tnum.length - 1;
      if (t <= tnum[0]) return 0;
      if (t >= tnum[hi]) return hi;
      while (hi - lo > 1) {
        const mid = (lo + hi) >> 1;
        if (tnum[mid] <= t) lo = mid; else hi = mid;
      }
      return t - tnum[lo] <= tnum[hi] - t ? lo : hi;
    }

    let shown = -1;
    function update(t) {
      const k = nearestFrame(t);
      if (k === shown) return;
      shown = k;
      const drawn = (d) => Boolean(d.layout); // graphs not drawn yet get it when drawn
      const at = (arr, n, j) => Array.from(arr.subarray((3 * k + j) * n, (3 * k + j + 1) * n));
      const X = JOINTS.map((j) => at(inp, NI, j)), W = JOINTS.map((j) => at(fir, R, j));
      const Y = JOINTS.map((j) => at(out, NO, j)), G = JOINTS.map((j) => at(gains, 2, j));
      state.setAttribute("data-time", times[k]);
      state.setAttribute("data-rule-inputs", X.map((x) => x.map(String).join(" ")).join(";"));
      state.setAttribute("data-rule-firing", W.map((w) => w.map(String).join(" ")).join(";"));
      state.setAttribute("data-rule-outputs", Y.map((y) => y.map(String).join(" ")).join(";"));
      state.textContent = "rule viewer at t = " + times[k] + " s";
      JOINTS.forEach((j) => {
        const vals = [].concat(X[j], Y[j], G[j]);
        vals.forEach((v, c) => { cells[j][c + 1].textContent = Number.isFinite(v) ? v.toPrecision(6) : "-"; });
      });
      if (drawn(firingDiv)) Plotly.restyle(firingDiv, { "marker.color": W }, JOINTS);
      inputDivs.forEach(({ div, first }, a) => {
        if (!drawn(div)) return;
        Plotly.restyle(div, { x: JOINTS.map((j) => [X[j][a], X[j][a]]) }, JOINTS.map((j) => first + j));
      });
      outputDivs.forEach((d, o) => {
        if (!drawn(d)) return;
        const upd = { x: JOINTS.map((j) => [Y[j][o], Y[j][o]]) };
        Plotly.restyle(d, upd, JOINTS.map((j) => 3 + j));
        if (sugeno) {
          const xs = [], ys = [];
          for (const j of JOINTS) {
            const z = zAt(k, j, o), px = [], py = [];
            for (let r = 0; r < R; r++) {
              if (!Number.isFinite(z[r]) || W[j][r] === 0) continue;
              px.push(z[r], z[r], null); py.push(0, W[j][r], null);
            }
            xs.push(px); ys.push(py);
          }
          Plotly.restyle(d, { x: xs, y: ys }, JOINTS);
        } else if (hasSets) {
          const ys = JOINTS.map((j) => {
            const off = ((3 * k + j) * NO + o) * NP;
            return Array.from(sets.subarray(off, off + NP), (q) => q / 65535);
          });
          Plotly.restyle(d, { y: ys }, JOINTS);
        }
      });
      surfaceDivs.forEach((d, o) => {
        if (!drawn(d)) return;
        Plotly.restyle(d, { x: [X.map((x) => x[0])], y: [X.map((x) => x[1])], z: [Y.map((y) => y[o])] }, [1]);
      });
    }
    updates.push(update);
    return jobs;
  }

  // ------------------------------------------------------------- sweep

  function sweepPage() {
    const grid = el("div", { class: "plots" });
    app.appendChild(el("p", { text: DATA.note }));
    app.appendChild(grid);
    const plot = (id, data, layout) => {
      const div = el("div", { class: "plot", id: id, style: "height: 420px" });
      grid.appendChild(el("div", { class: "panel" }, [div]));
      return Plotly.newPlot(div, data, Object.assign({ font: FONT, margin: { l: 70, r: 20, t: 50, b: 110 } }, layout), CONFIG);
    };
    const jobs = [];
    for (const m of DATA.metrics) {
      const boxes = m.cases.map((c, i) => ({
        type: "box", name: c.label, y: c.values, boxpoints: c.values.length <= 200 ? "all" : "outliers",
        jitter: 0.4, pointpos: 0, marker: { size: 3, color: COLOURS[c.controller % 7] },
        line: { color: COLOURS[c.controller % 7] }, hovertemplate: "%{y:.6g}<extra>" + c.label + "</extra>",
      }));
      jobs.push(() => plot("dist-" + m.key, boxes, {
        title: { text: m.title + " per case (box: 25-75 %, whiskers: 1.5 IQR)", font: { size: 14 } },
        yaxis: { title: { text: m.title + " [" + m.unit + "]" }, type: m.log ? "log" : "linear" },
        showlegend: false, xaxis: { automargin: true, tickangle: -30 },
      }));
      if (m.paired && m.paired.length) {
        const diff = m.paired.map((c, i) => ({
          type: "box", name: c.label, y: c.values, boxpoints: c.values.length <= 200 ? "all" : "outliers",
          jitter: 0.4, pointpos: 0, marker: { size: 3, color: COLOURS[(i + 1) % 7] },
          hovertemplate: "%{y:.6g}<extra>" + c.label + "</extra>",
        }));
        jobs.push(() => plot("paired-" + m.key, diff, {
          title: { text: m.title + ": paired difference, same draws", font: { size: 14 } },
          yaxis: { title: { text: "difference [" + m.unit + "]" }, zeroline: true },
          showlegend: false, xaxis: { automargin: true, tickangle: -30 },
        }));
      }
    }
    for (const h of DATA.heatmaps) {
      const positive = h.z.every((row) => row.every((v) => v === null || v > 0));
      const z = h.z.map((row) => row.map((v) => (v === null ? null : positive ? Math.log10(v) : v)));
      const flat = z.flat().filter((v) => v !== null);
      const cb = { title: { text: h.value_title + (positive ? " (log scale)" : "") } };
      if (positive && flat.length) Object.assign(cb, logTicks(Math.min(...flat), Math.max(...flat)));
      jobs.push(() => plot("heatmap-" + h.key, [{
        type: "heatmap", x: h.x, y: h.y, z: z, customdata: h.z, colorscale: "Viridis", colorbar: cb,
        hovertemplate: h.x_title + " %{x}<br>" + h.y_title + " %{y}<br>%{customdata:.6g}<extra></extra>",
        xgap: 1, ygap: 1,
      }], {
        title: { text: h.title, font: { size: 14 } },
        xaxis: { title: { text: h.x_title }, type: "category" },
        yaxis: { title: { text: h.y_title }, type: "category" },
      }));
    }
    const next = (i) => {
      if (i >= jobs.length) { markReady(); return; }
      jobs[i]().then(() => setTimeout(() => next(i + 1), 0));
    };
    next(0);
  }

  // ------------------------------------------------------------- workspace

  function workspacePage() {
    app.appendChild(el("p", { text: DATA.note }));
    const div = el("div", { class: "view3d", id: "view3d", style: "width: 100%; height: 780px" });
    app.appendChild(el("div", { class: "panel" }, [div]));
    const P = f32(DATA.points), C = f32(DATA.cond), Q = f32(DATA.path);
    const xs = [], ys = [], zs = [], cs = [];
    for (let i = 0; i < C.length; i++) {
      xs.push(P[3 * i]); ys.push(P[3 * i + 1]); zs.push(P[3 * i + 2]); cs.push(Math.log10(C[i]));
    }
    const px = [], py = [], pz = [];
    for (let i = 0; i < Q.length / 3; i++) { px.push(Q[3 * i]); py.push(Q[3 * i + 1]); pz.push(Q[3 * i + 2]); }
    const B = DATA.mechanism.base_joints.map((b) => b.map((v) => v * 1e3));
    B.push(B[0]);
    let lo = Infinity, hi = -Infinity;
    for (const c of cs) { lo = Math.min(lo, c); hi = Math.max(hi, c); }
    const bar = Object.assign({ title: { text: "cond J (log scale)" } }, logTicks(lo, hi));
    Plotly.newPlot(div, [
      {
        type: "scatter3d", mode: "markers", name: "reachable grid points", x: xs, y: ys, z: zs,
        marker: { size: 2.5, color: cs, colorscale: "Viridis", cmin: lo, cmax: hi, colorbar: bar, opacity: 0.6 },
        customdata: Array.from(C), hovertemplate: "(%{x:.2f}, %{y:.2f}, %{z:.2f}) mm<br>cond J %{customdata:.4g}<extra></extra>",
      },
      { type: "scatter3d", mode: "lines", name: "the paper's path", x: px, y: py, z: pz, line: { color: "#d62728", width: 7 } },
      {
        type: "scatter3d", mode: "lines+markers", name: "base and actuated joints",
        x: B.map((b) => b[0]), y: B.map((b) => b[1]), z: B.map((b) => b[2]),
        line: { color: "#555", width: 6 }, marker: { size: 5, color: "#333", symbol: "square" },
      },
    ], {
      font: FONT, margin: { l: 0, r: 0, t: 30, b: 0 }, legend: { x: 0, y: 1 },
      title: { text: DATA.title },
      scene: { aspectmode: "data", xaxis: { title: { text: "x [mm]" } }, yaxis: { title: { text: "y [mm]" } }, zaxis: { title: { text: "z [mm]" } } },
    }, CONFIG).then(markReady);
  }

  if (DATA.kind === "runs") runsPage();
  else if (DATA.kind === "sweep") sweepPage();
  else if (DATA.kind === "workspace") workspacePage();
})();
