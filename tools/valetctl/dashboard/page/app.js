// The Valet dashboard's page: plain JavaScript, no build step, no CDN.
// Everything it shows comes from valetctl dashboard's JSON API and its
// server-sent events (/api/events: "state" 5 times a second, "event" for
// every WatchEvents event, "feed" when the event stream connects or fails).
'use strict';

const $ = (id) => document.getElementById(id);
const session = { csrf: '', needsToken: null, note: '' };
const TOKEN_KEY = 'valet-operator-token';
let replaying = false;     // the map shows the past; live states do not redraw it
let selectedVertex = null;
let lastState = null;
let firstAuditMs = null;
let auditNextAfter = null;
let auditQuery = null;

// ---- small helpers
function el(tag, attrs, ...children) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs || {})) {
    if (k === 'class') e.className = v; else e.setAttribute(k, v);
  }
  for (const c of children) e.append(c instanceof Node ? c : c === null || c === undefined ? '' : String(c));
  return e;
}
function text(v) { return v === null || v === undefined ? '–' : Array.isArray(v) ? v.join(',') : String(v); }
function token() { return sessionStorage.getItem(TOKEN_KEY) || ''; }
function say(kind, message) {
  const m = $('message');
  m.className = kind;
  m.textContent = message;
}
async function getJson(url) {
  const res = await fetch(url, { headers: { Accept: 'application/json' } });
  const body = await res.json().catch(() => ({ error: 'the dashboard answered ' + res.status + ' without JSON' }));
  if (!res.ok) throw new Error(body.error || ('HTTP ' + res.status));
  return body;
}

// ---- session and the read-only mode
function showMode() {
  const mode = $('mode');
  const banner = $('banner');
  if (token()) {
    mode.textContent = 'operator';
    mode.className = 'pill ok';
    banner.textContent = '';
  } else if (session.needsToken === false) {
    mode.textContent = 'open server';
    mode.className = 'pill';
    banner.textContent = session.note;
  } else {
    mode.textContent = 'read-only';
    mode.className = 'pill readonly';
    banner.textContent = 'Read-only: no operator token entered. ' + session.note +
      '; valet-server refuses each action with its message. Enter the token above to act.';
  }
  document.body.dataset.mode = mode.textContent;
}
async function loadSession() {
  const s = await getJson('/api/session');
  session.csrf = s.csrf;
  session.needsToken = s.server_needs_token;
  session.note = s.note;
  showMode();
}

// ---- actions
const NEEDS = {
  send: ['car', 'vertex', 'reason'], resync: ['car', 'vertex', 'reason'], pause: ['car?', 'reason'], resume: ['car?', 'reason'],
  block: ['vertex', 'reason'], unblock: ['vertex', 'reason'], release: ['vertex', 'reason'],
  dropoff: ['car'], pickup: ['car?'], shutdown: ['reason'],
};
async function act(name) {
  const body = {};
  const car = $('act-car').value;
  const vertex = $('act-vertex').value;
  const reason = $('act-reason').value.trim();
  for (const need of NEEDS[name]) {
    if (need.startsWith('car') && car) body.car = car;
    if (need === 'vertex' && vertex !== '') body.vertex = Number(vertex);
    if (need === 'reason') body.reason = reason;
  }
  if (name === 'shutdown' && !confirm('Ordered shutdown of the whole lot: valet-server stops once every car is at rest. Go on?')) return;
  const headers = { 'Content-Type': 'application/json', 'X-Valet-Csrf': session.csrf };
  if (token()) headers['X-Valet-Operator-Token'] = token();
  say('', name + '…');
  try {
    const res = await fetch('/api/actions/' + name, { method: 'POST', headers, body: JSON.stringify(body) });
    const reply = await res.json().catch(() => ({ error: 'the dashboard answered ' + res.status + ' without JSON' }));
    if (!res.ok) { say('error', name + ' refused: ' + reply.error); return; }
    say('done', name + ': ' + describe(name, reply));
  } catch (e) {
    say('error', name + ' failed: ' + e.message + ' (is valetctl dashboard still running?)');
  }
}
function describe(name, r) {
  switch (name) {
    case 'send': return r.car + ' → ' + r.target + ': ' + r.outcome +
      (r.grant ? ' (grant ' + r.grant + ', path ' + r.path.join(',') + ')' : ' for ' + r.waiting_for.join('; '));
    case 'resync': return r.car + ' resynced on ' + r.vertex + ' (pose ' + r.distance.toFixed(2) +
      ' from its centre; released ' + (r.released.join(',') || 'nothing') + ')';
    case 'pause': return 'paused ' + (r.paused.join(', ') || 'no connected car');
    case 'resume': return 'resumed ' + (r.resumed.join(', ') || 'no connected car');
    case 'block': return 'vertex ' + r.vertex + ' blocked';
    case 'unblock': return 'vertex ' + r.vertex + ' back in service';
    case 'release': return 'vertex ' + r.vertex + ' released (was ' + r.was_holder + ')';
    case 'dropoff': return r.car + ': ' + r.decision + (r.target ? ' → ' + r.target : '');
    case 'pickup': return r.queued ? 'pick-up ' + r.pickup + ' queued at position ' + r.position
      : 'pick-up ' + r.pickup + ': ' + r.car + ' → ' + r.pickup_vertex;
    case 'shutdown': return r.cars_told + ' cars told; stopping: ' + (r.stopping.join(', ') || 'none') + '; deadline ' + r.deadline;
    default: return JSON.stringify(r);
  }
}

// ---- the map
let shownSvg = '';
function showSvg(svg) {
  if (svg === shownSvg) return;  // nothing moved: keep the elements (and a click on them)
  shownSvg = svg;
  $('map').innerHTML = svg.replace(/^<\?xml[^>]*>\s*/, '');
  if (selectedVertex !== null) {
    const c = $('map').querySelector('circle[data-vertex="' + selectedVertex + '"]');
    if (c) c.classList.add('selected');
  }
}
function onMapClick(ev) {
  const circle = ev.target.closest('circle[data-vertex]');
  if (!circle) return;
  selectedVertex = circle.dataset.vertex;
  $('act-vertex').value = selectedVertex;
  for (const c of $('map').querySelectorAll('circle.selected')) c.classList.remove('selected');
  circle.classList.add('selected');
  say('', 'vertex ' + selectedVertex + ' (' + circle.dataset.state + ') selected: block, unblock, release, or send the car chosen above there');
}

// ---- live state
function onState(s) {
  if (s.error) {
    $('feed-status').textContent = 'server: ' + s.error;
    $('feed-status').className = 'pill bad';
    return;
  }
  lastState = s;
  $('lot-name').textContent = s.lot;
  if (!replaying) {
    showSvg(s.svg);
    $('map-when').textContent = 'live, ' + new Date(s.at_ms).toLocaleTimeString();
  }
  document.body.dataset.stateAt = s.at_ms;
  showCars(s.cars);
  sample(s);
}
function showCars(cars) {
  const tbody = $('car-table').querySelector('tbody');
  tbody.replaceChildren(...cars.map((c) => {
    const tr = el('tr', { 'data-car': c.car, class: c.stale ? 'stale' : '' },
      el('td', {}, c.car), el('td', {}, c.state + (c.stale ? ' (stale)' : '')), el('td', {}, text(c.vertex)),
      el('td', {}, c.battery === null ? '–' : Math.round(c.battery * 100) + '%'),
      el('td', {}, text(c.ahead)), el('td', {}, c.stalled ? 'stalled: ' + c.stalled : text(c.waits_for)));
    return tr;
  }));
  const select = $('act-car');
  const chosen = select.value;
  const ids = cars.filter((c) => c.state !== 'left').map((c) => c.car);
  const have = [...select.options].slice(1).map((o) => o.value);
  if (ids.join() !== have.join()) {
    select.replaceChildren(el('option', { value: '' }, 'all cars'), ...ids.map((id) => el('option', { value: id }, id)));
    select.value = ids.includes(chosen) ? chosen : '';
  }
}

// ---- events
const MAX_EVENTS = 500;
function onEvent(e) {
  const li = el('li', {}, [e.at, e.kind, e.car ? 'car=' + text(e.car) : '', e.vertex !== null ? 'vertex=' + e.vertex : '', e.detail || ''].filter(Boolean).join('  '));
  li.dataset.car = Array.isArray(e.car) ? e.car.join(' ') : (e.car || '');
  li.dataset.vertex = e.vertex === null || e.vertex === undefined ? '' : String(e.vertex);
  li.dataset.kind = e.kind;
  const level = /level=([A-Z_]+)/.exec(e.detail || '');
  if (e.kind === 'exception' || level) {
    li.classList.add('exception');
    if (level) li.classList.add('level-' + level[1].toLowerCase());
  }
  filterOne(li);
  const list = $('events');
  list.prepend(li);
  while (list.children.length > MAX_EVENTS) list.lastChild.remove();
  countMission(e);
}
function filterOne(li) {
  const car = $('ev-car').value.trim();
  const vertex = $('ev-vertex').value.trim();
  const kind = $('ev-kind').value.trim();
  const hide = (car && !li.dataset.car.split(' ').includes(car)) ||
    (vertex && li.dataset.vertex !== vertex) || (kind && li.dataset.kind !== kind) ||
    ($('ev-exceptions').checked && !li.classList.contains('exception'));
  li.classList.toggle('hidden', Boolean(hide));
}
function refilter() { for (const li of $('events').children) filterOne(li); }

// ---- numbers: small SVG charts of the last minute
const HISTORY = 300;  // 60 s at 5 a second
const series = { moving: [], grants: [], waiting: [], latency: [] };
const requestAt = new Map();  // request id → when the server took it (ms)
const missions = [];          // mission_done times (ms), the last hour
function push(list, v) { list.push(v); if (list.length > HISTORY) list.shift(); }
function sample(s) {
  const by = s.cars_by_state || {};
  push(series.moving, by.driving || 0);
  push(series.grants, s.stats.active_grants);
  push(series.waiting, s.stats.waiting_requests);
  drawNumbers(s);
}
function countMission(e) {
  if (e.request && e.kind === 'request') requestAt.set(e.request, e.at_ms);
  if (e.request && e.kind === 'grant' && requestAt.has(e.request)) {
    push(series.latency, e.at_ms - requestAt.get(e.request));
    requestAt.delete(e.request);
  }
  if (e.kind === 'mission_done') missions.push(e.at_ms);
}
function spark(values) {
  const w = 200, h = 40;
  const max = Math.max(1, ...values);
  const pts = values.map((v, i) => (i * w / Math.max(1, HISTORY - 1)).toFixed(1) + ',' + (h - 2 - v / max * (h - 4)).toFixed(1)).join(' ');
  return '<svg viewBox="0 0 ' + w + ' ' + h + '" preserveAspectRatio="none"><polyline fill="none" stroke="#1e88e5" stroke-width="1.5" points="' + pts + '"/></svg>';
}
function chart(id, label, value, values) {
  let c = $(id);
  if (!c) {
    c = el('div', { class: 'chart', id });
    $('numbers').append(c);
  }
  c.innerHTML = '<div class="label"></div><div class="value"></div>' + (values ? spark(values) : '');
  c.querySelector('.label').textContent = label;
  c.querySelector('.value').textContent = value;
}
function drawNumbers(s) {
  const by = s.cars_by_state || {};
  chart('n-cars', 'cars by state', Object.entries(by).map(([k, v]) => k + ' ' + v).join(', ') || 'none', series.moving);
  chart('n-grants', 'active grants', s.stats.active_grants, series.grants);
  chart('n-waiting', 'waiting requests', s.stats.waiting_requests, series.waiting);
  const hourAgo = Date.now() - 3600e3;
  while (missions.length && missions[0] < hourAgo) missions.shift();
  chart('n-missions', 'missions done, last hour', missions.length, null);
  const lat = series.latency;
  const sorted = [...lat].sort((a, b) => a - b);
  chart('n-latency', 'grant latency (request → grant), median of last ' + lat.length,
    lat.length ? sorted[Math.floor(sorted.length / 2)] + ' ms' : '–', lat);
}

// ---- audit review
function auditParams(after) {
  const q = new URLSearchParams();
  const add = (k, id) => { const v = $(id).value.trim(); if (v) q.set(k, v); };
  add('car', 'au-car'); add('vertex', 'au-vertex'); add('kind', 'au-kind');
  add('since', 'au-since'); add('until', 'au-until');
  if (after !== null) q.set('after_seq', after); else add('after_seq', 'au-after');
  q.set('limit', '100');
  return q;
}
async function searchAudit(after) {
  auditQuery = auditParams(after);
  try {
    const r = await getJson('/api/audit?' + auditQuery);
    const tbody = $('audit-table').querySelector('tbody');
    const rows = r.rows.map((a) => el('tr', { 'data-seq': a.seq },
      el('td', {}, a.seq), el('td', {}, a.at), el('td', {}, a.kind), el('td', {}, text(a.car)),
      el('td', {}, text(a.vertex)), el('td', {}, text(a.grant)), el('td', {}, text(a.request)),
      el('td', {}, text(a.path)), el('td', {}, a.detail)));
    if (after === null) tbody.replaceChildren(...rows); else tbody.append(...rows);
    auditNextAfter = r.next_after_seq;
    $('audit-more').disabled = auditNextAfter === null;
    say('done', 'audit: ' + tbody.children.length + ' rows' + (auditNextAfter === null ? '' : ' (more: next page)'));
  } catch (e) {
    say('error', 'audit search refused: ' + e.message);
  }
}
async function verify() {
  const v = $('verify');
  v.className = '';
  v.textContent = 'verifying…';
  try {
    const r = await getJson('/api/verify');
    v.className = r.ok ? 'ok' : 'bad';
    if (r.ok) {
      v.textContent = 'audit log OK: ' + r.rows + ' rows, chain intact, replay clean, holds match (through seq ' + r.last_seq + ')';
    } else {
      const first = r.first_bad_row;
      v.textContent = 'audit log BAD from seq ' + r.first_bad_seq + ': ' +
        (r.chain_break || (r.violations[0] && r.violations[0].what) || r.holds_mismatch.join('; ')) +
        (first ? ' — row ' + first.seq + ' ' + first.kind + ' ' + first.detail : '');
    }
  } catch (e) {
    v.className = 'bad';
    v.textContent = 'verify refused: ' + e.message;
  }
}

// ---- replay: the map as the audit log says it was
async function initReplay() {
  try {
    const r = await getJson('/api/audit?limit=1');
    if (r.rows.length) firstAuditMs = Date.parse(r.rows[0].at);
  } catch (e) { /* the slider stays live; the error shows on first use */ }
}
let replayTimer = null;
function onReplayInput() {
  const pos = Number($('replay-at').value);
  if (pos >= 1000 || firstAuditMs === null) { goLive(); return; }
  const at = Math.round(firstAuditMs + (Date.now() - firstAuditMs) * pos / 1000);
  replaying = true;
  $('replay-text').textContent = new Date(at).toLocaleString();
  clearTimeout(replayTimer);
  replayTimer = setTimeout(async () => {
    try {
      const m = await getJson('/api/map?at_ms=' + at);
      if (!replaying) return;
      showSvg(m.svg);
      $('map-when').textContent = m.when + (m.violation ? ' — ' + m.violation : '');
    } catch (e) {
      say('error', 'replay refused: ' + e.message);
    }
  }, 150);
}
function goLive() {
  replaying = false;
  $('replay-at').value = 1000;
  $('replay-text').textContent = 'live';
  if (lastState) showSvg(lastState.svg);
  $('map-when').textContent = 'live';
}

// ---- wiring
function connect() {
  const es = new EventSource('/api/events');
  es.addEventListener('state', (m) => onState(JSON.parse(m.data)));
  es.addEventListener('event', (m) => onEvent(JSON.parse(m.data)));
  es.addEventListener('feed', (m) => {
    const f = JSON.parse(m.data);
    $('feed-status').textContent = f.ok ? 'live' : 'events: ' + f.error;
    $('feed-status').className = 'pill ' + (f.ok ? 'ok' : 'bad');
  });
  es.onerror = () => {
    $('feed-status').textContent = 'dashboard unreachable; retrying';
    $('feed-status').className = 'pill bad';
  };
}
window.addEventListener('DOMContentLoaded', async () => {
  $('map').addEventListener('click', onMapClick);
  for (const b of document.querySelectorAll('[data-action]')) b.addEventListener('click', () => act(b.dataset.action));
  $('token-form').addEventListener('submit', (ev) => {
    ev.preventDefault();
    const t = $('token').value.trim();
    if (t) sessionStorage.setItem(TOKEN_KEY, t);
    $('token').value = '';
    showMode();
  });
  $('token-clear').addEventListener('click', () => { sessionStorage.removeItem(TOKEN_KEY); showMode(); });
  for (const id of ['ev-car', 'ev-vertex', 'ev-kind', 'ev-exceptions']) $(id).addEventListener('input', refilter);
  $('audit-form').addEventListener('submit', (ev) => { ev.preventDefault(); searchAudit(null); });
  $('audit-more').addEventListener('click', () => searchAudit(auditNextAfter));
  $('audit-verify').addEventListener('click', verify);
  $('replay-at').addEventListener('input', onReplayInput);
  $('replay-live').addEventListener('click', goLive);
  try {
    await loadSession();
  } catch (e) {
    say('error', 'session: ' + e.message);
  }
  connect();
  initReplay();
});
