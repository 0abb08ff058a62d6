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
  const state = { k: 0, playing: false, speed: 1, zoom: 6, last: null,
    follow: true, camZoom: 1, cx: 0, cy: 0, tipForces: true, cornerForce: true, insets: true,
    placed: { readout: null, insets: null } };
  const c = P.conditions;
  document.getElementById("subtitle").textContent =
    `${P.source}, mode ${met.mode}, F_Md = ${fmt(c.F_Md)} N, T_Md = ${fmt(c.T_Md * 1e3)} mN m, ` +
    `g = ${fmt(c.gravity)} G, ${fmt(t[n - 1])} s` + (P.stride > 1 ? ` (1 in ${P.stride} samples shown)` : "");

  // --- layout
  const scene = el("canvas", { id: "scene", width: 640, height: 420,
    title: "wheel: zoom; drag: pan (turns following off)" });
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
  const toggle = (id, label, on, title) => {
    const box = el("input", { id, type: "checkbox" }); box.checked = on;
    return [box, el("label", { title }, box, label)];
  };
  const [followBox, followLabel] = toggle("follow", " camera follows", true, "key f");
  const [tipBox, tipLabel] = toggle("tip-forces", " tip forces", true, "ground force on each rod tip (N, F_f)");
  const [cornerBox, cornerLabel] = toggle("corner-force", " corner force", true, "sum of the ground forces on the body's corners (F_gx, F_gy)");
  const [insetBox, insetLabel] = toggle("insets", " rod insets", true, "magnified rods");
  const resetBtn = el("button", { id: "reset-view", text: "reset view", title: "zoom 1, camera following (key r)" });
  const pngBtn = el("button", { id: "png", text: "PNG of this frame" });
  const readout = el("span", { id: "readout" });
  const legend = el("div", { class: "legend" });
  for (const [name, col] of [["stick", COLORS.stick], ["slip", COLORS.slip],
    ["in the air (no dot)", "#fff"], ["edge contact", COLORS.corner], ["CoM trace", COLORS.trace],
    ["eccentric weight", COLORS.weight], ["tip force", COLORS.tipForce], ["corner force", COLORS.cornerForce]]) {
    const i = el("i"); i.style.background = col; i.style.border = "1px solid #888";
    legend.append(el("span", {}, i, name));
  }
  const forceNote = el("span", { id: "force-scale", class: "note" });
  const mtable = el("table", { id: "metrics" });
  const rows = [["mode", met.mode], ["velocity_x", `${fmt(met.velocity_x * 1e3)} mm/s`],
    ["max tip height", `${fmt(met.max_tip_height * 1e3)} mm`],
    ["contact fraction", (met.contact_fraction || []).map((v) => fmt(v, 3)).join(", ")],
    ["stick-slip", (met.stick_slip_hz || []).map((v) => fmt(v, 3)).join(", ") + " Hz"],
    ["steady window", win ? `${fmt(win[0])} - ${fmt(win[1])} s (shaded)` : "n/a"]];
  if (met.hop) {
    rows.push(["hop", `lift-off ${fmt(met.hop.time)} s, ${fmt(met.hop.velocity * 1e3)} mm/s at ` +
      `${fmt(met.hop.angle_deg)} deg` + (met.hop.landing_time !== null && met.hop.landing_time !== undefined
      ? `, landing ${fmt(met.hop.landing_time)} s` : ", not landed within the run")]);
  }
  if (met.error) rows.push(["analysis", met.error]);
  if (P.message) rows.push(["message", P.message]);
  for (const [k, v] of rows) mtable.append(el("tr", {}, el("th", { text: k }), el("td", { class: "num", text: v })));
  const cfgLink = el("a", { download: "run-config.toml", text: "configuration (TOML)",
    href: "data:text/plain;charset=utf-8," + encodeURIComponent(P.config) });
  const left = el("section", { id: "run-left" }, scene,
    el("div", { class: "controls" }, play, speed, zoom, slider),
    el("div", { class: "controls" }, followLabel, resetBtn, tipLabel, cornerLabel, insetLabel, pngBtn),
    readout, legend, forceNote, mtable,
    el("p", { class: "note" }, "Keys: space plays/pauses, arrows step one sample (shift: 10), f follows, ",
      "r resets the view. In the scene: the wheel zooms, a drag pans. Click or drag in a panel to jump there. ",
      "Link to a time with #t=SECONDS. ", cfgLink));
  const panelBox = el("section", { id: "panels" });
  app.append(left, panelBox);

  // --- scene
  const ctx = scene.getContext("2d");
  const W = scene.width, H = scene.height;
  const SCALE = 0.30 * H / g.size;                    // px per m at zoom 1: the body ~30 % of the height
  const GROUND = 0.80;                                 // the ground's screen height (fraction) while low
  const SCALE_BAR = { x: 8, y: H - 32, w: 200, h: 28 };

  // force arrows: one px scale for the run, 45 px for the 90th percentile of the forces
  const forceMags = [];
  for (let j = 0; j < n; j++) {
    for (const r of rods) { const m = Math.hypot(r.N[j], r.F_f ? r.F_f[j] : 0); if (m > 0) forceMags.push(m); }
    if (S.F_gy) { const m = Math.hypot(S.F_gx ? S.F_gx[j] : 0, S.F_gy[j]); if (m > 0) forceMags.push(m); }
  }
  forceMags.sort((a, b) => a - b);
  const forceRef = forceMags.length ? forceMags[Math.floor(0.9 * (forceMags.length - 1))] : 1;
  const PX_PER_N = 45 / forceRef, MAX_ARROW = 130;
  forceNote.textContent = `Force arrows: 45 px = ${fmt(forceRef, 3)} N (longer than ${MAX_ARROW} px: cut, dashed).`;

  function camera(k) {
    // world point at the canvas centre and px per m
    const sc = SCALE * state.camZoom;
    if (state.follow) {
      state.cx = S.x[k];
      state.cy = Math.max(S.y[k], (GROUND - 0.5) * H / sc);  // the ground low on screen, the body centred in flight
    }
    return sc;
  }

  function tracePoints(k) {
    const step = Math.max(1, Math.floor(k / 1500));
    const pts = [];
    for (let j = 0; j <= k; j += step) pts.push(j);
    if (pts[pts.length - 1] !== k) pts.push(k);
    return pts;
  }

  function arrow(x0, y0, fx, fy, color) {
    // fx, fy in N (y up); drawn from (x0, y0) in screen px
    const len = Math.hypot(fx, fy) * PX_PER_N;
    if (!(len > 0.5)) return null;
    const cut = len > MAX_ARROW, L = Math.min(len, MAX_ARROW);
    const ux = fx / Math.hypot(fx, fy), uy = -fy / Math.hypot(fx, fy);
    const x1 = x0 + ux * L, y1 = y0 + uy * L;
    ctx.strokeStyle = color; ctx.fillStyle = color; ctx.lineWidth = 2.5;
    if (cut) ctx.setLineDash([6, 4]);
    ctx.beginPath(); ctx.moveTo(x0, y0); ctx.lineTo(x1, y1); ctx.stroke(); ctx.setLineDash([]);
    const hx = -ux * 9, hy = -uy * 9;
    ctx.beginPath(); ctx.moveTo(x1, y1); ctx.lineTo(x1 + hx - hy * 0.5, y1 + hy + hx * 0.5);
    ctx.lineTo(x1 + hx + hy * 0.5, y1 + hy - hx * 0.5); ctx.closePath(); ctx.fill();
    return [[x0, y0], [x1, y1]];
  }

  function readoutLines(k) {
    return [`t = ${t[k].toFixed(3)} s`,
      `x = ${(S.x[k] * 1e3).toFixed(1)} mm, y = ${(S.y[k] * 1e3).toFixed(1)} mm`,
      `vx = ${(S.vx[k] * 1e3).toFixed(2)} mm/s`,
      `theta = ${(S.theta[k] * 180 / Math.PI).toFixed(1)} deg`];
  }

  function drawScene(k) {
    const sc = camera(k);
    const X = (px) => W / 2 + (px - state.cx) * sc;
    const Y = (py) => H / 2 - (py - state.cy) * sc;
    const gy = Y(0);
    ctx.fillStyle = "#fafafa"; ctx.fillRect(0, 0, W, H);
    if (gy < H) {
      ctx.fillStyle = "#e4e0d8"; ctx.fillRect(0, Math.max(0, gy), W, H - Math.max(0, gy));
      ctx.strokeStyle = "#787878"; ctx.lineWidth = 2;
      ctx.beginPath(); ctx.moveTo(0, gy); ctx.lineTo(W, gy); ctx.stroke();
    }
    const robotPts = [];
    // body
    const th = S.theta[k], co = Math.cos(th), si = Math.sin(th);
    const world = (ox, oy) => [S.x[k] + ox * co - oy * si, S.y[k] + ox * si + oy * co];
    const corners = g.corners.map(([ox, oy]) => world(ox, oy));
    ctx.beginPath();
    corners.forEach(([px, py], i) => (i ? ctx.lineTo(X(px), Y(py)) : ctx.moveTo(X(px), Y(py))));
    ctx.closePath();
    ctx.fillStyle = "#e1e8f2"; ctx.fill();
    ctx.strokeStyle = COLORS.body; ctx.lineWidth = 2; ctx.lineJoin = "round"; ctx.stroke();
    for (const [px, py] of corners) robotPts.push([X(px), Y(py)]);
    // CoM trace, over the body (it runs inside it while crawling)
    ctx.strokeStyle = COLORS.trace; ctx.lineWidth = 1.5; ctx.beginPath();
    tracePoints(k).forEach((j, i) => (i ? ctx.lineTo(X(S.x[j]), Y(S.y[j])) : ctx.moveTo(X(S.x[j]), Y(S.y[j]))));
    ctx.stroke();
    const touching = corners.filter(([, py]) => py <= 0);
    for (const [px] of touching) {
      ctx.fillStyle = COLORS.corner; ctx.beginPath(); ctx.arc(X(px), Y(0), 6, 0, 7); ctx.fill();
    }
    // eccentric weight
    const [axw, ayw] = world(g.axis[0], g.axis[1]);
    const ang = S.theta_M[k] + th, arm = 0.2 * g.size;
    const wx = axw + arm * Math.cos(ang), wy = ayw + arm * Math.sin(ang);
    ctx.strokeStyle = COLORS.weight; ctx.lineWidth = 3;
    ctx.beginPath(); ctx.moveTo(X(axw), Y(ayw)); ctx.lineTo(X(wx), Y(wy)); ctx.stroke();
    ctx.fillStyle = COLORS.weight; ctx.beginPath(); ctx.arc(X(wx), Y(wy), 7, 0, 7); ctx.fill();
    robotPts.push([X(wx) - 7, Y(wy) - 7], [X(wx) + 7, Y(wy) + 7]);
    ctx.fillStyle = "#000"; ctx.beginPath(); ctx.arc(X(S.x[k]), Y(S.y[k]), 3, 0, 7); ctx.fill();
    // rods
    rods.forEach((r) => {
      ctx.strokeStyle = "#1e1e1e"; ctx.lineWidth = 2; ctx.beginPath();
      ctx.moveTo(X(r.root_x[k]), Y(r.root_y[k])); ctx.lineTo(X(r.knee_x[k]), Y(r.knee_y[k]));
      ctx.lineTo(X(r.tip_x[k]), Y(r.tip_y[k])); ctx.stroke();
      robotPts.push([X(r.root_x[k]), Y(r.root_y[k])], [X(r.knee_x[k]), Y(r.knee_y[k])],
        [X(r.tip_x[k]), Y(r.tip_y[k])]);
      const m = r.contact[k];
      if (m > 0) {
        ctx.fillStyle = m === 1 ? COLORS.stick : COLORS.slip;
        ctx.beginPath(); ctx.arc(X(r.tip_x[k]), Y(r.tip_y[k]), 4, 0, 7); ctx.fill();
      }
    });
    // force arrows: the ground's force on each rod tip, and on the corners (their sum, at
    // the touching corners' centre; the run stores only the sum)
    const arrowPts = [];
    let arrows = 0;
    if (state.tipForces) {
      rods.forEach((r) => {
        const a = arrow(X(r.tip_x[k]), Y(r.tip_y[k]), r.F_f ? r.F_f[k] : 0, r.N[k], COLORS.tipForce);
        if (a) { arrows++; arrowPts.push(...a); }
      });
    }
    if (state.cornerForce && S.F_gy && touching.length) {
      const mx = touching.reduce((s, [px]) => s + px, 0) / touching.length;
      const a = arrow(X(mx), Y(0), S.F_gx ? S.F_gx[k] : 0, S.F_gy[k], COLORS.cornerForce);
      if (a) { arrows++; arrowPts.push(...a); }
    }
    const robot = boundsOf(robotPts, 2);
    const avoid = unionRect(robot, boundsOf(arrowPts, 6));
    // overlays where the robot is not
    ctx.font = "bold 14px system-ui, sans-serif";
    const lines = readoutLines(k);
    let rw = ctx.measureText(lines[0]).width;
    ctx.font = "12px system-ui, sans-serif";
    for (const s of lines.slice(1)) rw = Math.max(rw, ctx.measureText(s).width);
    const place = placeOverlays(W, H, avoid, [SCALE_BAR], [Math.ceil(rw) + 12, 16 * lines.length + 8],
      state.insets ? Math.min(nr, 4) : 0, state.placed);
    state.placed = { readout: place.readoutAt, insets: place.insetsAt };
    place.insets.forEach((box, i) => drawInset(k, th, i, box));
    if (place.readout) drawReadout(lines, place.readout);
    drawScaleBar(sc);
    const canvasRect = scene.getBoundingClientRect();
    const layout = { t: t[k], k, follow: state.follow, zoom: state.camZoom, canvas: { w: W, h: H,
      page_x: canvasRect.left + window.scrollX, page_y: canvasRect.top + window.scrollY },
      robot, forces: boundsOf(arrowPts, 0), arrows, readout: place.readout, insets: place.insets,
      insets_hidden: place.insetsHidden, scale_bar: SCALE_BAR };
    // a measurement leaves NaN where it did not see the robot: nothing is drawn, say why
    layout.unseen = ![S.x[k], S.y[k], th].every(Number.isFinite);
    if (layout.unseen) {
      ctx.fillStyle = "#a00"; ctx.font = "bold 14px system-ui, sans-serif";
      ctx.fillText(`not seen at t = ${t[k].toFixed(3)} s:`, 16, H / 2);
      ctx.fillText("the measurement has no position here", 16, H / 2 + 20);
    }
    window.bimodalLayout = layout;
    return layout;
  }

  function drawReadout(lines, box) {
    ctx.fillStyle = "rgba(255,255,255,0.85)"; ctx.fillRect(box.x, box.y, box.w, box.h);
    ctx.fillStyle = "#000"; ctx.font = "bold 14px system-ui, sans-serif";
    ctx.fillText(lines[0], box.x + 6, box.y + 18);
    ctx.font = "12px system-ui, sans-serif";
    lines.slice(1).forEach((s, i) => ctx.fillText(s, box.x + 6, box.y + 34 + 16 * i));
  }

  function drawInset(k, th, i, box) {
    const z = state.zoom, r = rods[i], size = box.w, x0 = box.x, y0 = box.y;
    const mx = 0.5 * (r.root_x[k] + r.tip_x[k]), my = 0.5 * (r.root_y[k] + r.tip_y[k]);
    const sc = SCALE * z * 0.5 * size / 150;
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
    ctx.fillStyle = "#000"; ctx.font = `${size >= 96 ? 11 : 10}px system-ui, sans-serif`;
    ctx.fillText(`rod ${i} x${z}: ${CONTACT_TEXT[m] || "?"}`, x0 + 4, y0 + size - 6);
    ctx.fillText(`tip ${(r.tip_y[k] * 1e3).toFixed(2)} mm up`, x0 + 4, y0 + 13);
    ctx.restore();
    ctx.strokeStyle = ROD_COLORS[i % ROD_COLORS.length]; ctx.lineWidth = 1.5;
    ctx.strokeRect(x0 + 0.5, y0 + 0.5, size - 1, size - 1);
  }

  function drawScaleBar(sc) {
    const len = niceStep(120 / sc, 1);        // a round length of about 120 px
    const x0 = 16, y0 = H - 18, px = len * sc;
    ctx.fillStyle = "rgba(250,250,250,0.7)"; ctx.fillRect(SCALE_BAR.x, SCALE_BAR.y, SCALE_BAR.w, SCALE_BAR.h);
    ctx.strokeStyle = "#000"; ctx.lineWidth = 2; ctx.beginPath();
    ctx.moveTo(x0, y0 - 5); ctx.lineTo(x0, y0); ctx.lineTo(x0 + px, y0); ctx.lineTo(x0 + px, y0 - 5);
    ctx.stroke();
    ctx.fillStyle = "#000"; ctx.font = "12px system-ui, sans-serif";
    const label = len >= 0.01 ? `${fmt(len * 100)} cm` : `${fmt(len * 1000)} mm`;
    ctx.fillText(label, x0 + px + 6, y0 + 4);
    INFO.scale_bar_m = len;
    INFO.scale_bar_px = px;
  }

  // --- camera: wheel zoom, drag pan, follow toggle, reset
  function setFollow(on) { state.follow = on; followBox.checked = on; seek(state.k); }
  function resetView() { state.camZoom = 1; setFollow(true); }
  function zoomAt(factor, mx, my) {
    const sc0 = SCALE * state.camZoom;
    const z = Math.max(0.2, Math.min(40, state.camZoom * factor));
    const sc1 = SCALE * z;
    if (!state.follow) {
      // the world point under the cursor stays there
      const wx = state.cx + (mx - W / 2) / sc0, wy = state.cy - (my - H / 2) / sc0;
      state.cx = wx - (mx - W / 2) / sc1; state.cy = wy + (my - H / 2) / sc1;
    }
    state.camZoom = z;
    seek(state.k);
  }
  scene.addEventListener("wheel", (e) => {
    e.preventDefault();
    const rect = scene.getBoundingClientRect();
    zoomAt(Math.exp(-e.deltaY * 0.0015), e.clientX - rect.left, e.clientY - rect.top);
  }, { passive: false });
  let drag = null;
  scene.addEventListener("mousedown", (e) => { drag = { x: e.clientX, y: e.clientY, cx: state.cx, cy: state.cy }; });
  window.addEventListener("mousemove", (e) => {
    if (!drag) return;
    const dx = e.clientX - drag.x, dy = e.clientY - drag.y;
    if (state.follow && Math.hypot(dx, dy) < 3) return;
    if (state.follow) { state.follow = false; followBox.checked = false; }
    const sc = SCALE * state.camZoom;
    state.cx = drag.cx - dx / sc; state.cy = drag.cy + dy / sc;
    seek(state.k);
  });
  window.addEventListener("mouseup", () => { drag = null; });
  followBox.addEventListener("change", () => setFollow(followBox.checked));
  resetBtn.addEventListener("click", resetView);
  tipBox.addEventListener("change", () => { state.tipForces = tipBox.checked; seek(state.k); });
  cornerBox.addEventListener("change", () => { state.cornerForce = cornerBox.checked; seek(state.k); });
  insetBox.addEventListener("change", () => { state.insets = insetBox.checked; seek(state.k); });

  // --- PNG of the current frame (the scene canvas as drawn)
  const frameBlob = () => new Promise((resolve) => scene.toBlob(resolve, "image/png"));
  pngBtn.addEventListener("click", () => frameBlob().then((blob) => {
    const url = URL.createObjectURL(blob);
    const a = el("a", { href: url, download: `${P.name || "run"}-t${t[state.k].toFixed(3)}s.png` });
    document.body.append(a); a.click(); a.remove();
    setTimeout(() => URL.revokeObjectURL(url), 10000);
  }));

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
    const lay = drawScene(state.k);
    drawPanels(state.k);
    readout.textContent = `sample ${state.k + 1} of ${n}, t = ${t[state.k].toFixed(4)} s` +
      (lay.insets_hidden ? "; rod insets hidden: no room beside the robot at this zoom" : "");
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
    if (e.target.tagName === "SELECT" || e.ctrlKey || e.metaKey || e.altKey) return;
    if (e.key === " ") { e.preventDefault(); setPlaying(!state.playing); }
    if (e.key === "ArrowRight") seek(state.k + (e.shiftKey ? 10 : 1));
    if (e.key === "ArrowLeft") seek(state.k - (e.shiftKey ? 10 : 1));
    if (e.key === "f") setFollow(!state.follow);
    if (e.key === "r") resetView();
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
  check("scale bar", INFO.scale_bar_m > 0 && INFO.scale_bar_px > 40 && INFO.scale_bar_px < 300,
    `${INFO.scale_bar_m} m = ${INFO.scale_bar_px.toFixed(0)} px`);
  // the default view over the whole run (200 frames): the camera keeps the robot on the
  // canvas and no overlay covers it or its force arrows
  let outside = 0, covered = 0, hidden = 0, unseen = 0;
  const frames = Math.min(n, 200);
  for (let f = 0; f < frames; f++) {
    const lay = drawScene(Math.round(f * (n - 1) / Math.max(frames - 1, 1)));
    if (lay.unseen) { unseen++; continue; }   // labelled "not seen": no robot to keep
    const av = unionRect(lay.robot, lay.forces);
    if (!lay.robot || !rectInside(lay.robot, W, H)) outside++;
    if ([lay.readout, ...lay.insets].some((b) => b && av && rectsOverlap(b, av, 0))) covered++;
    if (lay.insets_hidden || !lay.readout) hidden++;
  }
  check("camera keeps the robot on the canvas", outside === 0,
    `${outside} of ${frames} frames outside` + (unseen ? `, ${unseen} not seen` : ""));
  check("overlays never cover the robot", covered === 0 && hidden === 0,
    `${covered} of ${frames} frames covered, ${hidden} with an overlay hidden`);
  // wheel zoom about the cursor (following off), drag pan, reset
  setFollow(false);
  const sr = scene.getBoundingClientRect(), mx = 150, my = 120;
  const sc0 = SCALE * state.camZoom;
  const wx0 = state.cx + (mx - W / 2) / sc0, wy0 = state.cy - (my - H / 2) / sc0;
  scene.dispatchEvent(new WheelEvent("wheel", { deltaY: -240, clientX: sr.left + mx, clientY: sr.top + my, bubbles: true, cancelable: true }));
  const sc1 = SCALE * state.camZoom;
  const wx1 = state.cx + (mx - W / 2) / sc1, wy1 = state.cy - (my - H / 2) / sc1;
  check("wheel zooms about the cursor", state.camZoom > 1.2 && Math.hypot(wx1 - wx0, wy1 - wy0) * sc1 < 0.5,
    `zoom ${state.camZoom.toFixed(3)}, point moved ${(Math.hypot(wx1 - wx0, wy1 - wy0) * sc1).toFixed(3)} px`);
  setFollow(true);
  const cx0 = state.cx, cy0 = state.cy;
  scene.dispatchEvent(new MouseEvent("mousedown", { clientX: sr.left + 300, clientY: sr.top + 200, bubbles: true }));
  window.dispatchEvent(new MouseEvent("mousemove", { clientX: sr.left + 340, clientY: sr.top + 170 }));
  window.dispatchEvent(new MouseEvent("mouseup"));
  const moved = [(cx0 - state.cx) * sc1, (state.cy - cy0) * sc1];
  check("drag pans and stops following", !state.follow && !followBox.checked &&
    Math.abs(moved[0] - 40) < 0.5 && Math.abs(moved[1] + 30) < 0.5, `moved ${moved.map((v) => v.toFixed(2))} px`);
  resetView();
  check("reset view", state.follow && state.camZoom === 1 && followBox.checked, `zoom ${state.camZoom}`);
  // force arrows: drawn where a force acts, gone when toggled off
  let kf = -1;
  for (let j = 0; j < n && kf < 0; j++) if (rods.some((r) => Math.abs(r.N[j]) * PX_PER_N > 1)) kf = j;
  if (kf >= 0) {
    const on = drawScene(kf).arrows;
    state.tipForces = false; state.cornerForce = false;
    const off = drawScene(kf).arrows;
    state.tipForces = tipBox.checked; state.cornerForce = cornerBox.checked;
    check("force arrows toggle", on > 0 && off === 0, `t = ${t[kf].toFixed(3)} s: ${on} arrows on, ${off} off`);
  } else check("force arrows toggle", true, "no tip force in the run");
  Object.assign(INFO, { kind: "run", n, rods: nr, t_end: t[n - 1], x_end: S.x[n - 1],
    mode: met.mode, velocity_text: rows[1][1], panels: PANELS.map((p) => p.name),
    force_px_per_N: PX_PER_N });
  const h = parseHash();
  seek(h.t !== undefined ? indexAt(Number(h.t)) : 0);
  INFO.layout = window.bimodalLayout;
  // the PNG button's blob: a PNG of the scene as drawn
  frameBlob().then((blob) => {
    check("PNG of the frame", blob && blob.type === "image/png" && blob.size > 2000,
      blob ? `${blob.type}, ${blob.size} bytes` : "no blob");
    report(CHECKS.every((c) => c.ok) ? "pass" : "fail");
  }, (err) => { check("PNG of the frame", false, String(err)); report("fail"); });
}
