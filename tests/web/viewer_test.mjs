// Browser tests of `vertiport view`: real runs are recorded, turned into a page, and the page is
// opened from file:// in Debian's headless Chromium (puppeteer-core, no downloaded browser).
// Usage: node viewer_test.mjs  with VP_BIN (the vertiport binary), VP_NODE_MODULES (where npm
// installed puppeteer-core), VP_SOURCE_DIR (the repository), VP_CHROMIUM (default /usr/bin/chromium)
// and optional VP_SCREENSHOT_DIR (write README screenshots there).
import { execFileSync, spawnSync } from 'node:child_process';
import { createRequire } from 'node:module';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { pathToFileURL } from 'node:url';
import { decodePng } from './png.mjs';

const env = process.env;
const bin = env.VP_BIN, source = env.VP_SOURCE_DIR;
const chromium = env.VP_CHROMIUM || '/usr/bin/chromium';
const puppeteer = createRequire(path.join(path.resolve(env.VP_NODE_MODULES), 'x.js'))('puppeteer-core');
const work = fs.mkdtempSync(path.join(os.tmpdir(), 'vp-viewer-test-'));
const scenario = path.join(source, 'data', 'scenarios', 'paper.yaml');

let passed = 0, failed = 0;
function check(name, ok, detail = '') {
  if (ok) ++passed; else ++failed;
  console.log(`${ok ? 'ok' : 'not ok'} - ${name}${detail ? `: ${detail}` : ''}`);
}
// CPU time (ms) of the browser and all its child processes, from /proc (Linux).
function browserCpuMs() {
  const root = browser.process().pid, stat = new Map();
  for (const d of fs.readdirSync('/proc')) {
    if (!/^\d+$/.test(d)) continue;
    try {
      const f = fs.readFileSync(`/proc/${d}/stat`, 'utf8').split(') ')[1].split(' ');
      stat.set(Number(d), { ppid: Number(f[1]), ticks: Number(f[11]) + Number(f[12]) });
    } catch { /* the process ended */ }
  }
  let ticks = 0;
  for (const [pid, s] of stat) {
    for (let p = pid; p > 1 && stat.has(p); p = stat.get(p).ppid) {
      if (p === root) { ticks += s.ticks; break; }
    }
  }
  return ticks * 10;  // USER_HZ = 100
}
const vp = (...args) => execFileSync(bin, args, { encoding: 'utf8', stdio: ['ignore', 'pipe', 'pipe'] });
const readJsonl = (file) => fs.readFileSync(file, 'utf8').trim().split('\n').map((l) => JSON.parse(l));

// 1. Real data: the same 5 episodes (seed 1) flown by a controller that collides and by one
// that mostly does not, recorded; and an 8-UAV scenario whose episodes run the full 500 steps.
const runs = { straight: path.join(work, 'straight'), potential: path.join(work, 'potential') };
vp('run', '--scenario', scenario, '--controller', 'straight', '--episodes', '5', '--seed', '1', '--out', runs.straight, '--record');
vp('run', '--scenario', scenario, '--controller', 'potential', '--episodes', '5', '--seed', '1', '--out', runs.potential, '--record');
// The same episodes of `straight` under the safety layer with its braking term, which changes
// many commands: its interventions are marked in the replay.
runs.safe = path.join(work, 'straight_safe');
vp('run', '--scenario', scenario, '--controller', 'straight', '--safety', 'ipopt,braking_decel=0.5', '--episodes', '2', '--seed', '1',
  '--out', runs.safe, '--record');
const page1 = path.join(work, 'view.html');
console.log(vp('view', runs.straight, runs.potential, '--out', page1).trim());

// Bad input: one line `error: ...` and exit 2, no page written.
{
  const r = spawnSync(bin, ['view', path.join(work, 'missing'), '--out', path.join(work, 'bad.html')], { encoding: 'utf8' });
  check('view of a directory without summary.json exits 2 with one error line',
    r.status === 2 && /^error: .*summary\.json: cannot open/.test(r.stderr) && r.stderr.trim().split('\n').length === 1
      && !fs.existsSync(path.join(work, 'bad.html')), `status ${r.status}, stderr ${r.stderr.trim()}`);
  const v = spawnSync(bin, ['view', runs.straight, '--out', path.join(work, 'bad.html'), '--viewer', path.join(work, 'none.js')], { encoding: 'utf8' });
  check('view with a missing --viewer bundle exits 2', v.status === 2 && /^error: .*--viewer/.test(v.stderr), v.stderr.trim());
}

const browser = await puppeteer.launch({
  executablePath: chromium,
  headless: true,
  userDataDir: fs.mkdtempSync(path.join(work, 'profile-')),
  args: ['--headless=new', '--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
    '--disable-background-networking', '--disable-component-update', '--disable-sync', '--no-first-run',
    '--window-size=1400,1000'],
  defaultViewport: { width: 1400, height: 1000 },
});

async function openPage(file) {
  const page = await browser.newPage();
  const errors = [], requests = [];
  page.on('console', (m) => { if (m.type() === 'error' || m.type() === 'warn') errors.push(`console.${m.type()}: ${m.text()}`); });
  page.on('pageerror', (e) => errors.push(`pageerror: ${e.message}`));
  page.on('requestfailed', (r) => errors.push(`request failed: ${r.url()}`));
  page.on('request', (r) => { if (!r.url().startsWith('file:') && !r.url().startsWith('data:')) requests.push(r.url()); });
  await page.goto(pathToFileURL(file).href, { waitUntil: 'load' });
  await page.waitForSelector('body[data-ready="1"]', { timeout: 20000 });
  return { page, errors, requests };
}

// Non-background pixels of a screenshot and the pixels that differ between two.
function pixels(png) {
  // Background: the most common colour.
  const hist = new Map();
  for (let i = 0; i < png.data.length; i += 4) {
    const c = (png.data[i] << 16) | (png.data[i + 1] << 8) | png.data[i + 2];
    hist.set(c, (hist.get(c) ?? 0) + 1);
  }
  const mode = [...hist.entries()].reduce((a, b) => (b[1] > a[1] ? b : a))[0];
  const bg = [mode >> 16, (mode >> 8) & 255, mode & 255];
  let fg = 0;
  const colours = new Set();
  for (let i = 0; i < png.data.length; i += 4) {
    const d = Math.abs(png.data[i] - bg[0]) + Math.abs(png.data[i + 1] - bg[1]) + Math.abs(png.data[i + 2] - bg[2]);
    if (d > 24) ++fg;
    if (colours.size < 5000) colours.add((png.data[i] << 16) | (png.data[i + 1] << 8) | png.data[i + 2]);
  }
  return { fg: fg / (png.width * png.height), colours: colours.size };
}
function differing(a, b) {
  let n = 0;
  for (let i = 0; i < a.data.length; i += 4) {
    if (Math.abs(a.data[i] - b.data[i]) + Math.abs(a.data[i + 1] - b.data[i + 1]) + Math.abs(a.data[i + 2] - b.data[i + 2]) > 24) ++n;
  }
  return n;
}

try {
  const { page, errors, requests } = await openPage(page1);
  const summaries = [runs.straight, runs.potential].map((d) => JSON.parse(fs.readFileSync(path.join(d, 'summary.json'), 'utf8')));

  // 2. The table shows summary.json's numbers (same rounding as `vertiport report`).
  const rows = await page.$$eval('#h2h tbody tr[data-run]', (trs) => trs.map((tr) =>
    Object.fromEntries([...tr.querySelectorAll('td[data-field]')].map((td) => [td.dataset.field, td.textContent]))));
  const pct = (x) => (100 * x).toFixed(1);
  const rate = (r) => `${pct(r.rate)} [${pct(r.ci95[0])}, ${pct(r.ci95[1])}]`;
  summaries.forEach((s, i) => {
    const expected = {
      controller: s.controller, safety: s.safety, uav_missions: String(s.uav_missions),
      success: rate(s.rates.success), collision: rate(s.rates.collision), uav_uav: pct(s.rates.uav_uav.rate),
      uav_structure: pct(s.rates.uav_structure.rate), uav_nce: pct(s.rates.uav_nce.rate), timeout: pct(s.rates.timeout.rate),
      arrival: `${s.arrival_time_s.mean.toFixed(1)} ± ${s.arrival_time_s.std.toFixed(1)}`, median: s.arrival_time_s.median.toFixed(1),
      p5_p95: `${s.arrival_time_s.p5.toFixed(1)}-${s.arrival_time_s.p95.toFixed(1)}`, wall: s.wall_time_s.toFixed(1),
    };
    const bad = Object.entries(expected).filter(([k, v]) => rows[i]?.[k] !== v).map(([k, v]) => `${k}: page ${rows[i]?.[k]} != ${v}`);
    check(`table row ${i} (${s.controller}) equals summary.json`, rows.length === 2 && bad.length === 0, bad.join('; '));
  });
  const hover = await page.$eval('#h2h tbody tr[data-run="0"] td[data-field="collision"]', (td) => td.title);
  const c0 = summaries[0].rates.collision;
  check('hovering a rate gives its count and Wilson interval',
    hover.includes(`${c0.count} / ${summaries[0].uav_missions}`) && hover.includes(`[${pct(c0.ci95[0])}, ${pct(c0.ci95[1])}]`), hover);

  // 3. The 3D canvas draws and changes when the replay advances.
  await page.evaluate(() => window.vpTest.open(0, 0, 1));
  await page.evaluate(() => window.vpTest.setStep(0));
  const canvas = await page.$('#replay canvas');
  const shot0 = decodePng(Buffer.from(await canvas.screenshot({ type: 'png' })));
  await page.evaluate(() => window.vpTest.setStep(25));
  const shot1 = decodePng(Buffer.from(await canvas.screenshot({ type: 'png' })));
  const p0 = pixels(shot0), diff = differing(shot0, shot1);
  check('the 3D canvas is not blank', p0.fg > 0.02 && p0.colours > 50,
    `${(100 * p0.fg).toFixed(1)} % non-background pixels, ${p0.colours} colours`);
  check('the canvas changes when the replay advances (step 0 -> 25)', diff > 30, `${diff} pixels differ`);

  // 4. Scrubbing to record t puts every UAV where the JSONL record t has it (0.1 mm embedding).
  for (const [pane, dir] of [[0, runs.straight], [1, runs.potential]]) {
    const records = readJsonl(path.join(dir, 'trajectories', 'episode_0000.jsonl')).slice(1);
    let worst = 0, checked = 0;
    const steps = [0, 1, 7, Math.floor(records.length / 2), records.length - 1];
    for (const t of steps) {
      // Through the slider, as a user scrubs.
      await page.$eval('#scrub', (s, v) => { s.value = String(v); s.dispatchEvent(new Event('input')); }, t);
      const drawn = await page.evaluate((k) => window.vpTest.uavPositions(k), pane);
      const r = records[t];
      if (r.t !== t) throw new Error(`record ${t} has t = ${r.t}`);
      r.uavs.forEach((u, i) => {
        for (let k = 0; k < 3; ++k) worst = Math.max(worst, Math.abs(drawn[i][k] - u.p[k]));
        ++checked;
      });
    }
    check(`scrubbing places each UAV of pane ${pane} at its JSONL position`, checked === steps.length * 6 && worst <= 5.0001e-5,
      `${checked} UAV positions at steps ${steps.join(',')}, worst error ${worst.toExponential(2)} m`);
  }

  // 5. A failure link jumps to the step where the failure is first seen in the JSONL.
  const link = await page.$('#failure-list a');
  check('the failure list has a link', !!link);
  if (link) {
    const [run, ep] = await link.evaluate((a) => [Number(a.dataset.run), Number(a.dataset.episode)]);
    await page.evaluate(() => window.vpTest.open(1, 1, -1));  // somewhere else first
    await link.click();
    await page.waitForFunction((r, e) => { const s = window.vpTest.state(); return s.run === r && s.episode === e; }, { timeout: 5000 }, run, ep);
    const state = await page.evaluate(() => window.vpTest.state());
    const dir = [runs.straight, runs.potential][run];
    const recs = readJsonl(path.join(dir, 'trajectories', `episode_${String(ep).padStart(4, '0')}.jsonl`)).slice(1);
    let expected = -1;
    for (let t = 0; t < recs.length && expected < 0; ++t) {
      const failedNow = recs[t].uavs.some((u) => u.status === 'collision' || u.status === 'timeout');
      const exitBefore = t > 0 && recs[t - 1].events.some((e) => e.type === 'boundary');
      if (failedNow || exitBefore) expected = t;
    }
    const csv = fs.readFileSync(path.join(dir, 'episodes.csv'), 'utf8').trim().split('\n').slice(1).map((l) => l.split(','));
    const failedInCsv = csv.some((c) => Number(c[0]) === ep && (c[3] !== 'success' || Number(c[6]) > 0));
    check('a failure link opens its episode at the first failure step', failedInCsv && expected >= 0 && state.t === expected
      && state.panes >= 1, `run ${run} episode ${ep}: page at t = ${state.t}, JSONL first failure at t = ${expected}`);
    const statuses = await page.evaluate(() => window.vpTest.statuses(0));
    const fromFile = recs[expected].uavs.map((u) => u.status);
    check('the statuses shown at that step are the JSONL ones', JSON.stringify(statuses) === JSON.stringify(fromFile),
      `${statuses} vs ${fromFile}`);
  }

  // 6. Play advances the timeline (at 1x, 10 steps per second of wall time).
  await page.bringToFront();
  const t0 = Date.now();
  await page.evaluate(() => { window.vpTest.setStep(0); window.vpTest.play(); });
  const advanced = await page.waitForFunction(() => window.vpTest.state().t >= 5, { timeout: 5000 }).then(() => true, () => false);
  const elapsed = (Date.now() - t0) / 1000;
  const played = await page.evaluate(() => { const s = window.vpTest.state(); window.vpTest.pause(); return s.t; });
  check('play advances the replay', advanced, `t = ${played} after ${elapsed.toFixed(2)} s at 1x`);

  check('no console errors or page errors', errors.length === 0, errors.join(' | '));
  check('no network requests (everything inlined)', requests.length === 0, requests.join(' '));

  if (env.VP_SCREENSHOT_DIR) {
    fs.mkdirSync(env.VP_SCREENSHOT_DIR, { recursive: true });
    await page.evaluate(() => window.scrollTo(0, 0));
    await page.screenshot({ path: path.join(env.VP_SCREENSHOT_DIR, 'view_report.png'), clip: { x: 0, y: 0, width: 1400, height: 1000 } });
    const link2 = await page.$('#failure-list a');
    await link2.click();
    await new Promise((r) => setTimeout(r, 300));
    await (await page.$('#replay')).screenshot({ path: path.join(env.VP_SCREENSHOT_DIR, 'view_replay.png') });
  }
  await page.close();

  // 7. The safety layer's interventions: a page of the safe run next to the plain one; at every
  // checked step the halos drawn are the UAV records with a "safety" object, the timeline has
  // one tick per step with one, the event list counts them; the run without the layer has none.
  {
    const page2 = path.join(work, 'safety.html');
    vp('view', runs.safe, runs.straight, '--out', page2, '--replays', '0');
    const { page: p, errors: e } = await openPage(page2);
    await p.evaluate(() => window.vpTest.open(0, 0, 1));
    const recs = readJsonl(path.join(runs.safe, 'trajectories', 'episode_0000.jsonl')).slice(1);
    const expected = (r) => r.uavs.map((u) => (u.safety ? (u.safety.fallback ? 'fallback' : 'changed') : null));
    const withMarks = recs.filter((r) => r.uavs.some((u) => u.safety)).map((r) => r.t);
    const total = recs.reduce((n, r) => n + r.uavs.filter((u) => u.safety).length, 0);
    const without = recs.map((r) => r.t).filter((t) => !withMarks.includes(t));
    const steps = [...new Set([withMarks[0], withMarks[Math.floor(withMarks.length / 2)], withMarks.at(-1),
      without[0], without.at(-1)].filter((t) => t !== undefined))];
    let bad = [], marked = 0;
    for (const t of steps) {
      await p.$eval('#scrub', (sl, v) => { sl.value = String(v); sl.dispatchEvent(new Event('input')); }, t);
      const drawn = await p.evaluate(() => window.vpTest.interventions(0));
      marked += drawn.filter((x) => x).length;
      if (JSON.stringify(drawn) !== JSON.stringify(expected(recs[t]))) bad.push(`t = ${t}: page ${JSON.stringify(drawn)}, JSONL ${JSON.stringify(expected(recs[t]))}`);
      const other = await p.evaluate(() => window.vpTest.interventions(1));
      if (other.some((x) => x)) bad.push(`t = ${t}: the run without the layer shows marks ${JSON.stringify(other)}`);
    }
    check('the replay marks the safety layer\'s interventions at the JSONL\'s steps', withMarks.length > 0 && marked > 0
      && bad.length === 0, `${total} UAV steps with "safety" at ${withMarks.length} of ${recs.length} records; checked steps ${steps.join(',')}`
      + (bad.length ? `; ${bad.join('; ')}` : ''));
    const ticks = await p.evaluate(() => [window.vpTest.interventionTicks(0), window.vpTest.interventionTicks(1)]);
    check('the timeline has one intervention tick per step with one', ticks[0] === withMarks.length && ticks[1] === 0,
      `ticks ${ticks[0]} (JSONL ${withMarks.length}) and ${ticks[1]} for the run without the layer`);
    const counts = await p.evaluate(() => [window.vpTest.interventionCount(0), window.vpTest.interventionCount(1)]);
    check('the event list counts the interventions', counts[0].startsWith(`safety layer: ${total} UAV steps`)
      && counts[1].includes('no command changed'), counts.join(' | '));
    const legend = await p.$eval('.legend', (l) => l.textContent);
    check('the legend explains the marks', legend.includes('safety layer changed the command') && legend.includes('fallback'), legend);
    check('the safety page has no console errors', e.length === 0, e.join(' | '));
    await p.close();
  }

  // 8. Load time: a page holding one 500-step episode of 8 UAVs. The paper scenario with 8 UAVs
  // and v_max 0.05 m/s: no mission can end before the 500-step horizon, so the episode is full.
  {
    const text = fs.readFileSync(scenario, 'utf8');
    const slow = text.replace('vertiport: ../vertiport.yaml', `vertiport: ${path.join(source, 'data', 'vertiport.yaml')}`)
      .replace(/^(\s+)count: 6/m, '$1count: 8').replace(/^(\s+)v_max: 1\.0/m, '$1v_max: 0.05');
    const big = { scenario: path.join(work, 'slow8.yaml'), controller: 'potential', episode: 0, seed: 1 };
    fs.writeFileSync(big.scenario, slow);
    const out = path.join(work, 'big');
    vp('run', '--scenario', big.scenario, '--controller', big.controller, '--episodes', String(big.episode + 1), '--seed', String(big.seed),
      '--out', out, '--record');
    const recs = readJsonl(path.join(out, 'trajectories', `episode_${String(big.episode).padStart(4, '0')}.jsonl`));
    const bigPage = path.join(work, 'big.html');
    vp('view', out, '--out', bigPage, '--replays', String(big.episode));
    const sizeMb = fs.statSync(bigPage).size / 1048576;
    const times = [], cpu = [];
    const load = os.loadavg()[0];
    for (let k = 0; k < 5; ++k) {
      const before = browserCpuMs();
      const { page: p, errors: e } = await openPage(bigPage);
      // From navigation start until the table, the figures and the first replay frame are shown,
      // as the page measures it; and the CPU time the browser's processes spent meanwhile.
      times.push(await p.evaluate(() => window.vpTest.readyMs));
      cpu.push(browserCpuMs() - before);
      if (e.length) check('big page loads without errors', false, e.join(' | '));
      await p.close();
    }
    const median = (a) => [...a].sort((x, y) => x - y)[Math.floor(a.length / 2)];
    const detail = `median ${median(times).toFixed(0)} ms wall of 5 loads (${times.map((t) => t.toFixed(0)).join(', ')} ms), `
      + `median ${median(cpu).toFixed(0)} ms CPU of the browser, load average ${load.toFixed(1)} on ${os.cpus().length} cores, `
      + `page ${sizeMb.toFixed(2)} MB`;
    const full = recs.length - 2 >= 500 && recs[0].missions.length === 8;
    // The target is 1 s; with SwiftShader's software WebGL the first frame alone costs a good part
    // of it, so the check that can fail is a regression bound (2.5 s) and the target is reported.
    console.log(`note - 1 s load-time target ${median(times) < 1000 ? 'met' : 'NOT met'}: ${detail}`);
    check(`the load-time page holds a ${recs.length - 2}-step episode of 8 UAVs`, full);
    if (load > os.cpus().length + 0.5) {
      // Wall time on a machine busy with other work says little; say so rather than pass or fail.
      console.log('note - load-time bound not judged: the machine is overloaded');
    } else {
      check('the load-time page loads in under 2.5 s (regression bound)', median(times) < 2500, detail);
    }
  }
} finally {
  await browser.close();
  if (!env.VP_KEEP) fs.rmSync(work, { recursive: true, force: true });
}
console.log(`${passed} passed, ${failed} failed`);
process.exit(failed ? 1 : 0);
