// Avalon live dashboard: plain JS + canvas, state pushed by the server over SSE (/events).
// World frame is local NED (x north, y east, metres); headings are compass radians.
"use strict";

const KN = 1.943844;
const el = (id) => document.getElementById(id);
const isNum = (v) => typeof v === "number" && isFinite(v);
const deg = (r) => (isNum(r) ? ((r * 180 / Math.PI) % 360 + 360) % 360 : null);
const fmtDeg = (r) => (isNum(r) ? `${deg(r).toFixed(0)}°` : "–");
const fmtRel = (r) => (isNum(r) ? `${(r * 180 / Math.PI).toFixed(1)}°` : "–");
const fmtSpd = (v) => (isNum(v) ? `${v.toFixed(2)} m/s (${(v * KN).toFixed(1)} kn)` : "–");
const fmtM = (v) => (isNum(v) ? (Math.abs(v) >= 10000 ? `${(v / 1000).toFixed(1)} km` : `${v.toFixed(0)} m`) : "–");
const fmtS = (v) => {
  if (!isNum(v)) return "–";
  const a = Math.abs(v);
  return a >= 3600 ? `${(v / 3600).toFixed(1)} h` : a >= 120 ? `${(v / 60).toFixed(1)} min` : `${v.toFixed(0)} s`;
};
// POSIX seconds as "YYYY-MM-DD HH:MM" UTC
const fmtUtc = (t) => (isNum(t) ? new Date(t * 1000).toISOString().slice(0, 16).replace("T", " ") : "–");
const set = (id, text) => { const e = el(id); if (e.textContent !== text) e.textContent = text; };

let latest = null;
let drawPending = false;

// --- map -------------------------------------------------------------------------------------
function fitView(s, w, h) {
  const xs = [], ys = [];
  const add = (x, y) => { if (isNum(x) && isNum(y)) { xs.push(x); ys.push(y); } };
  for (const p of s.track || []) add(p[0], p[1]);
  for (const wp of s.waypoints || []) { add(wp.x - (wp.radius || 0), wp.y - (wp.radius || 0)); add(wp.x + (wp.radius || 0), wp.y + (wp.radius || 0)); }
  for (const c of s.contacts || []) add(c.x, c.y);
  if (s.evasive) add(s.evasive.x, s.evasive.y);
  const b = s.boat || {};
  add(b.x, b.y);
  if (!xs.length) return null;
  let x0 = Math.min(...xs), x1 = Math.max(...xs), y0 = Math.min(...ys), y1 = Math.max(...ys);
  const span = Math.max(x1 - x0, y1 - y0, 60);
  const scale = Math.min(w, h) * 0.86 / span;
  return { cx: w / 2, cy: h / 2, xm: (x0 + x1) / 2, ym: (y0 + y1) / 2, scale };
}

function drawBoatShape(ctx, sx, sy, heading, len, fill) {
  ctx.save();
  ctx.translate(sx, sy);
  ctx.rotate(heading || 0);  // canvas rotates clockwise, like compass headings
  const k = len / 26;  // hull outline in boat units: bow at -13, transom at +13
  ctx.beginPath();
  ctx.moveTo(0, -13 * k);
  ctx.bezierCurveTo(5 * k, -8 * k, 6 * k, 0, 5 * k, 13 * k);
  ctx.lineTo(-5 * k, 13 * k);
  ctx.bezierCurveTo(-6 * k, 0, -5 * k, -8 * k, 0, -13 * k);
  ctx.closePath();
  ctx.fillStyle = fill; ctx.fill();
  ctx.lineWidth = 1.5; ctx.strokeStyle = "#7a2a05"; ctx.stroke();
  ctx.restore();
}

function arrow(ctx, x, y, dirScreen, len, colour, width) {
  // arrow from (x, y) along screen direction dirScreen (radians clockwise from up)
  const ex = x + Math.sin(dirScreen) * len, ey = y - Math.cos(dirScreen) * len;
  ctx.strokeStyle = colour; ctx.fillStyle = colour; ctx.lineWidth = width || 2;
  ctx.beginPath(); ctx.moveTo(x, y); ctx.lineTo(ex, ey); ctx.stroke();
  const hw = 4 + (width || 2);
  ctx.beginPath();
  ctx.moveTo(ex, ey);
  ctx.lineTo(ex - Math.sin(dirScreen - 0.4) * hw * 1.6, ey + Math.cos(dirScreen - 0.4) * hw * 1.6);
  ctx.lineTo(ex - Math.sin(dirScreen + 0.4) * hw * 1.6, ey + Math.cos(dirScreen + 0.4) * hw * 1.6);
  ctx.closePath(); ctx.fill();
}

function drawMap(s) {
  const cv = el("map");
  const dpr = window.devicePixelRatio || 1;
  const w = cv.clientWidth, h = cv.clientHeight;
  if (cv.width !== Math.round(w * dpr) || cv.height !== Math.round(h * dpr)) {
    cv.width = Math.round(w * dpr); cv.height = Math.round(h * dpr);
  }
  const ctx = cv.getContext("2d");
  ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
  ctx.fillStyle = "#eaf2f8"; ctx.fillRect(0, 0, w, h);
  const v = fitView(s, w, h);
  if (!v) {
    ctx.fillStyle = "#6b7785"; ctx.font = "15px system-ui"; ctx.textAlign = "center";
    ctx.fillText("waiting for a position (sim/truth or gps/fix)…", w / 2, h / 2);
    delete cv.dataset.boatX; delete cv.dataset.boatY;
    return;
  }
  const S = (x, y) => [v.cx + (y - v.ym) * v.scale, v.cy - (x - v.xm) * v.scale];
  // grid + scale bar
  const step = Math.pow(10, Math.floor(Math.log10(120 / v.scale)));
  const bar = [1, 2, 5].map((m) => m * step).find((m) => m * v.scale >= 60) || step * 10;
  ctx.strokeStyle = "#1d2733"; ctx.lineWidth = 2; ctx.beginPath();
  ctx.moveTo(16, h - 18); ctx.lineTo(16 + bar * v.scale, h - 18); ctx.stroke();
  ctx.fillStyle = "#1d2733"; ctx.font = "12px system-ui"; ctx.textAlign = "left";
  ctx.fillText(fmtM(bar), 16, h - 24);
  // route legs and waypoints
  const wps = s.waypoints || [];
  ctx.setLineDash([6, 5]); ctx.strokeStyle = "#e03131"; ctx.lineWidth = 1; ctx.beginPath();
  wps.forEach((wp, i) => { if (!isNum(wp.x)) return; const [sx, sy] = S(wp.x, wp.y); i ? ctx.lineTo(sx, sy) : ctx.moveTo(sx, sy); });
  ctx.stroke(); ctx.setLineDash([]);
  wps.forEach((wp, i) => {
    if (!isNum(wp.x)) return;
    const [sx, sy] = S(wp.x, wp.y);
    const current = i === s.current_waypoint;
    ctx.beginPath(); ctx.arc(sx, sy, Math.max(4, (wp.radius || 5) * v.scale), 0, 2 * Math.PI);
    ctx.strokeStyle = "#e03131"; ctx.lineWidth = current ? 3 : 1.5; ctx.stroke();
    ctx.fillStyle = "#c92a2a"; ctx.font = current ? "bold 12px system-ui" : "12px system-ui";
    ctx.fillText(wp.name || `wp${i}`, sx + 8, sy - 8);
  });
  // track
  const tr = s.track || [];
  if (tr.length > 1) {
    ctx.strokeStyle = "#1c7ed6"; ctx.lineWidth = 2; ctx.beginPath();
    tr.forEach((p, i) => { const [sx, sy] = S(p[0], p[1]); i ? ctx.lineTo(sx, sy) : ctx.moveTo(sx, sy); });
    ctx.stroke();
  }
  // evasive waypoint
  if (s.evasive && isNum(s.evasive.x)) {
    const [sx, sy] = S(s.evasive.x, s.evasive.y);
    ctx.strokeStyle = "#9c36b5"; ctx.lineWidth = 3;
    ctx.beginPath(); ctx.moveTo(sx - 7, sy - 7); ctx.lineTo(sx + 7, sy + 7); ctx.moveTo(sx + 7, sy - 7); ctx.lineTo(sx - 7, sy + 7); ctx.stroke();
    ctx.fillStyle = "#9c36b5"; ctx.font = "12px system-ui"; ctx.fillText("evasive", sx + 9, sy + 4);
    const b = s.boat || {};
    if (isNum(b.x)) { const [bx, by] = S(b.x, b.y); ctx.setLineDash([3, 4]); ctx.lineWidth = 1; ctx.beginPath(); ctx.moveTo(bx, by); ctx.lineTo(sx, sy); ctx.stroke(); ctx.setLineDash([]); }
  }
  // AIS contacts
  for (const c of s.contacts || []) {
    if (!isNum(c.x)) continue;
    const [sx, sy] = S(c.x, c.y);
    const colour = c.threat === "high" ? "#c92a2a" : c.threat === "medium" ? "#e8590c" : "#5f3dc4";
    ctx.save(); ctx.translate(sx, sy); ctx.rotate(isNum(c.cog) ? c.cog : 0);
    ctx.beginPath(); ctx.moveTo(0, -10); ctx.lineTo(6, 8); ctx.lineTo(-6, 8); ctx.closePath();
    ctx.fillStyle = colour; ctx.fill(); ctx.restore();
    if (isNum(c.sog) && isNum(c.cog)) arrow(ctx, sx, sy, c.cog, Math.min(80, c.sog * 60 * v.scale), colour, 1);
    ctx.fillStyle = colour; ctx.font = "12px system-ui";
    const label = `${c.name || c.mmsi}` + (isNum(c.cpa) ? `  CPA ${fmtM(c.cpa)} / ${fmtS(c.tcpa)}` : "");
    const tw = ctx.measureText(label).width;
    ctx.fillText(label, sx + 10 + tw > w - 4 ? sx - 10 - tw : sx + 10, sy + 16);
  }
  // the boat, last so it is on top
  const b = s.boat || {};
  if (isNum(b.x)) {
    const [bx, by] = S(b.x, b.y);
    if (isNum(b.desired_heading)) { ctx.setLineDash([4, 4]); arrow(ctx, bx, by, b.desired_heading, 46, "#e8590c", 1.5); ctx.setLineDash([]); }
    drawBoatShape(ctx, bx, by, b.heading, 36, "#fd7e14");
    cv.dataset.boatX = bx.toFixed(1); cv.dataset.boatY = by.toFixed(1);
  }
  // wind and current in the corner (arrows point where they go)
  const tw = s.true_wind || {};
  if (isNum(tw.direction)) {
    ctx.beginPath(); ctx.arc(w - 60, 60, 44, 0, 2 * Math.PI); ctx.fillStyle = "rgba(255,255,255,0.7)"; ctx.fill();
    ctx.fillStyle = "#1d2733"; ctx.font = "11px system-ui"; ctx.textAlign = "center"; ctx.fillText("N", w - 60, 24);
    arrow(ctx, w - 60 - Math.sin(tw.direction + Math.PI) * 30, 60 + Math.cos(tw.direction + Math.PI) * 30,
      tw.direction + Math.PI, 56, "#1c7ed6", 3);
    const cu = s.current || {};
    if (isNum(cu.direction) && isNum(cu.speed) && cu.speed > 0.01) arrow(ctx, w - 60, 60, cu.direction, 30, "#0ca678", 2);
    ctx.textAlign = "left";
  }
}

// --- boat close-up ---------------------------------------------------------------------------
function drawBoatView(s) {
  const cv = el("boat"), ctx = cv.getContext("2d");
  const w = cv.width, h = cv.height, cx = w / 2, cy = h / 2;
  ctx.clearRect(0, 0, w, h);
  const b = s.boat || {};
  ctx.strokeStyle = "#adb5bd"; ctx.lineWidth = 1; ctx.beginPath(); ctx.arc(cx, cy, 100, 0, 2 * Math.PI); ctx.stroke();
  // hull, bow up
  ctx.beginPath();
  ctx.moveTo(cx, cy - 70); ctx.quadraticCurveTo(cx + 30, cy - 25, cx + 22, cy + 55);
  ctx.lineTo(cx - 22, cy + 55); ctx.quadraticCurveTo(cx - 30, cy - 25, cx, cy - 70); ctx.closePath();
  ctx.fillStyle = "#fd7e14"; ctx.fill(); ctx.strokeStyle = "#7a2a05"; ctx.lineWidth = 2; ctx.stroke();
  // twin rudders: blades hang aft of the transom; + angle swings the trailing edge to starboard
  for (const [off, key] of [[-11, "rudder_left"], [11, "rudder_right"]]) {
    const a = isNum(b[key]) ? b[key] : 0;
    ctx.strokeStyle = isNum(b[key]) ? "#1d2733" : "#adb5bd"; ctx.lineWidth = 4;
    ctx.beginPath(); ctx.moveTo(cx + off, cy + 55); ctx.lineTo(cx + off + Math.sin(a) * 22, cy + 55 + Math.cos(a) * 22); ctx.stroke();
  }
  // mast and boom (+ = boom to starboard)
  const sail = isNum(b.sail) ? b.sail : 0;
  ctx.fillStyle = "#1d2733"; ctx.beginPath(); ctx.arc(cx, cy - 28, 4, 0, 2 * Math.PI); ctx.fill();
  ctx.strokeStyle = isNum(b.sail) ? "#f8f9fa" : "#adb5bd"; ctx.lineWidth = 5;
  ctx.beginPath(); ctx.moveTo(cx, cy - 28); ctx.lineTo(cx + Math.sin(sail) * 62, cy - 28 + Math.cos(sail) * 62); ctx.stroke();
  ctx.strokeStyle = "#495057"; ctx.lineWidth = 1.5; ctx.stroke();
  // winds relative to the bow: arrows come in from where the wind blows from
  const aw = s.apparent_wind || {}, tw = s.true_wind || {};
  if (isNum(aw.angle)) arrow(ctx, cx + Math.sin(aw.angle) * 104, cy - Math.cos(aw.angle) * 104, aw.angle + Math.PI, 34, "#37b24d", 3);
  if (isNum(tw.direction) && isNum(b.heading)) {
    const rel = tw.direction - b.heading;
    arrow(ctx, cx + Math.sin(rel) * 104, cy - Math.cos(rel) * 104, rel + Math.PI, 34, "#1c7ed6", 3);
  }
  const cu = s.current || {};
  if (isNum(cu.direction) && isNum(b.heading) && isNum(cu.speed) && cu.speed > 0.01) {
    const rel = cu.direction - b.heading;
    arrow(ctx, cx - Math.sin(rel) * 20, cy + Math.cos(rel) * 20 + 10, rel, 40, "#0ca678", 2);
  }
  ctx.fillStyle = "#1d2733"; ctx.font = "bold 13px system-ui"; ctx.textAlign = "center";
  ctx.fillText(`HDG ${fmtDeg(b.heading)}`, cx, h - 12);
  ctx.textAlign = "left";
}

// --- text ------------------------------------------------------------------------------------
function badge(id, text, level) {
  const e = el(id);
  set(id, text);
  e.className = "badge " + ({ OK: "ok", WARN: "warn", ERROR: "error", STALE: "stale" }[level] || "");
}

function renderText(s) {
  const b = s.boat || {}, sp = s.speed || {};
  set("sim-time", isNum(s.sim_time) ? `t = ${s.sim_time.toFixed(1)} s` : "");
  set("heading", fmtDeg(b.heading));
  set("desired-heading", fmtDeg(b.desired_heading));
  set("rudders", `${fmtRel(b.rudder_left)} / ${fmtRel(b.rudder_right)}`);
  set("sail", fmtRel(b.sail));
  set("yaw-rate", isNum(b.yaw_rate) ? `${(b.yaw_rate * 180 / Math.PI).toFixed(2)} °/s` : "–");
  set("point-of-sail", (s.nav && s.nav.point_of_sail) || "–");
  set("speed-sog", fmtSpd(sp.sog));
  set("speed-stw", fmtSpd(sp.stw));
  set("speed-polar", fmtSpd(sp.polar));
  set("cog", fmtDeg(sp.cog));
  const tw = s.true_wind || {}, aw = s.apparent_wind || {}, cu = s.current || {}, wv = s.waves || {};
  set("true-wind", isNum(tw.speed) ? `${fmtSpd(tw.speed)} from ${fmtDeg(tw.direction)}` : "–");
  set("apparent-wind", isNum(aw.speed) ? `${fmtSpd(aw.speed)} at ${fmtRel(aw.angle)}` : "–");
  set("current", isNum(cu.speed) ? `${fmtSpd(cu.speed)} to ${fmtDeg(cu.direction)}` : "–");
  set("waves", isNum(wv.height) && wv.height > 0 ? `${wv.height.toFixed(1)} m, ${fmtS(wv.period)} to ${fmtDeg(wv.direction)}` : (isNum(wv.height) ? "none" : "–"));
  const m = s.mission;
  if (m) {
    set("mission-state", m.state || "–");
    set("mission-name", m.name || "–");
    set("mission-wp", isNum(m.waypoint_index) ? `${m.waypoint_index + 1}/${m.waypoint_count} ${m.waypoint_name || ""}` : "–");
    set("mission-dist", `${fmtM(m.distance)} / ${fmtS(m.eta)}`);
    set("mission-dtg", fmtM(m.distance_to_go));
    set("mission-message", m.message || "");
    badge("mission-badge", `mission: ${m.state}`, m.message ? "WARN" : "");
  }
  const r = s.router;
  if (r) {
    set("router-state", r.state || "–");
    set("router-dest", r.destination || "–");
    set("router-eta", fmtUtc(r.eta));
    set("router-dtg", `${fmtM(r.distance_remaining)} / ${fmtM(r.cross_track)}`);
    set("router-plans", `${isNum(r.replans) ? r.replans : "–"}, ${isNum(r.waypoint_count) ? r.waypoint_count : "–"} points` +
      (r.last_replan_reason ? ` (last: ${r.last_replan_reason})` : ""));
    set("router-next", fmtUtc(r.next_replan));
    set("router-forecast", r.forecast || "–");
    set("router-message", r.message || "");
  }
  const a = s.avoidance;
  set("avoidance", a ? (a.active ? `ACTIVE: ${a.reason}` : `inactive${a.reason ? ": " + a.reason : ""}`) : "no avoidance status");
  const body = el("contacts").tBodies[0];
  const rows = (s.contacts || []).map((c) => `<tr><td>${escapeHtml(c.name || String(c.mmsi))}</td><td>${fmtM(c.distance)}</td>` +
    `<td>${fmtM(c.cpa)}</td><td>${fmtS(c.tcpa)}</td><td>${c.threat || "–"}</td></tr>`).join("");
  if (body.innerHTML !== rows) body.innerHTML = rows;
  const hs = s.health;
  if (hs) {
    badge("health-badge", `health: ${hs.level}`, hs.level);
    set("health-summary", `${hs.level}, fail-safe ${hs.failsafe}` + (hs.unstable ? ", UNSTABLE" : "") +
      (hs.rudder_blocked ? ", rudder blocked" : "") + (hs.last_event ? ` — ${hs.last_event}` : ""));
    const items = [...hs.sensors.map((x) => `<li class="lvl-${x.level}">sensor ${escapeHtml(x.name)}: ${x.level}</li>`),
      ...hs.nodes.map((x) => `<li class="lvl-${x.level}">node ${escapeHtml(x.name)}: ${x.alive ? x.level : "DEAD"}${x.hung ? " (hung)" : ""}</li>`)].join("");
    if (el("health-list").innerHTML !== items) el("health-list").innerHTML = items;
  }
}

function escapeHtml(t) {
  return t.replace(/[&<>"']/g, (c) => ({ "&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;", "'": "&#39;" }[c]));
}

function draw() {
  drawPending = false;
  if (!latest) return;
  drawMap(latest);
  drawBoatView(latest);
  renderText(latest);
  document.body.dataset.version = String(latest.version);
}

function onState(s) {
  latest = s;
  if (!drawPending) { drawPending = true; requestAnimationFrame(draw); }
}

function connect() {
  const es = new EventSource("events");
  es.addEventListener("state", (ev) => { badge("conn", "live", "OK"); onState(JSON.parse(ev.data)); });
  es.onerror = () => badge("conn", "disconnected, retrying…", "ERROR");
}

window.addEventListener("resize", () => { if (latest && !drawPending) { drawPending = true; requestAnimationFrame(draw); } });
fetch("api/state").then((r) => r.json()).then(onState).catch(() => {});
connect();
