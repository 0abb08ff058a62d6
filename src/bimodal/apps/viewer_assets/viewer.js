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
                 body: "#3c5aa0", weight: "#c87814", trace: "#b04ab0",
                 tipForce: "#0b8a8a", cornerForce: "#8a1c7c" };
const ROD_COLORS = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#8c564b", "#e377c2"];
const CONTACT_TEXT = ["in the air", "stick", "slip forward", "slip backward"];

// rectangles {x, y, w, h} in canvas pixels
function rectsOverlap(a, b, margin) {
  const m = margin || 0;
  return a.x < b.x + b.w + m && b.x < a.x + a.w + m && a.y < b.y + b.h + m && b.y < a.y + a.h + m;
}

function rectInside(a, W, H) {
  return a.x >= 0 && a.y >= 0 && a.x + a.w <= W && a.y + a.h <= H;
}

function boundsOf(points, pad) {
  let x0 = Infinity, y0 = Infinity, x1 = -Infinity, y1 = -Infinity;
  for (const [x, y] of points) {
    if (!Number.isFinite(x) || !Number.isFinite(y)) continue;
    x0 = Math.min(x0, x); y0 = Math.min(y0, y); x1 = Math.max(x1, x); y1 = Math.max(y1, y);
  }
  if (!(x1 >= x0)) return null;
  return { x: x0 - pad, y: y0 - pad, w: x1 - x0 + 2 * pad, h: y1 - y0 + 2 * pad };
}

function unionRect(a, b) {
  if (!a) return b; if (!b) return a;
  const x = Math.min(a.x, b.x), y = Math.min(a.y, b.y);
  return { x, y, w: Math.max(a.x + a.w, b.x + b.w) - x, h: Math.max(a.y + a.h, b.y + b.h) - y };
}

// Where the overlays go: the readout and the rod insets are placed in the canvas's corners
// and edges where the robot is not (a placement still valid in the last frame is kept, so
// they do not jump about); what finds no room is hidden and says so.
function placeOverlays(W, H, avoid, fixed, readoutSize, nInsets, prev) {
  const pad = 8, gap = 6, margin = 6;
  const free = (r, taken) => rectInside(r, W, H) && !(avoid && rectsOverlap(r, avoid, margin)) &&
    !taken.some((q) => rectsOverlap(r, q, 2));
  const taken = fixed.slice();
  const [rw, rh] = readoutSize;
  const corners = {
    tl: { x: pad, y: pad, w: rw, h: rh }, tr: { x: W - pad - rw, y: pad, w: rw, h: rh },
    br: { x: W - pad - rw, y: H - pad - rh, w: rw, h: rh },
    bl: { x: pad, y: H - pad - rh - 34, w: rw, h: rh } };
  const order = [prev.readout, "tl", "tr", "bl", "br"].filter(Boolean);
  let readout = null, readoutAt = null;
  for (const c of order) if (free(corners[c], taken)) { readout = corners[c]; readoutAt = c; break; }
  if (readout) taken.push(readout);
  const arrangements = (s) => {
    const col = (x, y0, dy) => Array.from({ length: nInsets }, (_, i) => ({ x, y: y0 + dy * i * (s + gap), w: s, h: s }));
    const row = (x0, y, dx) => Array.from({ length: nInsets }, (_, i) => ({ x: x0 + dx * i * (s + gap), y, w: s, h: s }));
    return {
      "right column": col(W - pad - s, pad, 1), "left column": col(pad, pad, 1),
      "right column, bottom up": col(W - pad - s, H - pad - s, -1),
      "left column, below the readout": col(pad, readout ? readout.y + readout.h + gap : pad, 1),
      "top row": row(W - pad - s, pad, -1), "bottom row": row(W - pad - s, H - pad - s, -1) };
  };
  const sizes = [120, 96, 72];
  const tries = [];
  if (prev.insets) tries.push(prev.insets);
  for (const s of sizes) for (const name of Object.keys(arrangements(s))) tries.push([name, s]);
  let insets = [], insetsAt = null;
  for (const [name, s] of tries) {
    const rects = arrangements(s)[name];
    if (rects.every((r) => free(r, taken))) { insets = rects; insetsAt = [name, s]; break; }
  }
  return { readout, readoutAt, insets, insetsAt, insetsHidden: nInsets > 0 && !insetsAt };
}

function main() {
  try {
    if (P.kind === "run") runPage(); else mapPage();
  } catch (e) {
    report("error", { error: `${e.name}: ${e.message} ${e.stack || ""}` });
  }
}
