// bimodal viewer: plays a run or explores a sweep map, from the data embedded in the page.
// No network, no libraries: canvas 2D only. A self-check runs on load and reports through
// the pre#selfcheck element (data-status pass or fail; read by the tests in headless Chromium).
"use strict";

const P = JSON.parse(document.getElementById("payload").textContent);
const app = document.getElementById("app");
const CHECKS = [];
const INFO = {};

function report(status, extra) {
  const el = document.getElementById("selfcheck");
  const passed = CHECKS.filter((c) => c.ok).length;
  el.textContent = JSON.stringify({ status, checks: CHECKS, info: INFO, ...(extra || {}) });
  el.dataset.status = status;
  let badge = document.getElementById("selfcheck-badge");
  if (!badge) {
    badge = document.createElement("div");
    badge.id = "selfcheck-badge";
    document.body.insertBefore(badge, el);
  }
  badge.textContent = status === "error" ? "self-check: page error: " + (extra || {}).error
    : `self-check: ${status} (${passed} of ${CHECKS.length} checks)`;
  badge.className = status === "pass" ? "" : "fail";
}

window.addEventListener("error", (e) => report("error", { error: String(e.message) }));

function check(name, ok, detail) {
  CHECKS.push({ name, ok: Boolean(ok), detail: detail === undefined ? "" : String(detail) });
}

function f32(b64) {
  const bin = atob(b64);
  const bytes = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; i++) bytes[i] = bin.charCodeAt(i);
  return new Float32Array(bytes.buffer);
}

function el(tag, attrs, ...children) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs || {})) {
    if (k === "text") e.textContent = v; else e.setAttribute(k, v);
  }
  for (const c of children) e.append(c);
  return e;
}

function fmt(v, digits) {
  if (v === null || v === undefined || Number.isNaN(v)) return "n/a";
  if (typeof v !== "number") return String(v);
  return Number(v.toPrecision(digits || 4)).toString();
}

function canvasInk(cv, bg) {
  // fraction of pixels that differ from the background colour: "something was drawn"
  const d = cv.getContext("2d").getImageData(0, 0, cv.width, cv.height).data;
  let n = 0;
  for (let i = 0; i < d.length; i += 4) {
    if (Math.abs(d[i] - bg[0]) + Math.abs(d[i + 1] - bg[1]) + Math.abs(d[i + 2] - bg[2]) > 30) n++;
  }
  return n / (cv.width * cv.height);
}

function niceStep(span, n) {
  const raw = span / Math.max(n, 1);
  const p = Math.pow(10, Math.floor(Math.log10(raw)));
  for (const m of [1, 2, 5, 10]) if (m * p >= raw) return m * p;
  return 10 * p;
}

function parseHash() {
  const out = {};
  for (const part of location.hash.replace(/^#/, "").split("&")) {
    const [k, v] = part.split("=");
    if (k) out[k] = v === undefined ? "" : decodeURIComponent(v);
  }
  return out;
}

const COLORS = { stick: "#28aa28", slip: "#f08c1e", air: "#999", corner: "#dc2828",
                 body: "#3c5aa0", weight: "#c87814", trace: "#b04ab0" };
const ROD_COLORS = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#8c564b", "#e377c2"];
const CONTACT_TEXT = ["in the air", "stick", "slip forward", "slip backward"];

// --------------------------------------------------------------------------------------
// run page
// --------------------------------------------------------------------------------------

function runPage() {
  const S = {};
  for (const [k, v] of Object.entries(P.series)) S[k] = f32(v);
  const rods = P.rods.map((r) => Object.fromEntries(Object.entries(r).map(([k, v]) => [k, f32(v)])));
  const t = S.t, n = t.length, nr = rods.length;
  const g = P.geom, met = P.metrics || {};
  const win = met.window || null;
  const state = { k: 0, playing: false, speed: 1, zoom: 6, last: null };
  const c = P.conditions;
  document.getElementById("subtitle").textContent =
    `${P.source}, mode ${met.mode}, F_Md = ${fmt(c.F_Md)} N, T_Md = ${fmt(c.T_Md * 1e3)} mN m, ` +
    `g = ${fmt(c.gravity)} G, ${fmt(t[n - 1])} s` + (P.stride > 1 ? ` (1 in ${P.stride} samples shown)` : "");

  // --- layout
  const scene = el("canvas", { id: "scene", width: 640, height: 400 });
  const play = el("button", { id: "play", text: "play" });
  const speed = el("select", { id: "speed", title: "simulated seconds per second" });
  for (const s of [0.05, 0.1, 0.25, 0.5, 1, 2, 5, 10]) {
    speed.append(el("option", { value: s, text: `${s}x` }));
  }
  speed.value = "1";
  const zoom = el("select", { id: "zoom", title: "magnification of the rod insets" });
  for (const z of [1, 3, 6, 10, 20]) zoom.append(el("option", { value: z, text: `rods x${z}` }));
  zoom.value = "6";
  const slider = el("input", { id: "slider", type: "range", min: 0, max: n - 1, value: 0, step: 1 });
  const readout = el("span", { id: "readout" });
  const legend = el("div", { class: "legend" });
  for (const [name, col] of [["stick", COLORS.stick], ["slip", COLORS.slip],
    ["in the air (no dot)", "#fff"], ["edge contact", COLORS.corner], ["CoM trace", COLORS.trace],
    ["eccentric weight", COLORS.weight]]) {
    const i = el("i"); i.style.background = col; i.style.border = "1px solid #888";
    legend.append(el("span", {}, i, name));
  }
  const mtable = el("table", { id: "metrics" });
  const rows = [["mode", met.mode], ["velocity_x", `${fmt(met.velocity_x * 1e3)} mm/s`],
    ["max tip height", `${fmt(met.max_tip_height * 1e3)} mm`],
    ["contact fraction", (met.contact_fraction || []).map((v) => fmt(v, 3)).join(", ")],
    ["stick-slip", (met.stick_slip_hz || []).map((v) => fmt(v, 3)).join(", ") + " Hz"],
    ["steady window", win ? `${fmt(win[0])} - ${fmt(win[1])} s (shaded)` : "n/a"]];
  if (met.hop) {
    rows.push(["hop", `lift-off ${fmt(met.hop.time)} s, ${fmt(met.hop.velocity * 1e3)} mm/s at ` +
      `${fmt(met.hop.angle_deg)} deg`]);
  }
  if (met.error) rows.push(["analysis", met.error]);
  if (P.message) rows.push(["message", P.message]);
  for (const [k, v] of rows) mtable.append(el("tr", {}, el("th", { text: k }), el("td", { class: "num", text: v })));
  const cfgLink = el("a", { download: "run-config.toml", text: "configuration (TOML)",
    href: "data:text/plain;charset=utf-8," + encodeURIComponent(P.config) });
  const left = el("section", {}, scene,
    el("div", { class: "controls" }, play, speed, zoom, slider), readout, legend, mtable,
    el("p", { class: "note" }, "Keys: space plays/pauses, arrows step one sample (shift: 10). ",
      "Click or drag in a panel to jump there. Link to a time with #t=SECONDS. ", cfgLink));
  const panelBox = el("section", { id: "panels" });
  app.append(left, panelBox);

  // --- scene
  const ctx = scene.getContext("2d");
  const W = scene.width, H = scene.height;
  const SCALE = 0.42 * H / g.size;                    // px per m: the body fills ~40 % of the height
  const GROUND = H * 0.80;

  function tracePoints(k) {
    const step = Math.max(1, Math.floor(k / 1500));
    const pts = [];
    for (let j = 0; j <= k; j += step) pts.push(j);
    if (pts[pts.length - 1] !== k) pts.push(k);
    return pts;
  }

  function drawScene(k) {
    const cx = S.x[k];
    const lift = Math.max(0, S.y[k] * SCALE - H * 0.42);  // follow a hop upwards
    const gy = GROUND + lift;
    const X = (px) => W / 2 + (px - cx) * SCALE;
    const Y = (py) => gy - py * SCALE;
    ctx.fillStyle = "#fafafa"; ctx.fillRect(0, 0, W, H);
    if (gy < H) {
      ctx.fillStyle = "#e4e0d8"; ctx.fillRect(0, gy, W, H - gy);
      ctx.strokeStyle = "#787878"; ctx.lineWidth = 2;
      ctx.beginPath(); ctx.moveTo(0, gy); ctx.lineTo(W, gy); ctx.stroke();
    }
    // body
    const th = S.theta[k], co = Math.cos(th), si = Math.sin(th);
    const world = (ox, oy) => [S.x[k] + ox * co - oy * si, S.y[k] + ox * si + oy * co];
    const corners = g.corners.map(([ox, oy]) => world(ox, oy));
    ctx.beginPath();
    corners.forEach(([px, py], i) => (i ? ctx.lineTo(X(px), Y(py)) : ctx.moveTo(X(px), Y(py))));
    ctx.closePath();
    ctx.fillStyle = "#e1e8f2"; ctx.fill();
    ctx.strokeStyle = COLORS.body; ctx.lineWidth = 2; ctx.lineJoin = "round"; ctx.stroke();
    // CoM trace, over the body (it runs inside it while crawling)
    ctx.strokeStyle = COLORS.trace; ctx.lineWidth = 1.5; ctx.beginPath();
    tracePoints(k).forEach((j, i) => (i ? ctx.lineTo(X(S.x[j]), Y(S.y[j])) : ctx.moveTo(X(S.x[j]), Y(S.y[j]))));
    ctx.stroke();
    for (const [px, py] of corners) {
      if (py <= 0) { ctx.fillStyle = COLORS.corner; ctx.beginPath(); ctx.arc(X(px), Y(0), 6, 0, 7); ctx.fill(); }
    }
    // eccentric weight
    const [axw, ayw] = world(g.axis[0], g.axis[1]);
    const ang = S.theta_M[k] + th, arm = 0.2 * g.size;
    const wx = axw + arm * Math.cos(ang), wy = ayw + arm * Math.sin(ang);
    ctx.strokeStyle = COLORS.weight; ctx.lineWidth = 3;
    ctx.beginPath(); ctx.moveTo(X(axw), Y(ayw)); ctx.lineTo(X(wx), Y(wy)); ctx.stroke();
    ctx.fillStyle = COLORS.weight; ctx.beginPath(); ctx.arc(X(wx), Y(wy), 7, 0, 7); ctx.fill();
    ctx.fillStyle = "#000"; ctx.beginPath(); ctx.arc(X(S.x[k]), Y(S.y[k]), 3, 0, 7); ctx.fill();
    // rods
    rods.forEach((r) => {
      ctx.strokeStyle = "#1e1e1e"; ctx.lineWidth = 2; ctx.beginPath();
      ctx.moveTo(X(r.root_x[k]), Y(r.root_y[k])); ctx.lineTo(X(r.knee_x[k]), Y(r.knee_y[k]));
      ctx.lineTo(X(r.tip_x[k]), Y(r.tip_y[k])); ctx.stroke();
      const m = r.contact[k];
      if (m > 0) {
        ctx.fillStyle = m === 1 ? COLORS.stick : COLORS.slip;
        ctx.beginPath(); ctx.arc(X(r.tip_x[k]), Y(r.tip_y[k]), 4, 0, 7); ctx.fill();
      }
    });
    drawInsets(k, th);
    drawScaleBar();
    // readout
    ctx.fillStyle = "#000"; ctx.font = "bold 15px system-ui, sans-serif";
    ctx.fillText(`t = ${t[k].toFixed(3)} s`, 12, 22);
    ctx.font = "13px system-ui, sans-serif";
    ctx.fillText(`x = ${(S.x[k] * 1e3).toFixed(2)} mm   vx = ${(S.vx[k] * 1e3).toFixed(2)} mm/s`, 12, 42);
    ctx.fillText(`height y = ${(S.y[k] * 1e3).toFixed(2)} mm   theta = ${(S.theta[k] * 180 / Math.PI).toFixed(2)} deg`, 12, 60);
  }

  function drawInsets(k, th) {
    const z = state.zoom, size = 150, pad = 8;
    rods.forEach((r, i) => {
      if (i > 3) return;
      const x0 = W - (size + pad) * (Math.min(nr, 4) - i), y0 = pad;
      const mx = 0.5 * (r.root_x[k] + r.tip_x[k]), my = 0.5 * (r.root_y[k] + r.tip_y[k]);
      const sc = SCALE * z * 0.5;
      const IX = (px) => x0 + size / 2 + (px - mx) * sc, IY = (py) => y0 + size / 2 - (py - my) * sc;
      ctx.save();
      ctx.fillStyle = "#fff"; ctx.fillRect(x0, y0, size, size);
      ctx.beginPath(); ctx.rect(x0, y0, size, size); ctx.clip();
      ctx.strokeStyle = "#787878"; ctx.lineWidth = 1;
      ctx.beginPath(); ctx.moveTo(x0, IY(0)); ctx.lineTo(x0 + size, IY(0)); ctx.stroke();
      // natural (unloaded) shape, dashed, for comparison
      const ps = g.phi0 + th;
      ctx.setLineDash([4, 3]); ctx.strokeStyle = "#aaa"; ctx.beginPath();
      ctx.moveTo(IX(r.root_x[k]), IY(r.root_y[k]));
      ctx.lineTo(IX(r.root_x[k] - g.h0 * Math.cos(ps)), IY(r.root_y[k] - g.h0 * Math.sin(ps)));
      ctx.stroke(); ctx.setLineDash([]);
      ctx.strokeStyle = ROD_COLORS[i % ROD_COLORS.length]; ctx.lineWidth = 2.5; ctx.beginPath();
      ctx.moveTo(IX(r.root_x[k]), IY(r.root_y[k])); ctx.lineTo(IX(r.knee_x[k]), IY(r.knee_y[k]));
      ctx.lineTo(IX(r.tip_x[k]), IY(r.tip_y[k])); ctx.stroke();
      const m = r.contact[k];
      if (m > 0) {
        ctx.fillStyle = m === 1 ? COLORS.stick : COLORS.slip;
        ctx.beginPath(); ctx.arc(IX(r.tip_x[k]), IY(r.tip_y[k]), 5, 0, 7); ctx.fill();
      }
      ctx.restore();
      ctx.strokeStyle = "#333"; ctx.lineWidth = 1; ctx.strokeRect(x0 + 0.5, y0 + 0.5, size - 1, size - 1);
      ctx.fillStyle = "#000"; ctx.font = "12px system-ui, sans-serif";
      ctx.fillText(`rod ${i} x${z}: ${CONTACT_TEXT[m] || "?"}`, x0 + 4, y0 + size - 6);
      ctx.fillText(`tip ${(r.tip_y[k] * 1e3).toFixed(3)} mm up`, x0 + 4, y0 + 14);
    });
  }

  function drawScaleBar() {
    const len = niceStep(120 / SCALE, 1);        // a round length of about 120 px
    const x0 = 16, y0 = H - 18, px = len * SCALE;
    ctx.strokeStyle = "#000"; ctx.lineWidth = 2; ctx.beginPath();
    ctx.moveTo(x0, y0 - 5); ctx.lineTo(x0, y0); ctx.lineTo(x0 + px, y0); ctx.lineTo(x0 + px, y0 - 5);
    ctx.stroke();
    ctx.fillStyle = "#000"; ctx.font = "12px system-ui, sans-serif";
    const label = len >= 0.01 ? `${fmt(len * 100)} cm` : `${fmt(len * 1000)} mm`;
    ctx.fillText(label, x0 + px + 6, y0 + 4);
    INFO.scale_bar_m = len;
  }

  // --- panels
  const PANELS = [
    { name: "x", label: "CoM x (mm)", lines: [[S.x, 1e3, "#333", "x"]] },
    { name: "y", label: "CoM height y (mm)", lines: [[S.y, 1e3, "#333", "y"]] },
    { name: "theta", label: "attitude theta (deg)", lines: [[S.theta, 180 / Math.PI, "#333", "theta"]] },
    { name: "tip_y", label: "tip heights (mm)", lines: rods.map((r, i) => [r.tip_y, 1e3, ROD_COLORS[i % 6], `rod ${i}`]) },
    { name: "N", label: "normal forces (N)", lines: rods.map((r, i) => [r.N, 1, ROD_COLORS[i % 6], `rod ${i}`])
      .concat(S.F_gy && S.F_gy.some((v) => v !== 0) ? [[S.F_gy, 1, "#888", "corners"]] : []) },
    { name: "omega_M", label: "motor speed (Hz)", lines: [[S.omega_M, 1 / (2 * Math.PI), "#333", "motor"]] },
  ];
  const PW = 520, PH = 108, L = 56, R = 8, T = 16, B = 20;
  const tx = (tt) => L + (tt - t[0]) / (t[n - 1] - t[0] || 1) * (PW - L - R);
  for (const p of PANELS) {
    const cv = el("canvas", { width: PW, height: PH, "data-panel": p.name });
    panelBox.append(cv);
    p.cv = cv;
    p.bg = document.createElement("canvas"); p.bg.width = PW; p.bg.height = PH;
    let lo = Infinity, hi = -Infinity;
    for (const [arr, s] of p.lines) for (let j = 0; j < n; j++) {
      const v = arr[j] * s;
      if (Number.isFinite(v)) { if (v < lo) lo = v; if (v > hi) hi = v; }
    }
    if (!(hi > lo)) { lo = (Number.isFinite(lo) ? lo : 0) - 1; hi = lo + 2; }
    const padv = 0.06 * (hi - lo); lo -= padv; hi += padv;
    const vy = (v) => T + (hi - v) / (hi - lo) * (PH - T - B);
    const c2 = p.bg.getContext("2d");
    c2.fillStyle = "#fff"; c2.fillRect(0, 0, PW, PH);
    if (win) { c2.fillStyle = "#eef3e6"; c2.fillRect(tx(win[0]), T, tx(win[1]) - tx(win[0]), PH - T - B); }
    c2.strokeStyle = "#ccc"; c2.strokeRect(L, T, PW - L - R, PH - T - B);
    c2.fillStyle = "#333"; c2.font = "11px system-ui, sans-serif";
    const ys = niceStep(hi - lo, 3);
    for (let v = Math.ceil(lo / ys) * ys; v <= hi; v += ys) {
      c2.fillText(fmt(Math.abs(v) < ys * 1e-6 ? 0 : v, 3), 2, vy(v) + 4);
      c2.strokeStyle = "#eee"; c2.beginPath(); c2.moveTo(L, vy(v)); c2.lineTo(PW - R, vy(v)); c2.stroke();
    }
    const ts = niceStep(t[n - 1] - t[0], 8);
    for (let v = Math.ceil(t[0] / ts) * ts; v <= t[n - 1] + 1e-9; v += ts) {
      c2.fillText(fmt(v, 3), tx(v) - 6, PH - 6);
    }
    c2.font = "bold 12px system-ui, sans-serif"; c2.fillText(p.label, L + 4, 12);
    c2.font = "11px system-ui, sans-serif";
    let lx = PW - R - 4;
    for (const [arr, s, col, name] of p.lines.slice().reverse()) {
      if (p.lines.length > 1) { c2.fillStyle = col; lx -= c2.measureText(name).width + 10; c2.fillText(name, lx, 12); }
      c2.strokeStyle = col; c2.lineWidth = 1; c2.beginPath();
      let pen = false;
      const step = Math.max(1, Math.floor(n / (4 * PW)));
      for (let j = 0; j < n; j += step) {
        const v = arr[j] * s;
        if (!Number.isFinite(v)) { pen = false; continue; }
        if (pen) c2.lineTo(tx(t[j]), vy(v)); else { c2.moveTo(tx(t[j]), vy(v)); pen = true; }
      }
      c2.stroke();
    }
    p.cursorX = null;
    const seekFromEvent = (e) => {
      const rect = cv.getBoundingClientRect();
      const tt = t[0] + (e.clientX - rect.left - L) / (PW - L - R) * (t[n - 1] - t[0]);
      seek(indexAt(tt));
    };
    cv.addEventListener("mousedown", (e) => { seekFromEvent(e); cv.onmousemove = seekFromEvent; });
    window.addEventListener("mouseup", () => { cv.onmousemove = null; });
  }
  panelBox.append(el("p", { class: "note", text: "time (s); the steady analysis window is shaded green" }));

  function drawPanels(k) {
    for (const p of PANELS) {
      const c2 = p.cv.getContext("2d");
      c2.drawImage(p.bg, 0, 0);
      const x = tx(t[k]);
      c2.strokeStyle = "#d00"; c2.lineWidth = 1.5;
      c2.beginPath(); c2.moveTo(x, T); c2.lineTo(x, PH - B); c2.stroke();
      p.cursorX = x;
    }
  }

  function indexAt(tt) {
    let lo = 0, hi = n - 1;
    if (tt <= t[0]) return 0;
    if (tt >= t[n - 1]) return n - 1;
    while (hi - lo > 1) { const mid = (lo + hi) >> 1; if (t[mid] <= tt) lo = mid; else hi = mid; }
    return tt - t[lo] < t[hi] - tt ? lo : hi;
  }

  function seek(k) {
    state.k = Math.max(0, Math.min(n - 1, k | 0));
    slider.value = state.k;
    drawScene(state.k);
    drawPanels(state.k);
    readout.textContent = `sample ${state.k + 1} of ${n}, t = ${t[state.k].toFixed(4)} s`;
  }

  // advance by a wall-clock interval at the chosen speed (the player and the self-check
  // share this, so the check exercises the code the button runs)
  function advance(wallSeconds) {
    const target = t[state.k] + wallSeconds * state.speed;
    if (target >= t[n - 1]) { seek(n - 1); setPlaying(false); return; }
    seek(indexAt(target));
  }

  function frame(now) {
    if (!state.playing) return;
    if (state.last !== null) advance(Math.min(0.1, (now - state.last) / 1000));
    state.last = now;
    if (state.playing) requestAnimationFrame(frame);
  }

  function setPlaying(on) {
    state.playing = on;
    play.textContent = on ? "pause" : "play";
    if (on) {
      if (state.k >= n - 1) seek(0);
      state.last = null; requestAnimationFrame(frame);
    }
  }

  play.addEventListener("click", () => setPlaying(!state.playing));
  speed.addEventListener("change", () => { state.speed = Number(speed.value); });
  zoom.addEventListener("change", () => { state.zoom = Number(zoom.value); seek(state.k); });
  slider.addEventListener("input", () => seek(Number(slider.value)));
  document.addEventListener("keydown", (e) => {
    if (e.target.tagName === "SELECT") return;
    if (e.key === " ") { e.preventDefault(); setPlaying(!state.playing); }
    if (e.key === "ArrowRight") seek(state.k + (e.shiftKey ? 10 : 1));
    if (e.key === "ArrowLeft") seek(state.k - (e.shiftKey ? 10 : 1));
  });

  // --- self-check
  seek(0);
  check("data decoded", n === P.n && rods.length > 0 &&
    rods.every((r) => r.tip_y.length === n) && Object.values(S).every((a) => a.length === n),
    `${n} samples, ${nr} rods`);
  let mono = true;
  for (let j = 1; j < n; j++) if (!(t[j] > t[j - 1])) { mono = false; break; }
  check("time increases", mono, `${t[0]} to ${t[n - 1]} s`);
  const inkScene = canvasInk(scene, [250, 250, 250]);
  check("scene drawn", inkScene > 0.05, `ink ${inkScene.toFixed(3)}`);
  const inks = PANELS.map((p) => canvasInk(p.cv, [255, 255, 255]));
  check("six panels drawn", PANELS.length === 6 && inks.every((v) => v > 0.01),
    inks.map((v) => v.toFixed(3)).join(","));
  const kmid = Math.floor(n / 2);
  slider.value = kmid; slider.dispatchEvent(new Event("input"));
  check("slider moves the frame", state.k === kmid && readout.textContent.includes(t[kmid].toFixed(4)),
    readout.textContent);
  const want = tx(t[kmid]);
  check("cursor follows the slider", PANELS.every((p) => Math.abs(p.cursorX - want) < 0.5),
    `cursor at ${want.toFixed(1)} px`);
  const p0 = PANELS[0], rect = p0.cv.getBoundingClientRect();
  const kq = Math.floor(n / 4), xq = tx(t[kq]);
  p0.cv.dispatchEvent(new MouseEvent("mousedown", { clientX: rect.left + xq, clientY: rect.top + 50, bubbles: true }));
  window.dispatchEvent(new MouseEvent("mouseup"));
  check("clicking a panel seeks", Math.abs(state.k - kq) <= Math.max(2, n / PW), `k = ${state.k}, want ${kq}`);
  seek(0);
  state.speed = 2; speed.value = "2";
  const t0 = t[state.k];
  advance(0.25);
  const dtSim = t[state.k] - t0, dtOut = n > 1 ? t[1] - t[0] : 0;
  check("play advances at the chosen speed", Math.abs(dtSim - 0.5) <= dtOut + 1e-6 || state.k === n - 1,
    `0.25 s at 2x moved ${dtSim.toFixed(4)} s`);
  state.speed = 1; speed.value = "1";
  check("scale bar", INFO.scale_bar_m > 0 && INFO.scale_bar_m * SCALE > 40 && INFO.scale_bar_m * SCALE < 300,
    `${INFO.scale_bar_m} m = ${(INFO.scale_bar_m * SCALE).toFixed(0)} px`);
  Object.assign(INFO, { kind: "run", n, rods: nr, t_end: t[n - 1], x_end: S.x[n - 1],
    mode: met.mode, velocity_text: rows[1][1], panels: PANELS.map((p) => p.name) });
  const h = parseHash();
  seek(h.t !== undefined ? indexAt(Number(h.t)) : 0);
  report(CHECKS.every((c) => c.ok) ? "pass" : "fail");
}

// --------------------------------------------------------------------------------------
// map page
// --------------------------------------------------------------------------------------

const UNIT_SHOW = { "m/s": [1e3, "mm/s"], m: [1e3, "mm"] };
const MODE_MARK = { stationary: ".", crawling: "s", "micro-hopping": "^", "rotational-hopping": "o", none: "x" };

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
      "circle rotational hopping, x no result. Grey: no value. Download ", cfgLink, ". Link to a cell with #cell=i,j (grid order).")),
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
    ctx.fillText(fmt(hi, 3), bx + 20, G.T + 8); ctx.fillText(fmt(lo, 3), bx + 20, G.T + bh);
    if (diverging) ctx.fillText("0", bx + 20, G.T + bh * hi / (hi - lo) + 4);
    ctx.save(); ctx.translate(bx + 70, G.T + bh / 2); ctx.rotate(Math.PI / 2);
    const cl = `${st.var} (${unit || "-"})`;
    ctx.fillText(cl, -ctx.measureText(cl).width / 2, 0); ctx.restore();
    INFO.range = [lo, hi];
  }

  function drawMarker(m, x, y, r) {
    ctx.strokeStyle = "#000"; ctx.fillStyle = "#000"; ctx.lineWidth = 1;
    ctx.beginPath();
    if (m === ".") { ctx.arc(x, y, Math.max(1.5, r * 0.35), 0, 7); ctx.fill(); return; }
    if (m === "s") ctx.rect(x - r, y - r, 2 * r, 2 * r);
    else if (m === "^") { ctx.moveTo(x, y - r); ctx.lineTo(x + r, y + r); ctx.lineTo(x - r, y + r); ctx.closePath(); }
    else if (m === "o") ctx.arc(x, y, r, 0, 7);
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
    for (const [k, v] of Object.entries(vars)) {
      const [sc, unit] = UNIT_SHOW[v.units] || [1, v.units];
      const val = v.values[flat];
      if (k.startsWith("hop_") && Number.isNaN(val)) continue;
      rows.push([unit && unit !== "-" ? `${k} (${unit})` : k, fmt(val * sc, 5), v.long_name]);
    }
    const nr = P.n_rod;
    for (const [k, v] of Object.entries(rodVars)) {
      const [sc, unit] = UNIT_SHOW[v.units] || [1, v.units];
      const vals = [];
      for (let r = 0; r < nr; r++) vals.push(fmt(v.values[flat * nr + r] * sc, 4));
      rows.push([unit && unit !== "-" ? `${k} (${unit})` : k, vals.join(", "), `${v.long_name} (rod 0, 1, ...)`]);
    }
    const table = el("table", { id: "cell-metrics" });
    for (const [k, v, title] of rows) {
      const tr = el("tr", {}, el("th", { text: k }), el("td", { class: "num", text: v }));
      tr.dataset.key = k.split(" ")[0];
      if (title) tr.title = title;
      table.append(tr);
    }
    const args = [];
    A.forEach((a, i) => {
      const v = a.raw[idx[i]];
      if (a.key === "command.F_Md") args.push(`--force ${v}`);
      else if (a.key === "command.T_Md") args.push(`--torque ${v}`);
      else if (a.key === "environment.gravity") args.push(`--gravity ${v}`);
      else args.push(`--set ${a.key}=${typeof v === "string" ? JSON.stringify(v) : v}`);
    });
    if (P.members) args.push(`--phases ${P.members}`);
    if (vars.duration && Number.isFinite(vars.duration.values[flat])) {
      args.push(`--duration ${fmt(vars.duration.values[flat], 6)}`);
    }
    cellBox.textContent = "";
    cellBox.append(el("h2", { text: `cell ${idx.join(", ")}`, style: "font-size:15px;margin:0" }), table,
      el("p", { class: "note", text: "Run this cell alone (with the map's configuration saved as map-config.toml):" }),
      el("pre", { class: "cmd", id: "cell-command", text: `bimodal simulate --config map-config.toml ${args.join(" ")} --out cell.nc` }));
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

try {
  if (P.kind === "run") runPage(); else mapPage();
} catch (e) {
  report("error", { error: `${e.name}: ${e.message} ${e.stack || ""}` });
}
