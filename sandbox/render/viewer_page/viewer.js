// The run viewer: reads the run from the inline JSON and draws the tick under the slider.
// World drawing uses metres with y up (a group flipped once); text is placed unflipped.
// Every text from the data goes in through textContent, never as markup.
"use strict";
(function () {
  const D = JSON.parse(document.getElementById("run-data").textContent);
  if (D.version !== 1) throw new Error("run data version " + D.version + " is not supported by this page");
  const R = D.run, W = D.world, ROB = D.robot, C = D.colors;
  const N = R.t.length;
  const SVG = "http://www.w3.org/2000/svg";
  const $ = (id) => document.getElementById(id);
  const deg = (a) => a * 180 / Math.PI;
  const finite = (v) => v !== null && v !== undefined && Number.isFinite(v);

  function el(tag, attrs, parent) {
    const e = document.createElementNS(SVG, tag);
    for (const k in attrs || {}) e.setAttribute(k, attrs[k]);
    if (parent) parent.appendChild(e);
    return e;
  }
  function html(tag, cls, text, parent) {
    const e = document.createElement(tag);
    if (cls) e.className = cls;
    if (text !== undefined && text !== null) e.textContent = text;
    if (parent) parent.appendChild(e);
    return e;
  }
  const signed = (v, digits) => (v >= 0 ? "+" : "−") + Math.abs(v).toFixed(digits);
  const fmtAngle = (a) => finite(a) ? signed(deg(a), 1) + "° (" + signed(a, 3) + " rad)" : "—";

  // --- the arena -----------------------------------------------------------------------------
  const [xmin, ymin, xmax, ymax] = W.bounds;
  const span = Math.max(xmax - xmin, ymax - ymin);
  const pad = 0.03 * span;
  const arena = $("arena");
  const fullBox = [xmin - pad, -(ymax + pad), xmax - xmin + 2 * pad, ymax - ymin + 2 * pad];
  arena.setAttribute("viewBox", fullBox.join(" "));
  const FONT0 = 0.022 * span;  // [m] text height in the arena, seen whole
  let FONT = FONT0, zoom = 1;
  // layers, bottom to top: the static world, its labels, what moves, its labels
  const layer = (flip) => el("g", flip ? { transform: "scale(1,-1)" } : { "font-size": FONT, "font-family": "system-ui, sans-serif" }, arena);
  const world = layer(true), labels = layer(false), live = layer(true), liveLabels = layer(false);
  const stroke = (color, width, extra) => Object.assign({ fill: "none", stroke: color, "stroke-width": width,
    "vector-effect": "non-scaling-stroke", "stroke-linejoin": "round", "stroke-linecap": "round" }, extra || {});
  const pts = (rows) => rows.filter((p) => p && finite(p[0]) && finite(p[1])).map((p) => p[0] + "," + p[1]).join(" ");
  const halo = (color) => ({ fill: color, "font-weight": 600, "paint-order": "stroke", stroke: "#fff", "stroke-width": 3,
    "vector-effect": "non-scaling-stroke" });
  function text(x, y, str, attrs, parent) {
    const t = el("text", Object.assign({ x: x, y: -y }, attrs || {}), parent || labels);
    t.textContent = str;
    return t;
  }

  el("rect", { x: xmin, y: ymin, width: xmax - xmin, height: ymax - ymin, fill: C.floor, stroke: C.wall,
    "stroke-width": 2.5, "vector-effect": "non-scaling-stroke" }, world);
  const boxes = [];
  W.obstacles.forEach((o) => {
    if (o.movable) {
      const [w, h] = o.size;
      const g = el("g", {}, world);
      el("rect", { x: -w / 2, y: -h / 2, width: w, height: h, fill: C.box, stroke: C.box_edge, "stroke-width": 1,
        "vector-effect": "non-scaling-stroke" }, g);
      boxes.push(g);
      const v = o.vertices;  // the start pose, until the run says otherwise
      const cx = v.reduce((s, p) => s + p[0], 0) / v.length, cy = v.reduce((s, p) => s + p[1], 0) / v.length;
      const ang = Math.atan2(v[1][1] - v[0][1], v[1][0] - v[0][0]);
      g.setAttribute("transform", `translate(${cx} ${cy}) rotate(${deg(ang)})`);
    } else if (o.kind === "circle") {
      el("circle", { cx: o.center[0], cy: o.center[1], r: o.radius, fill: C.obstacle, stroke: C.obstacle_edge,
        "stroke-width": 1, "vector-effect": "non-scaling-stroke" }, world);
    } else {
      el("polygon", { points: pts(o.vertices), fill: C.obstacle, stroke: C.obstacle_edge, "stroke-width": 1,
        "vector-effect": "non-scaling-stroke" }, world);
    }
  });

  function poseMarker(p, color, label) {  // start and goal: a ring with a heading tick
    const g = el("g", {}, world);
    el("circle", Object.assign({ cx: p[0], cy: p[1], r: ROB.radius }, stroke(color, 1.6)), g);
    if (finite(p[2])) {
      const r = ROB.radius;
      el("line", Object.assign({ x1: p[0], y1: p[1], x2: p[0] + 1.5 * r * Math.cos(p[2]), y2: p[1] + 1.5 * r * Math.sin(p[2]) },
        stroke(color, 1.6)), g);
    }
    text(p[0], p[1] - 1.25 * ROB.radius - FONT, label, { fill: color, "text-anchor": "middle" });
  }
  poseMarker(W.start, C.start, "start");
  if (D.aims) poseMarker(W.goal, C.goal, "goal");  // an open-loop drive aims at no goal

  if (D.plan.path.length > 1)
    el("polyline", Object.assign({ points: pts(D.plan.path) }, stroke(C.path, 1.4, { "stroke-dasharray": "6 4" })), world);
  D.plan.waypoints.forEach((w, i) => {
    el("circle", Object.assign({ cx: w[0], cy: w[1], r: 0.18 * ROB.radius, fill: C.floor }, stroke(C.waypoint, 1.4), { fill: C.floor }), world);
    text(w[0] + 0.3 * ROB.radius, w[1] + 0.3 * ROB.radius, String(i + 1), Object.assign(halo(C.waypoint), { class: "wpnum" }));
  });

  // the whole run, faint; then what has been driven up to the tick
  el("polyline", Object.assign({ points: pts(R.pose) }, stroke(C.trail, 1, { opacity: 0.22 })), live);
  for (let k = 0; k + 1 < N; k++)  // a slipping tick colours its segment
    if (R.slip[k][0] || R.slip[k][1])
      el("line", Object.assign({ x1: R.pose[k][0], y1: R.pose[k][1], x2: R.pose[k + 1][0], y2: R.pose[k + 1][1],
        class: "slipseg", "data-k": k }, stroke(C.slip, 3.5, { opacity: 0.3 })), live);
  const driven = el("polyline", Object.assign({ id: "driven" }, stroke(C.trail, 2)), live);
  const contactMarks = R.contacts.map((c, m) => {
    const p = R.contact_xy[m];
    const g = el("g", { transform: `translate(${p[0]} ${p[1]})`, visibility: "hidden" }, live);
    const s = 0.35 * ROB.radius;
    el("path", Object.assign({ d: `M${-s},${-s}L${s},${s}M${-s},${s}L${s},${-s}` }, stroke(C.contact, 2)), g);
    return [c[0], g];
  });

  const estimateNames = Object.keys(D.estimates);
  const estColors = [C.estimate, "#0f766e", "#a21caf"];
  const estimateViews = estimateNames.map((name, i) => {
    const color = estColors[i % estColors.length];
    const line = el("polyline", stroke(color, 1.4, { "stroke-dasharray": "3 3" }), live);
    const ghost = el("g", { class: "estimate-ghost" }, live);
    el("circle", Object.assign({ r: ROB.radius }, stroke(color, 1.4, { "stroke-dasharray": "4 3" })), ghost);
    el("line", Object.assign({ x1: 0, y1: 0, x2: 1.3 * ROB.radius, y2: 0 }, stroke(color, 1.4)), ghost);
    return { name: name, rows: D.estimates[name], color: color, line: line, ghost: ghost };
  });

  // the error terms as geometry: the line to the target (ρ), the bearing α and the heading η as arcs
  const geom = el("g", { id: "geometry" }, live);
  const rhoLine = el("line", stroke("#1f6fb4", 1.5, { "stroke-dasharray": "5 3" }), geom);
  const headRay = el("line", stroke("#6b7280", 1, { "stroke-dasharray": "2 3" }), geom);
  const goalRay = el("line", stroke("#7b61ff", 1, { "stroke-dasharray": "2 3" }), geom);
  const alphaArc = el("path", stroke("#b45309", 2, { id: "alpha-arc" }), geom);
  const etaArc = el("path", stroke("#7b61ff", 2, { id: "eta-arc" }), geom);
  const targetMark = el("path", stroke(C.target, 2.2), geom);
  const targetHeading = el("line", stroke(C.target, 2.2), geom);
  const rhoText = text(0, 0, "", halo("#1f6fb4"), liveLabels);
  const alphaText = text(0, 0, "", halo("#b45309"), liveLabels);
  const etaText = text(0, 0, "", halo("#7b61ff"), liveLabels);

  // the robot: body, wheels, and an arrow to its front
  const robot = el("g", { id: "robot" }, live);
  const r = ROB.radius;
  const body = el("circle", { r: r, fill: C.robot, stroke: C.robot_edge, "stroke-width": 1.2, "vector-effect": "non-scaling-stroke" }, robot);
  const wl = ROB.wheel_radius, ww = Math.max(ROB.wheel_width, 0.08 * r);
  [1, -1].forEach((side) => el("rect", { x: -wl, y: side * ROB.axle / 2 - ww / 2, width: 2 * wl, height: ww, fill: C.wheel }, robot));
  el("path", { d: `M${-0.45 * r},0 L${0.55 * r},0`, stroke: C.heading, "stroke-width": 0.16 * r, "stroke-linecap": "round" }, robot);
  el("path", { d: `M${1.05 * r},0 L${0.35 * r},${0.42 * r} L${0.5 * r},0 L${0.35 * r},${-0.42 * r} Z`, fill: C.heading,
    stroke: C.robot_edge, "stroke-width": 0.8, "vector-effect": "non-scaling-stroke" }, robot);

  function arcPath(cx, cy, radius, a0, delta) {
    const a1 = a0 + delta;
    const x0 = cx + radius * Math.cos(a0), y0 = cy + radius * Math.sin(a0);
    const x1 = cx + radius * Math.cos(a1), y1 = cy + radius * Math.sin(a1);
    return `M${x0},${y0} A${radius},${radius} 0 ${Math.abs(delta) > Math.PI ? 1 : 0} ${delta > 0 ? 1 : 0} ${x1},${y1}`;
  }

  // legend: each swatch is the mark it names
  const legend = $("arena-legend");
  function swatch(name, draw) {
    const s = html("span", "", null, legend);
    const svg = el("svg", { viewBox: "0 0 22 12" }, s);
    draw(svg);
    html("span", "", name, s);
  }
  const sline = (color, w, dash) => (svg) => el("line", { x1: 1, y1: 6, x2: 21, y2: 6, stroke: color, "stroke-width": w,
    "stroke-dasharray": dash || "" }, svg);
  swatch("driven", sline(C.trail, 2));
  if (R.slip.some((s) => s[0] || s[1])) swatch("wheel slip", sline(C.slip, 4, ""));
  if (D.plan.path.length > 1) swatch("planned path", sline(C.path, 1.5, "4 3"));
  if (D.plan.waypoints.length) swatch("waypoint", (svg) => el("circle", { cx: 11, cy: 6, r: 3.5, fill: C.floor, stroke: C.waypoint, "stroke-width": 1.5 }, svg));
  if (D.aims) swatch("target", (svg) => el("path", { d: "M7,6H15M11,2V10", stroke: C.target, "stroke-width": 2 }, svg));
  if (R.contacts.length) swatch("contact", (svg) => el("path", { d: "M7,2L15,10M7,10L15,2", stroke: C.contact, "stroke-width": 2 }, svg));
  estimateViews.forEach((v) => swatch(v.name, sline(v.color, 1.5, "3 2")));
  if (D.aims) swatch("ρ", sline("#1f6fb4", 1.5, "4 2"));
  if (D.aims) swatch("α", (svg) => el("path", { d: "M3,10 A9,9 0 0 1 12,3", fill: "none", stroke: "#b45309", "stroke-width": 2 }, svg));
  if (D.aims) swatch("η", (svg) => el("path", { d: "M3,10 A9,9 0 0 1 12,3", fill: "none", stroke: "#7b61ff", "stroke-width": 2 }, svg));

  // --- side panel: wheels and marks ----------------------------------------------------------
  const LIMIT = ROB.max_wheel_speed, RANGE = 1.3 * LIMIT;
  const wheelViews = ["L", "R"].map((side, i) => {
    const row = html("div", "wheel", null, $("wheels"));
    html("b", "", side, row);
    const svg = el("svg", { viewBox: "0 0 300 34", preserveAspectRatio: "none" }, row);
    const X = (v) => 150 + 150 * Math.max(-RANGE, Math.min(RANGE, v)) / RANGE;
    el("rect", { x: 0, y: 8, width: 300, height: 18, fill: C.track }, svg);
    el("line", { x1: 150, y1: 2, x2: 150, y2: 32, stroke: "#9aa0a8" }, svg);
    [-LIMIT, LIMIT].forEach((v) => el("line", { x1: X(v), y1: 0, x2: X(v), y2: 34, stroke: C.warn, "stroke-width": 1.5, "stroke-dasharray": "3 2" }, svg));
    const applied = el("rect", { y: 11, height: 12, fill: C.bar, class: "applied" }, svg);
    const requested = el("rect", { y: 8, height: 18, fill: "none", stroke: C.text, "stroke-width": 1.5, class: "requested" }, svg);
    const beyond = el("path", { fill: C.warn }, svg);
    const vals = html("div", "vals mono", "", row);
    return { X: X, applied: applied, requested: requested, beyond: beyond, vals: vals, i: i };
  });
  html("div", "muted small", `limit ±${LIMIT.toFixed(2)} rad/s, acceleration ${ROB.max_wheel_accel.toFixed(0)} rad/s²`, $("wheels"));
  const marks = {};
  [["sat", "saturated", "a request beyond the speed limit"], ["acc", "accel. limit", "the acceleration limit held a wheel back"],
   ["slip", "slip", "a wheel slid over the floor"], ["bump", "contact", "the chassis touched something"]].forEach(([key, name, tip]) => {
    marks[key] = html("span", "mark " + key, name, $("marks"));
    marks[key].title = tip;
  });

  // --- the lab's own function: the commands, the odometry estimates --------------------------
  const lab = $("lab");
  let commandRows = [];
  if (D.commands.length) {
    html("h2", "", "Commands (φ̇L, φ̇R, duration)", lab);
    const table = html("table", "mono", null, lab);
    const head = html("tr", "", null, table);
    ["#", "φ̇L rad/s", "φ̇R rad/s", "s"].forEach((h) => html("th", "", h, head));
    commandRows = D.commands.map((c, i) => {
      const tr = html("tr", "", null, table);
      html("td", "", String(i + 1), tr);
      c.forEach((v, j) => html("td", "", finite(v) ? (j < 2 ? signed(v, 3) : v.toFixed(3)) : "—", tr));
      return tr;
    });
  }
  const estimateReadouts = estimateViews.map((v) => {
    if (estimateViews.length && v === estimateViews[0]) html("h2", "", "Odometry estimate vs true pose", lab);
    const div = html("div", "mono small", "", lab);
    div.style.color = v.color;
    return div;
  });

  // --- plots ---------------------------------------------------------------------------------
  const t0 = R.t[0], t1 = R.t[N - 1] > R.t[0] ? R.t[N - 1] : R.t[0] + 1;
  const tolerance = W.position_tolerance;
  // α means nothing once the position is reached: it is left out there (page and plots alike)
  const alphaShown = (k) => finite(R.errors[k][0]) && R.errors[k][0] > tolerance && finite(R.errors[k][1]);
  const plots = [];
  function plot(id, title, unit, series, extraLines) {
    const box = html("div", "plot", null, $("plots"));
    box.id = id;
    html("h3", "", title, box);
    const area = html("div", "area", null, box);
    const svg = el("svg", { viewBox: "0 0 1000 100", preserveAspectRatio: "none" }, area);
    let lo = Infinity, hi = -Infinity;
    series.forEach((s) => s.values.forEach((v) => { if (finite(v)) { lo = Math.min(lo, v); hi = Math.max(hi, v); } }));
    (extraLines || []).forEach((v) => { lo = Math.min(lo, v); hi = Math.max(hi, v); });
    if (!(hi > lo)) { lo = (finite(lo) ? lo : 0) - 1; hi = lo + 2; }
    const m = 0.06 * (hi - lo); lo = lo >= 0 ? 0 : lo - m; hi += m;
    const X = (t) => 1000 * (t - t0) / (t1 - t0);
    const Y = (v) => 100 * (hi - v) / (hi - lo);
    if (lo < 0 && hi > 0) el("line", { x1: 0, x2: 1000, y1: Y(0), y2: Y(0), stroke: "#c4c8ce", "vector-effect": "non-scaling-stroke" }, svg);
    (extraLines || []).forEach((v) => el("line", { x1: 0, x2: 1000, y1: Y(v), y2: Y(v), stroke: C.warn, "stroke-dasharray": "4 3", "vector-effect": "non-scaling-stroke" }, svg));
    series.forEach((s) => {
      let d = "", pen = "M";
      s.values.forEach((v, k) => {
        if (finite(v)) { d += pen + X(R.t[k]).toFixed(2) + "," + Y(v).toFixed(2); pen = "L"; } else pen = "M";
      });
      el("path", Object.assign({ d: d }, stroke(s.color, s.width || 1.5, { "stroke-dasharray": s.dash || "" })), svg);
    });
    const cursor = el("line", { class: "cursor", x1: 0, x2: 0, y1: 0, y2: 100, stroke: C.text, "stroke-width": 1.5, "vector-effect": "non-scaling-stroke" }, svg);
    const num = (v) => Math.abs(v) >= 100 ? v.toFixed(0) : Math.abs(v) >= 10 ? v.toFixed(1) : v.toFixed(2);
    const ylab = (v, top) => { const d = html("div", "ylab", num(v) + " " + unit, area); d.style.top = top; };
    ylab(hi, "0"); ylab(lo, "calc(100% - 15px)");
    const xl = html("div", "xlab", null, box);
    html("span", "", t0.toFixed(1) + " s", xl); html("span", "", "time", xl); html("span", "", t1.toFixed(1) + " s", xl);
    const lg = html("div", "legend", null, box);
    series.forEach((s) => {
      const sp = html("span", "", null, lg);
      const sw = el("svg", { viewBox: "0 0 22 12" }, sp);
      el("line", { x1: 1, y1: 6, x2: 21, y2: 6, stroke: s.color, "stroke-width": s.width || 1.5, "stroke-dasharray": s.dash || "" }, sw);
      html("span", "", s.name, sp);
    });
    area.addEventListener("click", (ev) => {
      const b = area.getBoundingClientRect();
      const t = t0 + (t1 - t0) * Math.max(0, Math.min(1, (ev.clientX - b.left) / b.width));
      pause();
      show(nearestRow(t));
    });
    plots.push({ cursor: cursor, X: X });
  }
  const col = (i, scale) => R.errors.map((e) => finite(e[i]) ? e[i] * scale : null);
  if (D.aims) {
    plot("plot-rho", "ρ: distance to the target", "mm", [{ name: "ρ", color: "#1f6fb4", values: col(0, 1000) }]);
    plot("plot-angles", "α bearing and η heading", "°", [
      { name: "α (none where ρ ≤ tolerance)", color: "#b45309", values: R.errors.map((e, k) => alphaShown(k) ? deg(e[1]) : null) },
      { name: "η", color: "#7b61ff", values: col(2, 180 / Math.PI) }]);
  }
  if (estimateViews.length)
    plot("plot-drift", "odometry drift: estimate to true pose", "mm", estimateViews.map((v) => ({
      name: v.name, color: v.color, values: v.rows.map((e, k) => e && finite(e[0]) && finite(e[1])
        ? 1000 * Math.hypot(e[0] - R.pose[k][0], e[1] - R.pose[k][1]) : null) })));
  plot("plot-wheels", "wheel speeds", "rad/s", [
    { name: "applied L", color: "#1f6fb4", values: R.applied.map((w) => w[0]) },
    { name: "applied R", color: "#c2185b", values: R.applied.map((w) => w[1]) },
    { name: "requested L", color: "#1f6fb4", dash: "3 3", width: 1, values: R.requested.map((w) => w[0]) },
    { name: "requested R", color: "#c2185b", dash: "3 3", width: 1, values: R.requested.map((w) => w[1]) }],
    [-LIMIT, LIMIT]);

  // --- the tick on show ----------------------------------------------------------------------
  function rowAt(t) {  // the last row at or before t
    let lo = 0, hi = N - 1;
    if (t <= R.t[0]) return 0;
    while (lo < hi) { const mid = (lo + hi + 1) >> 1; if (R.t[mid] <= t) lo = mid; else hi = mid - 1; }
    return lo;
  }
  function nearestRow(t) {
    const k = rowAt(t);
    return k + 1 < N && Math.abs(R.t[k + 1] - t) < Math.abs(t - R.t[k]) ? k + 1 : k;
  }
  const slider = $("slider");
  slider.max = String(N - 1);
  const outcome = $("outcome");
  outcome.textContent = D.outcome || "no outcome recorded";
  outcome.classList.add(D.outcome === "reached" ? "reached" : D.aims && D.outcome ? "fail" : "none");
  $("title").textContent = D.title;
  if (!D.aims) ["ro-target", "ro-rho", "ro-alpha", "ro-eta"].forEach((id) => { $(id).closest("tr").hidden = true; });
  $("info").textContent = Object.keys(D.info).map((k) => k + " " + D.info[k]).join(" · ");
  const setText = (id, str, value) => { const e = $(id); e.textContent = str; if (value !== undefined) e.dataset.value = finite(value) ? String(value) : ""; };

  let current = -1;
  function show(k) {
    k = Math.max(0, Math.min(N - 1, k | 0));
    current = k;
    slider.value = String(k);
    const [x, y, th] = R.pose[k];
    robot.setAttribute("transform", `translate(${x} ${y}) rotate(${deg(th)})`);
    robot.dataset.tick = String(k);
    if (zoom > 1) {  // follow the robot, kept inside the arena
      const w = fullBox[2] / zoom, h = fullBox[3] / zoom;
      const left = Math.max(fullBox[0], Math.min(fullBox[0] + fullBox[2] - w, x - w / 2));
      const top = Math.max(fullBox[1], Math.min(fullBox[1] + fullBox[3] - h, -y - h / 2));
      arena.setAttribute("viewBox", [left, top, w, h].join(" "));
    }
    body.setAttribute("fill", R.bumped[k] ? C.bump : C.robot);
    driven.setAttribute("points", pts(R.pose.slice(0, k + 1)));
    const t = R.t[k];
    contactMarks.forEach(([tc, g]) => g.setAttribute("visibility", tc <= t ? "visible" : "hidden"));
    if (R.boxes.length) R.boxes[k].forEach((b, i) => boxes[i].setAttribute("transform", `translate(${b[0]} ${b[1]}) rotate(${deg(b[2])})`));

    // target (the controller's, else the goal) and the error terms as geometry
    geom.setAttribute("visibility", D.aims ? "visible" : "hidden");
    liveLabels.setAttribute("visibility", D.aims ? "visible" : "hidden");
    const tg = R.target[k];
    const ref = tg && finite(tg[0]) && finite(tg[1]) ? tg : W.goal;
    const [rho, alpha, eta] = R.errors[k];
    const s = 0.45 * r;
    targetMark.setAttribute("d", `M${ref[0] - s},${ref[1]}H${ref[0] + s}M${ref[0]},${ref[1] - s}V${ref[1] + s}`);
    if (finite(ref[2])) {
      targetHeading.setAttribute("x1", ref[0]); targetHeading.setAttribute("y1", ref[1]);
      targetHeading.setAttribute("x2", ref[0] + 1.6 * r * Math.cos(ref[2])); targetHeading.setAttribute("y2", ref[1] + 1.6 * r * Math.sin(ref[2]));
      targetHeading.setAttribute("visibility", "visible");
    } else targetHeading.setAttribute("visibility", "hidden");
    rhoLine.setAttribute("x1", x); rhoLine.setAttribute("y1", y); rhoLine.setAttribute("x2", ref[0]); rhoLine.setAttribute("y2", ref[1]);
    const arcA = Math.max(2.0 * r, 2.2 * FONT), arcE = arcA + Math.max(0.7 * r, 1.5 * FONT);
    const rays = arcE + 0.6 * FONT;
    headRay.setAttribute("x1", x); headRay.setAttribute("y1", y);
    headRay.setAttribute("x2", x + rays * Math.cos(th)); headRay.setAttribute("y2", y + rays * Math.sin(th));
    const showAlpha = alphaShown(k);
    alphaArc.setAttribute("d", showAlpha ? arcPath(x, y, arcA, th, alpha) : "");
    const showEta = finite(eta);
    etaArc.setAttribute("d", showEta ? arcPath(x, y, arcE, th, eta) : "");
    goalRay.setAttribute("visibility", showEta ? "visible" : "hidden");
    if (showEta) {
      goalRay.setAttribute("x1", x); goalRay.setAttribute("y1", y);
      goalRay.setAttribute("x2", x + rays * Math.cos(th + eta)); goalRay.setAttribute("y2", y + rays * Math.sin(th + eta));
    }
    // ρ's label beside the middle of its line, on the side away from the α arc
    const lx = ref[0] - x, ly = ref[1] - y, ll = Math.hypot(lx, ly) || 1;
    const side = showAlpha && alpha > 0 ? -1 : 1;
    const along = Math.max(0.5, 1 - 3 * FONT / ll);
    const mx = x + along * lx + side * 1.1 * FONT * ly / ll, my = y + along * ly - side * 1.1 * FONT * lx / ll;
    rhoText.setAttribute("x", mx); rhoText.setAttribute("y", -my + 0.35 * FONT);
    rhoText.setAttribute("text-anchor", "middle");
    // values beside the geometry once there is room for them (zoomed in, or a large robot); else the symbols
    const values = zoom > 1 || r > 2.5 * FONT;
    rhoText.textContent = ll > arcE + 4 * FONT ? "ρ" + (values ? " " + (rho * 1000).toFixed(0) + " mm" : "") : "";
    const label = (node, radius, a, str) => {
      node.setAttribute("x", x + radius * Math.cos(a));
      node.setAttribute("text-anchor", "middle");
      node.setAttribute("y", -(y + radius * Math.sin(a)) + 0.35 * FONT);
      node.textContent = str;
    };
    // each label sits off its arc's middle; turned away from the other when the two would meet
    const midA = th + (showAlpha ? alpha / 2 : 0), midE = th + (showEta ? eta / 2 : 0);
    const apart = Math.abs(Math.atan2(Math.sin(midA - midE), Math.cos(midA - midE))) < 0.5;
    label(alphaText, arcA + 0.8 * FONT, midA - (apart ? 0.45 : 0), showAlpha ? "α" + (values ? " " + signed(deg(alpha), 0) + "°" : "") : "");
    label(etaText, arcE + 1.0 * FONT, midE + (apart ? 0.3 : 0), showEta ? "η" + (values ? " " + signed(deg(eta), 0) + "°" : "") : "");

    // readouts
    setText("ro-tick", `${k} / ${N - 1}`, k);
    setText("ro-t", t.toFixed(3) + " s", t);
    setText("ro-phase", R.phase[k] || (k === N - 1 && N > 1 ? "— (the end of the record: no command)" : "—"));
    setText("ro-x", x.toFixed(4) + " m", x);
    setText("ro-y", y.toFixed(4) + " m", y);
    setText("ro-theta", fmtAngle(th), th);
    setText("ro-target", `(${ref[0].toFixed(3)}, ${ref[1].toFixed(3)}, ${finite(ref[2]) ? signed(deg(ref[2]), 1) + "°" : "any heading"})` + (ref === W.goal ? " goal" : ""));
    setText("ro-rho", finite(rho) ? (rho * 1000).toFixed(1) + " mm" : "—", rho);
    setText("ro-alpha", showAlpha ? fmtAngle(alpha) : "— (at the goal position)", showAlpha ? alpha : null);
    setText("ro-eta", fmtAngle(eta), eta);
    wheelViews.forEach((w) => {
      const req = R.requested[k][w.i], app = R.applied[k][w.i];
      const x0 = w.X(0);
      w.applied.setAttribute("x", Math.min(x0, w.X(app))); w.applied.setAttribute("width", Math.abs(w.X(app) - x0));
      w.requested.setAttribute("x", Math.min(x0, w.X(req))); w.requested.setAttribute("width", Math.abs(w.X(req) - x0));
      // a request beyond the drawn range gets an arrow at the end of the track
      w.beyond.setAttribute("d", Math.abs(req) > RANGE ? (req > 0 ? "M300,17 L290,9 L290,25 Z" : "M0,17 L10,9 L10,25 Z") : "");
      const flags = [R.saturated[k][w.i] ? "saturated" : "", R.accel_limited[k][w.i] ? "accel. limit" : "", R.slip[k][w.i] ? "slip" : ""].filter(Boolean);
      w.vals.textContent = `requested ${signed(req, 2)}  applied ${signed(app, 2)} rad/s` + (flags.length ? "  · " + flags.join(", ") : "");
      w.vals.dataset.requested = String(req); w.vals.dataset.applied = String(app);
    });
    marks.sat.classList.toggle("on", !!(R.saturated[k][0] || R.saturated[k][1]));
    marks.acc.classList.toggle("on", !!(R.accel_limited[k][0] || R.accel_limited[k][1]));
    marks.slip.classList.toggle("on", !!(R.slip[k][0] || R.slip[k][1]));
    marks.bump.classList.toggle("on", !!R.bumped[k]);
    const now = /^command (\d+)\//.exec(R.phase[k] || "");
    commandRows.forEach((tr, i) => tr.classList.toggle("now", !!now && Number(now[1]) === i + 1));
    estimateViews.forEach((v, i) => {
      const e = v.rows[k];
      v.line.setAttribute("points", pts(v.rows.slice(0, k + 1)));
      const ok = e && finite(e[0]) && finite(e[1]);
      v.ghost.setAttribute("visibility", ok ? "visible" : "hidden");
      if (ok) v.ghost.setAttribute("transform", `translate(${e[0]} ${e[1]}) rotate(${finite(e[2]) ? deg(e[2]) : 0})`);
      estimateReadouts[i].textContent = ok
        ? `${v.name}: (${e[0].toFixed(4)}, ${e[1].toFixed(4)}, ${finite(e[2]) ? signed(deg(e[2]), 1) + "°" : "—"}), drift ${(Math.hypot(e[0] - x, e[1] - y) * 1000).toFixed(1)} mm`
        : `${v.name}: no estimate at this tick`;
    });
    plots.forEach((p) => { const cx = p.X(t); p.cursor.setAttribute("x1", cx); p.cursor.setAttribute("x2", cx); });
    $("slider-label").textContent = `tick ${k}/${N - 1} · t = ${t.toFixed(2)} s`;
  }

  // --- the timeline --------------------------------------------------------------------------
  let playing = false, simTime = R.t[0], last = null, frame = null;
  const play = $("btn-play");
  function pause() {
    playing = false; play.textContent = "▶ play";
    if (frame !== null) cancelAnimationFrame(frame);
    frame = null;
  }
  function tick(now) {
    if (!playing) return;
    if (last !== null) simTime += (now - last) / 1000 * Number($("speed").value);
    last = now;
    const k = rowAt(simTime);
    if (k !== current) show(k);
    if (k >= N - 1) { pause(); return; }
    frame = requestAnimationFrame(tick);
  }
  function start() {
    if (current >= N - 1) show(0);
    playing = true; play.textContent = "❚❚ pause";
    simTime = R.t[current]; last = null;
    frame = requestAnimationFrame(tick);
  }
  const toggle = () => (playing ? pause() : start());
  const step = (d) => { pause(); show(current + d); };
  play.addEventListener("click", toggle);
  $("btn-prev").addEventListener("click", () => step(-1));
  $("btn-next").addEventListener("click", () => step(1));
  $("btn-first").addEventListener("click", () => { pause(); show(0); });
  $("btn-last").addEventListener("click", () => { pause(); show(N - 1); });
  slider.addEventListener("input", () => { pause(); show(Number(slider.value)); });
  $("zoom").addEventListener("change", () => {
    zoom = Number($("zoom").value);
    FONT = FONT0 / zoom;
    labels.setAttribute("font-size", FONT);
    liveLabels.setAttribute("font-size", FONT);
    if (zoom === 1) arena.setAttribute("viewBox", fullBox.join(" "));
    show(current);
  });
  document.addEventListener("keydown", (ev) => {
    if (ev.target && ev.target.tagName === "SELECT") return;
    const keys = { ArrowLeft: () => step(-1), ArrowRight: () => step(1), " ": toggle,
      Home: () => { pause(); show(0); }, End: () => { pause(); show(N - 1); } };
    const action = keys[ev.key];
    if (!action) return;
    ev.preventDefault();  // the slider and buttons would act on the key too, or the page scroll
    action();
  }, true);
  show(0);
  document.body.dataset.ready = "1";
})();
