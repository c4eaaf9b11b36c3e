// Drives valetctl dashboard in Debian's chromium (headless, through
// puppeteer-core; no browser is downloaded) the way an operator would, and
// checks what issue 18 lists. Run by tests/tools/dashboard_browser_test.cc,
// which starts the lot and, once this exits 0, checks valet-server agrees.
//
// Environment: DASHBOARD_URL, VALET_TOKEN (the operator token typed into the
// page), OUT_DIR (screenshots), CHROMIUM (default /usr/bin/chromium), and
// the scenario: SEND_CAR, SEND_TO, BLOCK, MOVE_CAR, MOVE_TO, READONLY_VERTEX.
// Every wait is on a condition in the page (waitForFunction), never a sleep.
import fs from 'node:fs';
import path from 'node:path';
import puppeteer from 'puppeteer-core';

const env = (name, fallback) => {
  const v = process.env[name] ?? fallback;
  if (v === undefined) throw new Error(`set ${name}`);
  return v;
};
const url = env('DASHBOARD_URL');
const token = env('VALET_TOKEN');
const outDir = env('OUT_DIR');
const chromium = env('CHROMIUM', '/usr/bin/chromium');
const sendCar = env('SEND_CAR');
const sendTo = env('SEND_TO');
const block = env('BLOCK');
const moveCar = env('MOVE_CAR');
const moveTo = env('MOVE_TO');
const readonlyVertex = env('READONLY_VERTEX');
const WAIT = { timeout: 60000, polling: 100 };

if (!fs.existsSync(chromium)) {
  console.error(`FAIL: no browser at ${chromium}: run scripts/install-deps (it installs Debian's chromium)`);
  process.exit(2);
}
fs.mkdirSync(outDir, { recursive: true });

const step = (what) => console.log(`STEP ${what}`);
const shot = async (page, name) => {
  const file = path.join(outDir, name);
  await page.screenshot({ path: file, fullPage: true });
  console.log(`SCREENSHOT ${file}`);
};

// Where the page draws a car (SVG px), or null.
const carAt = (page, car) => page.evaluate((id) => {
  const g = document.querySelector(`#map g.car[data-car="${id}"]`);
  return g ? { x: Number(g.dataset.x), y: Number(g.dataset.y), state: g.dataset.state } : null;
}, car);

async function fill(page, selector, value) {
  await page.$eval(selector, (e) => { e.value = ''; });
  await page.type(selector, value);
}

// Clicks the vertex where a person would: at its centre on the screen. The
// map is redrawn while cars move, so the element clicked may be a newer
// one at the same place; a click that landed between two drawings is
// tried again (the page says which vertex it selected).
async function clickVertex(page, vertex) {
  for (let attempt = 1; ; ++attempt) {
    const at = await page.evaluate((v) => {
      document.getElementById('act-vertex').value = '';
      const c = document.querySelector(`#map circle[data-vertex="${v}"]`);
      c.scrollIntoView({ block: 'center' });
      const r = c.getBoundingClientRect();
      return { x: r.x + r.width / 2, y: r.y + r.height / 2 };
    }, String(vertex));
    await page.mouse.click(at.x, at.y);
    try {
      await page.waitForFunction((v) => document.getElementById('act-vertex').value === v,
        { timeout: 5000, polling: 100 }, String(vertex));
      return;
    } catch (e) {
      if (attempt === 5) throw new Error(`five clicks on vertex ${vertex} did not select it`);
    }
  }
}

async function action(page, name, reason, expect) {
  await fill(page, '#act-reason', reason);
  await page.$eval('#message', (m) => { m.className = ''; m.textContent = ''; });
  await page.click(`button[data-action="${name}"]`);
  await page.waitForFunction(() => {
    const m = document.getElementById('message');
    return m.className === 'done' || m.className === 'error';
  }, WAIT);
  const m = await page.$eval('#message', (e) => ({ kind: e.className, text: e.textContent }));
  console.log(`ACTION ${name}: ${m.kind}: ${m.text}`);
  if (m.kind !== expect) throw new Error(`${name}: expected ${expect}, the page says ${m.kind}: ${m.text}`);
  return m.text;
}

const browser = await puppeteer.launch({
  executablePath: chromium,
  headless: true,
  // CI runs as root, where chromium's sandbox cannot start.
  args: ['--no-sandbox', '--disable-gpu', '--disable-dev-shm-usage'],
});
let failed = false;
try {
  const page = await browser.newPage();
  await page.setViewport({ width: 1500, height: 1100 });
  page.on('pageerror', (e) => { console.error(`PAGE ERROR ${e.message}`); failed = true; });
  await page.goto(url, { waitUntil: 'domcontentloaded' });

  step('the map shows 16 vertices and 3 car markers');
  await page.waitForFunction(() => document.querySelectorAll('#map circle[data-vertex]').length === 16 &&
    document.querySelectorAll('#map g.car').length === 3, WAIT);

  step('the operator enters the token');
  await page.type('#token', token);
  await page.click('#token-set');
  await page.waitForFunction(() => document.body.dataset.mode === 'operator', WAIT);
  await shot(page, '01-lot.png');

  step(`send ${sendCar} to ${sendTo}: its marker moves, then stands on ${sendTo}`);
  const start = await carAt(page, sendCar);
  if (!start) throw new Error(`no marker for ${sendCar}`);
  await page.select('#act-car', sendCar);
  await clickVertex(page, sendTo);
  await action(page, 'send', `browser test: ${sendCar} to ${sendTo}`, 'done');
  // Its position changes over time: three different drawn positions.
  const seen = new Set([`${start.x},${start.y}`]);
  await page.waitForFunction((id, first) => {
    const g = document.querySelector(`#map g.car[data-car="${id}"]`);
    if (!g) return false;
    window.__seen = window.__seen || new Set([first]);
    window.__seen.add(`${g.dataset.x},${g.dataset.y}`);
    return window.__seen.size >= 3;
  }, WAIT, sendCar, [...seen][0]);
  await shot(page, '02-moving.png');
  await page.waitForFunction((id, v) => {
    const g = document.querySelector(`#map g.car[data-car="${id}"]`);
    const c = document.querySelector(`#map circle[data-vertex="${v}"]`);
    if (!g || !c) return false;
    const dx = Number(g.dataset.x) - Number(c.getAttribute('cx'));
    const dy = Number(g.dataset.y) - Number(c.getAttribute('cy'));
    const row = document.querySelector(`#car-table tr[data-car="${id}"]`);
    return Math.hypot(dx, dy) <= Number(c.getAttribute('r')) && row &&
      row.children[1].textContent === 'idle' && row.children[2].textContent === v;
  }, WAIT, sendCar, String(sendTo));
  const end = await carAt(page, sendCar);
  console.log(`MOVED ${sendCar} from ${start.x},${start.y} to ${end.x},${end.y}`);

  step(`block vertex ${block} by clicking it`);
  await page.select('#act-car', '');
  await clickVertex(page, block);
  await action(page, 'block', 'browser test: cones', 'done');
  await page.waitForFunction((v) => {
    const c = document.querySelector(`#map circle[data-vertex="${v}"]`);
    return c && c.dataset.state === 'blocked';
  }, WAIT, String(block));
  await shot(page, '03-blocked.png');

  step(`send ${moveCar} to ${moveTo}, then pause every car while it drives`);
  const before = await carAt(page, moveCar);
  await page.select('#act-car', moveCar);
  await clickVertex(page, moveTo);
  await action(page, 'send', `browser test: ${moveCar} to ${moveTo}`, 'done');
  await page.waitForFunction((id, x, y) => {
    const g = document.querySelector(`#map g.car[data-car="${id}"]`);
    return g && (Number(g.dataset.x) !== x || Number(g.dataset.y) !== y);
  }, WAIT, moveCar, before.x, before.y);
  await page.select('#act-car', '');
  await action(page, 'pause', 'browser test: drill', 'done');
  await page.waitForFunction(() => {
    const rows = [...document.querySelectorAll('#car-table tbody tr')];
    return rows.length === 3 && rows.every((r) => r.children[1].textContent === 'paused');
  }, WAIT);
  // Stopped: the moving car's marker stays put over ten snapshots in a row.
  await page.waitForFunction((id) => {
    const g = document.querySelector(`#map g.car[data-car="${id}"]`);
    const at = document.body.dataset.stateAt;
    if (!g) return false;
    const here = `${g.dataset.x},${g.dataset.y}`;
    const w = window.__still || (window.__still = { here, at, count: 0 });
    if (w.at === at) return false;
    w.at = at;
    w.count = w.here === here ? w.count + 1 : 0;
    w.here = here;
    return w.count >= 10;
  }, { timeout: 60000, polling: 100 }, moveCar);
  const paused = await carAt(page, moveCar);
  console.log(`PAUSED ${moveCar} at ${paused.x},${paused.y}`);
  await shot(page, '04-paused.png');

  step(`the audit search for ${sendCar} returns its rows`);
  await fill(page, '#au-car', sendCar);
  await page.click('#audit-search');
  await page.waitForFunction((id) => {
    const rows = [...document.querySelectorAll('#audit-table tbody tr')];
    return rows.length > 0 && rows.every((r) => r.children[3].textContent === id) &&
      rows.some((r) => r.children[2].textContent === 'grant' &&
                       /^\d+(,\d+)+$/.test(r.children[7].textContent));  // its path column
  }, WAIT, sendCar);
  const rows = await page.$$eval('#audit-table tbody tr', (r) => r.length);
  console.log(`AUDIT ${rows} rows for ${sendCar}`);
  await page.click('#audit-verify');
  await page.waitForFunction(() => document.getElementById('verify').className === 'ok', WAIT);
  await shot(page, '05-audit.png');

  step('a read-only page (no token) says so and shows the server\'s refusal');
  const context = await browser.createBrowserContext();  // a fresh session: no token stored
  const ro = await context.newPage();
  await ro.setViewport({ width: 1500, height: 1100 });
  ro.on('pageerror', (e) => { console.error(`PAGE ERROR ${e.message}`); failed = true; });
  await ro.goto(url, { waitUntil: 'domcontentloaded' });
  await ro.waitForFunction(() => document.body.dataset.mode === 'read-only' &&
    document.getElementById('banner').textContent.startsWith('Read-only') &&
    document.querySelectorAll('#map circle[data-vertex]').length === 16, WAIT);
  await clickVertex(ro, readonlyVertex);
  const refusal = await action(ro, 'block', 'browser test: not allowed', 'error');
  if (!refusal.includes('UNAUTHENTICATED') || !refusal.includes('needs an operator token')) {
    throw new Error(`the refusal does not carry the server's message: ${refusal}`);
  }
  const state = await ro.$eval(`#map circle[data-vertex="${readonlyVertex}"]`, (c) => c.dataset.state);
  if (state !== 'free') throw new Error(`vertex ${readonlyVertex} is ${state} after a refused block`);
  await shot(ro, '06-read-only.png');
  await context.close();
} catch (e) {
  console.error(`FAIL: ${e.stack || e.message}`);
  failed = true;
} finally {
  await browser.close();
}
console.log(failed ? 'RESULT fail' : 'RESULT pass');
process.exit(failed ? 1 : 0);
