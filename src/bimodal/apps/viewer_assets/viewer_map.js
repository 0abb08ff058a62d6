// --------------------------------------------------------------------------------------
// map page
// --------------------------------------------------------------------------------------

const UNIT_SHOW = { "m/s": [1e3, "mm/s"], m: [1e3, "mm"], "N m": [1e3, "mN m"] };

// a value within 1e-9 of a span of zero is zero: the round-off of a sum that cancels
// (-1.71e-14) is not printed
function snapZero(v, span) {
  return Number.isFinite(v) && Math.abs(v) < 1e-9 * Math.abs(span) ? 0 : v;
}
// the markers of views/plotting_map.py MODE_MARKERS, drawn on a canvas
const MODE_MARK = { stationary: ".", crawling: "s", "micro-hopping": "^", "rotational-hopping": "o",
  ballistic: "*", tumbling: "v", wheelie: "D", tilted: "<", undetermined: "d", none: "x" };

function colormap(v, lo, hi, diverging) {
  // RdBu_r around zero when values run both ways, else viridis (a few stops, linear)
  const stops = diverging
    ? [[0, [33, 102, 172]], [0.25, [103, 169, 207]], [0.5, [247, 247, 247]], [0.75, [239, 138, 98]], [1, [178, 24, 43]]]
    : [[0, [68, 1, 84]], [0.25, [59, 82, 139]], [0.5, [33, 145, 140]], [0.75, [94, 201, 98]], [1, [253, 231, 37]]];
  let u;
  if (diverging) u = v < 0 ? 0.5 - 0.5 * v / lo : 0.5 + 0.5 * v / hi;
  else u = (v - lo) / (hi - lo || 1);
  u = Math.max(0, Math.min(1, u));
  for (let i = 1; i < stops.length; i++) {
    if (u <= stops[i][0]) {
      const [a, ca] = stops[i - 1], [b, cb] = stops[i], w = (u - a) / (b - a);
      return `rgb(${ca.map((x, j) => Math.round(x + w * (cb[j] - x))).join(",")})`;
    }
  }
  return "rgb(0,0,0)";
}

function mapPage() {
  const A = P.axes, nd = A.length;
  const shape = A.map((a) => a.values.length);
  const strides = shape.map((_, i) => shape.slice(i + 1).reduce((x, y) => x * y, 1));
  const ncell = shape.reduce((x, y) => x * y, 1);
  const vars = {};
  for (const [k, v] of Object.entries(P.scalars)) vars[k] = { ...v, values: f32(v.data) };
  const rodVars = {};
  for (const [k, v] of Object.entries(P.per_rod)) rodVars[k] = { ...v, values: f32(v.data) };
  for (const v of [...Object.values(vars), ...Object.values(rodVars)]) {
    let lo = Infinity, hi = -Infinity;
    for (const x of v.values) if (Number.isFinite(x)) { lo = Math.min(lo, x); hi = Math.max(hi, x); }
    v.span = hi > lo ? hi - lo : Math.max(Math.abs(lo), Math.abs(hi), 0);
  }
  const velocityNote = vars.velocity_x
    ? `velocity (what Fig. 17 colours) is ${(P.velocity_definition || "the Fig. 17 velocity").replace(/^velocity:\s*/, "")}; ` +
      `velocity_x is the ${vars.velocity_x.long_name.split(":")[0]} in every mode, a hop cell too.`
    : "";
  const find = (key, fallback) => { const i = A.findIndex((a) => a.key === key); return i >= 0 ? i : fallback; };
  const st = { var: vars.velocity ? "velocity" : Object.keys(vars)[0], x: 0, y: nd > 1 ? 1 : -1,
    fixed: A.map((a) => a.order[0]), sel: null };
  st.x = find("command.F_Md", 0);
  if (nd > 1) { st.y = find("command.T_Md", st.x === 0 ? 1 : 0); if (st.y === st.x) st.y = st.x === 0 ? 1 : 0; }
  document.getElementById("subtitle").textContent =
    `${ncell} cells: ${A.map((a) => `${a.values.length} ${a.name}`).join(" x ")}` +
    (P.members ? `; ensemble of ${P.members} initial phases per cell: majority mode, member means` : "");

  const cv = el("canvas", { id: "map", width: 640, height: 520 });
  const varSel = el("select", { id: "var" });
  for (const k of Object.keys(vars)) varSel.append(el("option", { value: k, text: k }));
  varSel.value = st.var;
  const controls = el("div", { class: "controls" }, "colour ", varSel);
  const axisSel = (id, val) => {
    const s = el("select", { id });
    A.forEach((a, i) => s.append(el("option", { value: i, text: a.name })));
    s.value = val; return s;
  };
  const xSel = axisSel("xaxis", st.x), ySel = nd > 1 ? axisSel("yaxis", st.y) : null;
  controls.append(" across ", xSel);
  if (ySel) controls.append(" up ", ySel);
  const facetBox = el("span", { id: "facets" });
  controls.append(facetBox);
  const cellBox = el("section", { id: "cell" }, el("p", { class: "note", text: "Click a cell to see its metrics." }));
  const cfgLink = el("a", { download: "map-config.toml", text: "the map's base configuration (TOML)",
    href: "data:text/plain;charset=utf-8," + encodeURIComponent(P.config) });
  app.append(el("section", {}, controls, cv,
    el("p", { class: "note" }, "Axes in increasing order. Heavy outline: vibration propulsion (",
      P.vibration_modes.join(", "), "). Markers: . stationary, square crawling, triangle micro-hopping, ",
      "circle rotational hopping, star ballistic, down-triangle tumbling, diamond wheelie, ",
      "left-triangle tilted, thin diamond undetermined, x no result. Grey: no value. Download ", cfgLink, ". Link to a cell with #cell=i,j (grid order).")),
    cellBox);

  function rebuildFacets() {
    facetBox.textContent = "";
    A.forEach((a, i) => {
      if (i === st.x || i === st.y) return;
      const s = el("select", { "data-dim": a.name });
      a.order.forEach((j) => s.append(el("option", { value: j, text: a.labels[j] })));
      s.value = st.fixed[i];
      s.addEventListener("change", () => { st.fixed[i] = Number(s.value); draw(); });
      facetBox.append(` ${a.name} `, s);
    });
  }

  const G = { L: 78, R: 96, T: 24, B: 64 };
  const geom = () => {
    const nx = shape[st.x], ny = st.y >= 0 ? shape[st.y] : 1;
    const w = (cv.width - G.L - G.R) / nx, h = (cv.height - G.T - G.B) / ny;
    return { nx, ny, w, h };
  };
  const flatOf = (ix, iy) => {
    // display position -> grid index (sorted order) -> C-order cell number
    const idx = st.fixed.slice();
    idx[st.x] = A[st.x].order[ix];
    if (st.y >= 0) idx[st.y] = A[st.y].order[iy];
    return { flat: idx.reduce((s, v, i) => s + v * strides[i], 0), idx };
  };

  const ctx = cv.getContext("2d");
  function draw() {
    const V = vars[st.var], [sc, unit] = UNIT_SHOW[V.units] || [1, V.units];
    const { nx, ny, w, h } = geom();
    let lo = Infinity, hi = -Infinity;
    for (let f = 0; f < ncell; f++) { const v = V.values[f] * sc; if (Number.isFinite(v)) { lo = Math.min(lo, v); hi = Math.max(hi, v); } }
    if (!(hi > lo)) { lo = Number.isFinite(lo) ? lo - 1 : -1; hi = lo + 2; }
    const diverging = lo < 0 && hi > 0 && Math.min(-lo, hi) > 0.05 * Math.max(-lo, hi);
    ctx.fillStyle = "#fff"; ctx.fillRect(0, 0, cv.width, cv.height);
    const vib = [];
    for (let iy = 0; iy < ny; iy++) {
      vib.push([]);
      for (let ix = 0; ix < nx; ix++) {
        const { flat } = flatOf(ix, iy);
        const v = V.values[flat] * sc;
        const x0 = G.L + ix * w, y0 = cv.height - G.B - (iy + 1) * h;
        ctx.fillStyle = Number.isFinite(v) ? colormap(v, lo, hi, diverging) : "#bfbfbf";
        ctx.fillRect(x0, y0, Math.ceil(w), Math.ceil(h));
        const mode = P.mode[flat];
        vib[iy].push(P.vibration_modes.includes(mode));
        drawMarker(MODE_MARK[mode] || "x", x0 + w / 2, y0 + h / 2, Math.max(2, Math.min(w, h) * 0.18));
      }
    }
    // outline of the vibration-propulsion region along cell edges
    ctx.strokeStyle = "#000"; ctx.lineWidth = 2.5; ctx.beginPath();
    for (let iy = 0; iy < ny; iy++) for (let ix = 0; ix < nx; ix++) {
      if (!vib[iy][ix]) continue;
      const x0 = G.L + ix * w, y1 = cv.height - G.B - iy * h, y0 = y1 - h;
      if (ix === 0 || !vib[iy][ix - 1]) { ctx.moveTo(x0, y0); ctx.lineTo(x0, y1); }
      if (ix === nx - 1 || !vib[iy][ix + 1]) { ctx.moveTo(x0 + w, y0); ctx.lineTo(x0 + w, y1); }
      if (iy === 0 || !vib[iy - 1][ix]) { ctx.moveTo(x0, y1); ctx.lineTo(x0 + w, y1); }
      if (iy === ny - 1 || !vib[iy + 1][ix]) { ctx.moveTo(x0, y0); ctx.lineTo(x0 + w, y0); }
    }
    ctx.stroke();
    if (st.sel !== null) {
      const pos = displayPos(st.sel);
      if (pos) {
        ctx.strokeStyle = "#ff00ff"; ctx.lineWidth = 3;
        ctx.strokeRect(G.L + pos[0] * w + 1.5, cv.height - G.B - (pos[1] + 1) * h + 1.5, w - 3, h - 3);
      }
    }
    // axes: ticks at every cell (thinned), labels with units
    ctx.fillStyle = "#000"; ctx.font = "11px system-ui, sans-serif";
    const ax = A[st.x], every = Math.ceil(nx / 12);
    ax.order.forEach((j, ix) => {
      if (ix % every) return;
      const s = ax.labels[j], tw = ctx.measureText(s).width;
      ctx.fillText(s, G.L + (ix + 0.5) * w - tw / 2, cv.height - G.B + 14);
    });
    ctx.font = "13px system-ui, sans-serif";
    const xl = ax.units ? `${ax.label} (${ax.units})` : ax.label;
    ctx.fillText(xl, G.L + (cv.width - G.L - G.R) / 2 - ctx.measureText(xl).width / 2, cv.height - G.B + 34);
    if (st.y >= 0) {
      const ay = A[st.y], everyY = Math.ceil(ny / 16);
      ctx.font = "11px system-ui, sans-serif";
      ay.order.forEach((j, iy) => {
        if (iy % everyY) return;
        const s = ay.labels[j];
        ctx.fillText(s, G.L - 6 - ctx.measureText(s).width, cv.height - G.B - (iy + 0.5) * h + 4);
      });
      ctx.save(); ctx.translate(14, G.T + (cv.height - G.T - G.B) / 2); ctx.rotate(-Math.PI / 2);
      ctx.font = "13px system-ui, sans-serif";
      const yl = ay.units ? `${ay.label} (${ay.units})` : ay.label;
      ctx.fillText(yl, -ctx.measureText(yl).width / 2, 0); ctx.restore();
    }
    // colour bar
    const bx = cv.width - G.R + 16, bh = cv.height - G.T - G.B;
    for (let i = 0; i < bh; i++) {
      ctx.fillStyle = colormap(hi - (hi - lo) * i / bh, lo, hi, diverging);
      ctx.fillRect(bx, G.T + i, 16, 1.5);
    }
    ctx.fillStyle = "#000"; ctx.font = "11px system-ui, sans-serif";
    ctx.fillText(fmt(snapZero(hi, hi - lo), 3), bx + 20, G.T + 8);
    ctx.fillText(fmt(snapZero(lo, hi - lo), 3), bx + 20, G.T + bh);
    if (diverging) ctx.fillText("0", bx + 20, G.T + bh * hi / (hi - lo) + 4);
    ctx.save(); ctx.translate(bx + 70, G.T + bh / 2); ctx.rotate(Math.PI / 2);
    const cl = `${st.var} (${unit || "-"})`;
    ctx.fillText(cl, -ctx.measureText(cl).width / 2, 0); ctx.restore();
    INFO.range = [lo, hi];
    INFO.colorbar_labels = [fmt(snapZero(lo, hi - lo), 3), fmt(snapZero(hi, hi - lo), 3)];
  }

  function drawMarker(m, x, y, r) {
    ctx.strokeStyle = "#000"; ctx.fillStyle = "#000"; ctx.lineWidth = 1;
    ctx.beginPath();
    if (m === ".") { ctx.arc(x, y, Math.max(1.5, r * 0.35), 0, 7); ctx.fill(); return; }
    if (m === "s") ctx.rect(x - r, y - r, 2 * r, 2 * r);
    else if (m === "^") { ctx.moveTo(x, y - r); ctx.lineTo(x + r, y + r); ctx.lineTo(x - r, y + r); ctx.closePath(); }
    else if (m === "o") ctx.arc(x, y, r, 0, 7);
    else if (m === "v") { ctx.moveTo(x, y + r); ctx.lineTo(x + r, y - r); ctx.lineTo(x - r, y - r); ctx.closePath(); }
    else if (m === "<") { ctx.moveTo(x - r, y); ctx.lineTo(x + r, y - r); ctx.lineTo(x + r, y + r); ctx.closePath(); }
    else if (m === "D" || m === "d") {
      const w = m === "D" ? r : 0.6 * r;
      ctx.moveTo(x, y - r); ctx.lineTo(x + w, y); ctx.lineTo(x, y + r); ctx.lineTo(x - w, y); ctx.closePath();
    } else if (m === "*") {
      for (let k = 0; k < 3; k++) {
        const a = (k * Math.PI) / 3;
        ctx.moveTo(x - r * Math.cos(a), y - r * Math.sin(a)); ctx.lineTo(x + r * Math.cos(a), y + r * Math.sin(a));
      }
    }
    else { ctx.moveTo(x - r, y - r); ctx.lineTo(x + r, y + r); ctx.moveTo(x + r, y - r); ctx.lineTo(x - r, y + r); }
    ctx.stroke();
  }

  function indexOfFlat(flat) { return shape.map((_, i) => Math.floor(flat / strides[i]) % shape[i]); }

  function displayPos(flat) {
    const idx = indexOfFlat(flat);
    for (let i = 0; i < nd; i++) if (i !== st.x && i !== st.y && idx[i] !== st.fixed[i]) return null;
    return [A[st.x].order.indexOf(idx[st.x]), st.y >= 0 ? A[st.y].order.indexOf(idx[st.y]) : 0];
  }

  function showCell(flat) {
    st.sel = flat;
    const idx = indexOfFlat(flat);
    st.fixed = idx.slice();
    const rows = [];
    A.forEach((a, i) => rows.push([a.units ? `${a.label} (${a.units})` : a.label, a.labels[idx[i]]]));
    rows.push(["mode", P.mode[flat]], ["status", P.status[flat]]);
    if (P.message[flat]) rows.push(["message", P.message[flat]]);
    // one row per quantity: the value (an ensemble's mean) then its sd, in the payload's
    // order; the axes' own variables (F_Md, T_Md) are the axis rows above, not repeated
    const axisNames = new Set(A.flatMap((a) => [a.name, a.key.split(".").pop()]));
    const ens = P.members > 0;
    const cellValue = (v, j, sc) => fmt(snapZero(v.values[j] * sc, v.span * sc), 5);
    const quantity = (k, v) => {
      const [sc, unit] = UNIT_SHOW[v.units] || [1, v.units];
      return [unit && unit !== "-" && unit !== "1" ? `${k} (${unit})` : k, sc];
    };
    for (const [k, v] of Object.entries(vars)) {
      if (k.endsWith("_sd") || k.startsWith("fraction_") || k === "mode_probability" || axisNames.has(k)) continue;
      if (k.startsWith("hop_") && Number.isNaN(v.values[flat])) continue;
      const [label, sc] = quantity(k, v), sd = vars[`${k}_sd`];
      rows.push([label, cellValue(v, flat, sc), v.long_name, ens ? (sd ? cellValue(sd, flat, sc) : "") : null]);
    }
    const nr = P.n_rod;
    for (const [k, v] of Object.entries(rodVars)) {
      if (k.endsWith("_sd")) continue;
      const [label, sc] = quantity(k, v), sd = rodVars[`${k}_sd`];
      const vals = (w) => Array.from({ length: nr }, (_, r) => cellValue(w, flat * nr + r, sc)).join(", ");
      rows.push([label, vals(v), `${v.long_name} (rod 0, 1, ...)`, ens ? (sd ? vals(sd) : "") : null]);
    }
    for (const [k, v] of Object.entries(vars)) {
      if (k === "mode_probability" || k.startsWith("fraction_")) rows.push([k, fmt(v.values[flat], 3), v.long_name, ens ? "" : null]);
    }
    const table = el("table", { id: "cell-metrics" });
    if (ens) table.append(el("tr", {}, el("th", { text: "" }), el("th", { text: `mean of ${P.members}` }), el("th", { text: "sd" })));
    for (const [k, v, title, sd] of rows) {
      const tr = el("tr", {}, el("th", { text: k }), el("td", { class: "num", text: v }));
      if (ens) tr.append(el("td", { class: "num", text: sd === null || sd === undefined ? "" : sd }));
      tr.dataset.key = k.split(" ")[0];
      if (title) tr.title = title;
      table.append(tr);
    }
    // the map's own record of how the cell ran (config, duration, hop tail, early stop)
    // reruns it exactly; an ensemble map's cell is one member per run (the phase axis last)
    const cellIndex = idx.join(",") + (P.members ? ",0" : "");
    const source = P.source || "MAP.nc";
    cellBox.textContent = "";
    cellBox.append(el("h2", { text: `cell ${idx.join(", ")}`, style: "font-size:15px;margin:0" }), table,
      el("p", { class: "note", id: "velocity-note", text: velocityNote }),
      el("p", { class: "note", text: P.members
        ? `Run this cell again as the sweep ran it: member 0 of ${P.members} (the last index picks the initial phase, 0-${P.members - 1}):`
        : "Run this cell again as the sweep ran it (its metrics are the cell's record):" }),
      el("pre", { class: "cmd", id: "cell-command", text: `bimodal simulate --from-map ${source} --cell ${cellIndex} --out cell.nc` }));
    rebuildFacets();
    draw();
  }

  cv.addEventListener("click", (e) => {
    const rect = cv.getBoundingClientRect();
    const { nx, ny, w, h } = geom();
    const ix = Math.floor((e.clientX - rect.left - G.L) / w);
    const iy = Math.floor((cv.height - G.B - (e.clientY - rect.top)) / h);
    if (ix < 0 || iy < 0 || ix >= nx || iy >= ny) return;
    showCell(flatOf(ix, iy).flat);
  });
  varSel.addEventListener("change", () => { st.var = varSel.value; draw(); });
  const axisChange = () => {
    const x = Number(xSel.value), y = ySel ? Number(ySel.value) : -1;
    if (x === y) { xSel.value = st.x; if (ySel) ySel.value = st.y; return; }
    st.x = x; st.y = y; rebuildFacets(); draw();
  };
  xSel.addEventListener("change", axisChange);
  if (ySel) ySel.addEventListener("change", axisChange);
  rebuildFacets();
  draw();

  // --- self-check
  check("data decoded", Object.values(vars).every((v) => v.values.length === ncell) &&
    P.mode.length === ncell && Object.values(rodVars).every((v) => v.values.length === ncell * P.n_rod),
    `${ncell} cells, ${Object.keys(vars).length} variables`);
  const sortedOk = A.every((a) => {
    if (typeof a.values[0] !== "number") return true;
    const s = a.order.map((j) => a.values[j]);
    return s.every((v, i) => i === 0 || v > s[i - 1]);
  });
  check("axes in increasing order", sortedOk, A.map((a) => a.order.map((j) => a.labels[j]).join(" < ")).join("; "));
  const ink = canvasInk(cv, [255, 255, 255]);
  check("map drawn", ink > 0.2, `ink ${ink.toFixed(3)}`);
  // click the middle of the first ok cell (in display order) and read the table back
  const { nx, ny, w, h } = geom();
  let target = null;
  for (let iy = 0; iy < ny && target === null; iy++) for (let ix = 0; ix < nx; ix++) {
    const { flat } = flatOf(ix, iy);
    if (P.status[flat] === "ok") { target = { ix, iy, flat }; break; }
  }
  if (target === null) target = { ix: 0, iy: 0, flat: flatOf(0, 0).flat };
  const rect = cv.getBoundingClientRect();
  cv.dispatchEvent(new MouseEvent("click", { bubbles: true,
    clientX: rect.left + G.L + (target.ix + 0.5) * w, clientY: rect.top + cv.height - G.B - (target.iy + 0.5) * h }));
  const tbl = document.getElementById("cell-metrics");
  const modeRow = tbl && tbl.querySelector('tr[data-key="mode"] td');
  const velRow = tbl && tbl.querySelector('tr[data-key="velocity"] td');
  const wantVel = vars.velocity ? fmt(vars.velocity.values[target.flat] * 1e3, 5) : null;
  check("clicking a cell shows its metrics", st.sel === target.flat && modeRow &&
    modeRow.textContent === P.mode[target.flat] && (!vars.velocity || velRow.textContent === wantVel),
    `cell ${target.flat}: mode ${modeRow && modeRow.textContent}, velocity ${velRow && velRow.textContent}`);
  const cmd = document.getElementById("cell-command");
  check("cell command given", cmd && cmd.textContent.startsWith("bimodal simulate"), cmd && cmd.textContent);
  Object.assign(INFO, { kind: "map", cells: ncell, clicked: target.flat, clicked_mode: P.mode[target.flat],
    clicked_velocity_text: velRow ? velRow.textContent : null,
    x_ticks: A[st.x].order.map((j) => A[st.x].labels[j]), x_axis: A[st.x].name,
    y_axis: st.y >= 0 ? A[st.y].name : null });
  // leave the page as a user expects it: nothing selected unless the link names a cell
  const hsh = parseHash();
  if (hsh.cell !== undefined) {
    const idx = hsh.cell.split(",").map(Number);
    showCell(idx.reduce((s, v, i) => s + v * strides[i], 0));
  } else {
    st.sel = null; st.fixed = A.map((a) => a.order[0]); rebuildFacets(); draw();
    cellBox.textContent = "";
    cellBox.append(el("p", { class: "note", text: "Click a cell to see its metrics." }));
  }
  report(CHECKS.every((c) => c.ok) ? "pass" : "fail");
}

