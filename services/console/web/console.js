// meshsense console: renders the snapshots the console streams (server-sent events on /events).
// Plain JavaScript and SVG; every request goes to the console that served this page.
'use strict';

const COLORS = ['#1565c0', '#c62828', '#6a1b9a', '#00838f', '#ef6c00', '#558b2f', '#4e342e', '#283593'];
const stats = { frames: 0, latencies: [], lastLatencyMs: null, maxLatencyMs: 0, renderMs: 0,
                connected: false, lastFrame: null, firstFrameMs: null,
                staleSince: {} };  // "node/service" -> Date.now() when its row was first drawn red
window.consoleStats = stats;

function esc(v) {
  return String(v).replace(/[&<>"']/g, c => ({ '&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;', "'": '&#39;' }[c]));
}
function fmt(v, d = 0) { return v === null || v === undefined ? '–' : Number(v).toFixed(d); }
function color(id) { return COLORS[(id - 1 + COLORS.length) % COLORS.length]; }
function age(s) { return s < 60 ? fmt(s, 1) + ' s' : fmt(s / 60, 1) + ' min'; }

// View bounds in the local frame (x North, y East); they only grow, so the map does not jump.
let view = null;
function extend(b, x, y, r = 0) {
  b.n0 = Math.min(b.n0, x - r); b.n1 = Math.max(b.n1, x + r);
  b.e0 = Math.min(b.e0, y - r); b.e1 = Math.max(b.e1, y + r);
}
function bounds(s) {
  const b = { n0: Infinity, n1: -Infinity, e0: Infinity, e1: -Infinity };
  if (s.base) extend(b, s.base.x, s.base.y, 50);
  for (const v of s.vehicles) {
    extend(b, v.x, v.y, 30);
    for (const p of v.track) extend(b, p[0], p[1]);
    if (v.plan) for (const p of v.plan.points) extend(b, p[0], p[1]);
  }
  for (const e of s.emitters) {
    for (const k of ['live', 'batch']) if (e[k]) extend(b, e[k].x, e[k].y, Math.min(e[k].a, 1500));
  }
  for (const p of s.priors) extend(b, p.x, p.y, 2 * p.sigma);
  if (!isFinite(b.n0)) extend(b, 0, 0, 500);
  if (view) { extend(b, view.n0, view.e0); extend(b, view.n1, view.e1); }
  view = b;
  return b;
}

function niceStep(m) {
  const p = Math.pow(10, Math.floor(Math.log10(m)));
  for (const f of [1, 2, 5, 10]) if (f * p >= m) return f * p;
  return 10 * p;
}

function drawMap(s) {
  const svg = document.getElementById('map');
  const W = svg.clientWidth || 800, H = svg.clientHeight || 500;
  svg.setAttribute('viewBox', `0 0 ${W} ${H}`);
  const b = bounds(s);
  const pad = 30;
  const scale = Math.min((W - 2 * pad) / Math.max(b.e1 - b.e0, 1), (H - 2 * pad) / Math.max(b.n1 - b.n0, 1));
  const mn = (b.n0 + b.n1) / 2, me = (b.e0 + b.e1) / 2;
  const X = e => (W / 2 + (e - me) * scale).toFixed(1);   // East to the right
  const Y = n => (H / 2 - (n - mn) * scale).toFixed(1);   // North up
  const pts = list => list.map(p => X(p[1]) + ',' + Y(p[0])).join(' ');
  const pos = {};
  if (s.base) pos[0] = [s.base.x, s.base.y];
  for (const h of s.links.heartbeats) if (!(h.node in pos) && h.node !== 0) pos[h.node] = null;
  for (const v of s.vehicles) pos[v.id] = [v.x, v.y];
  const out = [];
  // Grid and scale bar.
  const step = niceStep(100 / scale);
  for (let n = Math.ceil(b.n0 / step) * step; n <= b.n1; n += step)
    out.push(`<line x1="0" x2="${W}" y1="${Y(n)}" y2="${Y(n)}" stroke="#eef0f3"/>`);
  for (let e = Math.ceil(b.e0 / step) * step; e <= b.e1; e += step)
    out.push(`<line y1="0" y2="${H}" x1="${X(e)}" x2="${X(e)}" stroke="#eef0f3"/>`);
  out.push(`<line x1="12" x2="${(12 + step * scale).toFixed(1)}" y1="${H - 12}" y2="${H - 12}" stroke="#333" stroke-width="3"/>`,
           `<text x="12" y="${H - 18}">${step} m</text>`, `<text x="${W - 24}" y="18">N&#8593;</text>`);
  // The link model's half-delivery range around the base.
  if (s.base && s.links.model)
    out.push(`<circle cx="${X(s.base.y)}" cy="${Y(s.base.x)}" r="${(s.links.model.center_m * scale).toFixed(1)}" fill="none" stroke="#b0bec5" stroke-dasharray="3 5"/>`,
             `<text x="${X(s.base.y)}" y="${(Y(s.base.x) - s.links.model.center_m * scale - 4).toFixed(1)}" fill="#90a4ae">link ${fmt(s.links.model.center_m)} m (${esc(s.links.model.source)})</text>`);
  // Search priors.
  for (const p of s.priors)
    out.push(`<circle class="prior" data-emitter="${p.emitter_id}" cx="${X(p.y)}" cy="${Y(p.x)}" r="${(2 * p.sigma * scale).toFixed(1)}" fill="#8e24aa" fill-opacity="0.04" stroke="#8e24aa" stroke-dasharray="2 4"/>`);
  // Best routes to the base (the relay chain).
  for (const r of s.links.routes) {
    if (r.hops < 1) continue;
    const chain = r.route.map(n => pos[n]).filter(p => p);
    if (chain.length < 2) continue;
    const relayed = r.hops > 1;
    out.push(`<polyline class="route" data-vehicle="${r.vehicle}" data-hops="${r.hops}" points="${pts(chain)}" fill="none" stroke="#00897b" stroke-opacity="${(0.25 + 0.75 * r.beta).toFixed(2)}" stroke-width="${relayed ? 3 : 1.5}"${relayed ? '' : ' stroke-dasharray="1 4"'}/>`);
  }
  // Emitter estimates: 2-sigma ellipses (the major axis' angle is from North towards East).
  for (const e of s.emitters) {
    for (const k of ['live', 'batch']) {
      const m = e[k];
      if (!m) continue;
      const rot = Math.atan2(-Math.cos(m.angle), Math.sin(m.angle)) * 180 / Math.PI;
      const c = k === 'live' ? '#ef6c00' : '#2e7d32';
      out.push(`<ellipse class="estimate ${k}" data-emitter="${e.id}" data-estimator="${k}" data-a="${m.a}" cx="${X(m.y)}" cy="${Y(m.x)}" rx="${Math.max(1, m.a * scale).toFixed(1)}" ry="${Math.max(1, m.b * scale).toFixed(1)}" transform="rotate(${rot.toFixed(1)} ${X(m.y)} ${Y(m.x)})" fill="${c}" fill-opacity="0.08" stroke="${c}" stroke-width="1.5"${k === 'live' ? ' stroke-dasharray="5 3"' : ''}/>`,
               `<path d="M${X(m.y) - 5},${Y(m.x)}h10M${X(m.y)},${Y(m.x) - 5}v10" stroke="${c}" stroke-width="2"/>`);
    }
    const m = e.batch || e.live;
    if (m) out.push(`<text x="${(+X(m.y) + 7).toFixed(1)}" y="${(+Y(m.x) - 7).toFixed(1)}">emitter ${e.id}</text>`);
  }
  // The base.
  if (s.base)
    out.push(`<rect id="base" x="${X(s.base.y) - 7}" y="${Y(s.base.x) - 7}" width="14" height="14" fill="#222"/>`,
             `<text x="${+X(s.base.y) + 10}" y="${+Y(s.base.x) + 4}">base</text>`);
  // Aircraft: track, current plan, marker pointing along the heading.
  for (const v of s.vehicles) {
    const c = color(v.id);
    if (v.track.length > 1)
      out.push(`<polyline class="track" data-vehicle="${v.id}" points="${pts(v.track)}" fill="none" stroke="${c}" stroke-opacity="0.45" stroke-width="1.2"/>`);
    if (v.plan && v.plan.points.length > 1)
      out.push(`<polyline class="plan" data-vehicle="${v.id}" points="${pts(v.plan.points)}" fill="none" stroke="${c}" stroke-width="2" stroke-dasharray="6 4"/>`);
    const deg = v.psi * 180 / Math.PI;
    out.push(`<g class="aircraft${v.stale ? ' stale' : ''}" id="aircraft-${v.id}" data-vehicle="${v.id}" data-x="${v.x}" data-y="${v.y}" transform="translate(${X(v.y)} ${Y(v.x)})">` +
             `<path d="M0,-10L6,7L0,3L-6,7Z" transform="rotate(${deg.toFixed(1)})" fill="${v.stale ? '#9e9e9e' : c}" stroke="#fff"/>` +
             `<text x="9" y="-6">${v.id}${v.stale ? ' (silent ' + fmt(v.age_s, 0) + ' s)' : ''}</text></g>`);
  }
  svg.innerHTML = out.join('');
}

function spark(e) {
  // 2-sigma semi-major axis over mission time, live and batch, on a log scale.
  const W = 180, H = 48, series = [];
  let t1 = 1, lo = Infinity, hi = -Infinity;
  for (const k of ['live', 'batch']) {
    if (!e[k] || !e[k].history.length) continue;
    const off = (e[k].history_t0_ns - (e.live || e.batch).history_t0_ns) / 1e9;
    const h = e[k].history.map(p => [p[0] + off, Math.log10(Math.max(p[1], 0.1))]);
    for (const p of h) { t1 = Math.max(t1, p[0]); lo = Math.min(lo, p[1]); hi = Math.max(hi, p[1]); }
    series.push([k, h]);
  }
  if (!series.length) return '<svg></svg>';
  if (hi - lo < 0.5) { lo -= 0.25; hi += 0.25; }
  const line = h => h.map(p => (2 + p[0] / t1 * (W - 4)).toFixed(1) + ',' + (H - 2 - (p[1] - lo) / (hi - lo) * (H - 4)).toFixed(1)).join(' ');
  return `<svg viewBox="0 0 ${W} ${H}" aria-label="2-sigma bound over time">` +
    series.map(([k, h]) => `<polyline points="${line(h)}" fill="none" stroke="${k === 'live' ? '#ef6c00' : '#2e7d32'}" stroke-width="1.5"/>`).join('') +
    `<text x="${W - 4}" y="10" text-anchor="end" fill="#888">${fmt(Math.pow(10, hi), 0)} m</text>` +
    `<text x="${W - 4}" y="${H - 3}" text-anchor="end" fill="#888">${fmt(Math.pow(10, lo), 1)} m</text></svg>`;
}

function drawPanels(s) {
  const m = s.links.model;
  document.getElementById('model').textContent = m
    ? `link model (${m.source}, ${m.observations} observations): centre ${fmt(m.center_m)} m, width ${fmt(m.width_m)} m, offset ${fmt(m.offset, 3)}`
    : 'no link model yet';
  const hb = {}, dv = {};
  for (const h of s.links.heartbeats) hb[h.node] = h;
  for (const d of s.delivery) dv[d.vehicle] = d;
  document.querySelector('#links tbody').innerHTML = s.links.routes.map(r => {
    const h = hb[r.vehicle], d = dv[r.vehicle];
    return `<tr data-vehicle="${r.vehicle}"><td>${r.vehicle}</td><td>${r.hops < 0 ? 'none' : r.route.map(esc).join(' &rarr; ')}</td>` +
      `<td class="num">${fmt(r.beta, 2)}</td><td class="num">${fmt(r.direct, 2)}</td>` +
      `<td>${h ? fmt(h.delivery_at_ground, 2) + ' at base, ' + age(h.age_s) + ' ago' : '–'}</td>` +
      `<td>${d ? `${d.held} / ${d.live} / ${d.late} / ${d.missing}` : '–'}</td></tr>`;
  }).join('');
  document.getElementById('emitters').innerHTML = s.emitters.map(e => {
    const row = (k, label) => e[k]
      ? `<div>${label}: (${fmt(e[k].x)}, ${fmt(e[k].y)}) m, 2&sigma; ${fmt(e[k].a, 1)} &times; ${fmt(e[k].b, 1)} m, ${e[k].measurements} measurements${e[k].late ? ` (${e[k].late} late)` : ''}, &kappa; ${fmt(e[k].kappa, 1)} dBm, &alpha; ${fmt(e[k].alpha, 2)}</div>`
      : `<div>${label}: none yet</div>`;
    const prior = s.priors.find(p => p.emitter_id === e.id);
    return `<div class="emitter" data-emitter="${e.id}"><div class="txt"><b>emitter ${e.id}</b>` +
      row('live', 'live (UKF)') + row('batch', 'batch') +
      (prior ? `<div class="small">search prior (${fmt(prior.x)}, ${fmt(prior.y)}) m, &sigma; ${fmt(prior.sigma)} m</div>` : '') +
      `</div>${spark(e)}</div>`;
  }).join('') || '<div class="small">no estimate yet</div>';
  document.getElementById('stale_s').textContent = s.stale_s;
  document.querySelector('#health tbody').innerHTML = s.health.map(h => {
    const cls = h.stale ? 'stale' : (h.state === 'degraded' ? 'degraded' : '');
    const shown = h.moved.slice(0, 8);
    const moved = shown.map(c => `<span class="moved">${esc(c.name)}</span> ${c.value} (${c.delta > 0 ? '+' : ''}${c.delta})`).join(', ') +
      (h.moved.length > shown.length ? ` and ${h.moved.length - shown.length} more` : '');
    return `<tr class="${cls}" data-node="${h.node}" data-service="${esc(h.service)}" data-stale="${h.stale}">` +
      `<td>${h.node}</td><td>${esc(h.service)}</td><td>${h.stale ? 'SILENT' : esc(h.state)}${h.detail ? ': ' + esc(h.detail) : ''}</td>` +
      `<td class="num">${age(h.uptime_s)}</td><td class="num">${h.restarts}</td><td class="num">${fmt(h.rss_mb, 0)} MB</td>` +
      `<td class="counters">${moved}</td><td>${age(h.age_s)} ago</td></tr>`;
  }).join('');
}

function render(s) {
  const t0 = performance.now();
  drawMap(s);
  drawPanels(s);
  const now = Date.now();
  for (const h of s.health) {
    const key = h.node + '/' + h.service;
    if (!h.stale) delete stats.staleSince[key];
    else if (!(key in stats.staleSince)) stats.staleSince[key] = now;
  }
  stats.renderMs = performance.now() - t0;
  stats.frames += 1;
  stats.lastFrame = s.frame;
  if (stats.firstFrameMs === null) stats.firstFrameMs = performance.now();
  if (s.pending_since_ms) {
    // From the console receiving the oldest change in this frame to the page showing it.
    stats.lastLatencyMs = now - s.pending_since_ms;
    stats.maxLatencyMs = Math.max(stats.maxLatencyMs, stats.lastLatencyMs);
    stats.latencies.push(stats.lastLatencyMs);
    if (stats.latencies.length > 200) stats.latencies.shift();
  }
  document.getElementById('stats').textContent =
    `frame ${s.frame} · node ${s.node_id} · change to screen ${fmt(stats.lastLatencyMs)} ms · render ${fmt(stats.renderMs, 1)} ms`;
}

function connect() {
  const es = new EventSource('/events');
  const conn = document.getElementById('conn');
  es.onopen = () => { stats.connected = true; conn.textContent = 'live'; conn.className = 'ok'; };
  es.onerror = () => { stats.connected = false; conn.textContent = 'reconnecting'; conn.className = 'bad'; };
  es.onmessage = ev => {
    try { render(JSON.parse(ev.data)); } catch (err) { console.error(err); }
  };
}
connect();
