// Entry of the viewer bundle that `vertiport view` inlines into its HTML page. The data are in
// <script type="application/json"> blocks of the same page: #vp-data (runs, summaries, missions)
// and one .vp-episode block per embedded replay, parsed only when the episode is opened.
import { CSS } from './style.js';
import { buildTable, buildFigures, failureList, runLabel, el } from './report.js';
import { Replay, COLOURS, eventRecord, statusAt, interventionsByStep } from './replay.js';

const hex = (c) => `#${c.toString(16).padStart(6, '0')}`;

performance.mark('vp-start');  // the bundle's libraries are evaluated
const data = JSON.parse(document.getElementById('vp-data').textContent);
const episodeBlocks = new Map();
for (const s of document.querySelectorAll('script.vp-episode')) {
  episodeBlocks.set(`${s.dataset.run}:${s.dataset.episode}`, s);
}
const episodeCache = new Map();
function episode(run, ep) {
  const key = `${run}:${ep}`;
  if (!episodeCache.has(key)) {
    const block = episodeBlocks.get(key);
    episodeCache.set(key, block ? JSON.parse(block.textContent) : null);
  }
  return episodeCache.get(key);
}
const embedded = (run, ep) => episodeBlocks.has(`${run}:${ep}`);
const failures = failureList(data);
const failedIn = new Set(failures.map((f) => `${f.run}:${f.episode}`));
/** The record at which an episode's first failure is seen (collision or timeout status, boundary exit). */
function failureMoment(ep) {
  let best = Infinity;
  for (const [t, , status] of ep.status) if (status === 'collision' || status === 'timeout') best = Math.min(best, t);
  for (const ev of ep.events) if (ev[1] === 'boundary' || ev[1] === 'collision') best = Math.min(best, eventRecord(ep, ev));
  return Number.isFinite(best) ? best : 0;
}

document.head.append(el('style', { text: CSS }));
const header = el('header', {}, el('h1', { text: data.title }),
  el('nav', {}, el('a', { href: '#table', text: 'table' }), el('a', { href: '#figures', text: 'figures' }),
    el('a', { href: '#failures', text: 'failures' }), el('a', { href: '#replay', text: 'replay' })));
const main = el('main');
document.body.append(header, main);

// Head-to-head table.
main.append(el('section', { id: 'table' }, el('h2', { text: 'Head to head' }), el('div', { class: 'scroll' }, buildTable(data)),
  el('div', { class: 'note', text: 'Rates are fractions of UAV missions; hover a cell for counts and the 95 % Wilson '
    + 'interval. Arrival time over successful missions only. The paper rows are for reference.' })));

performance.mark('vp-table');
// Figures.
const figures = buildFigures(data);
main.append(el('section', { id: 'figures' }, el('h2', { text: 'Figures' }), figures.box));

// Episodes with failures.
const failBox = el('div', { class: 'failures', id: 'failure-list' });
for (const f of failures) {
  const line = el('div');
  const label = `${runLabel(data.runs[f.run])} · episode ${f.episode}`;
  if (embedded(f.run, f.episode)) {
    const a = el('a', { href: `#replay/${f.run}/${f.episode}/m`, text: label, 'data-run': f.run, 'data-episode': f.episode });
    // Handled here too: clicking the link of the hash already in the address fires no hashchange.
    a.addEventListener('click', (e) => {
      e.preventDefault();
      history.replaceState(null, '', a.getAttribute('href'));
      onHash();
    });
    line.append(a);
  } else {
    line.append(el('span', { text: label, title: 'not embedded: not recorded (`run --record`) or over the size limit' }));
  }
  line.append(`: ${f.items.join('; ')}`);
  failBox.append(line);
}
const leftOut = data.left_out.length
  ? ` ${data.left_out.length} recorded replays were left out: over the ${data.replay_budget_mb} MB budget (--max-replay-mb).` : '';
main.append(el('section', { id: 'failures' }, el('h2', { text: `Episodes with failures (${failures.length})` }),
  el('div', { class: 'note', text: 'A link opens the replay at the moment of the first failure; plain entries were not '
    + 'recorded or not embedded.' + leftOut }), failBox));

// Replay.
const runSelect = el('select', { id: 'run-select' });
const epSelect = el('select', { id: 'episode-select' });
const cmpSelect = el('select', { id: 'compare-select' });
data.runs.forEach((r, i) => runSelect.append(new Option(runLabel(r), String(i))));
const ui = {
  panes: el('div', { class: 'panes' }),
  slider: el('input', { type: 'range', min: '0', max: '0', value: '0', id: 'scrub' }),
  label: el('span', { class: 'tlabel', id: 'step-label' }),
  play: el('button', { id: 'play', text: '▶', title: 'play / pause (space)' }),
  speed: el('select', { id: 'speed' }),
  follow: el('select', { id: 'follow' }),
};
for (const s of [0.25, 0.5, 1, 2, 4, 8]) ui.speed.append(new Option(`${s}x`, String(s), s === 1, s === 1));
const back = el('button', { id: 'step-back', text: '◀|', title: 'one step back (left arrow)' });
const fwd = el('button', { id: 'step-fwd', text: '|▶', title: 'one step forward (right arrow)' });
const marks = el('div', { id: 'marks' });
const eventsBox = el('div', { class: 'event-cols', id: 'events' });
const replayInfo = el('div', { class: 'note' });
const legend = el('div', { class: 'legend note' }, ...[['landing', COLOURS.landing], ['takeoff', COLOURS.takeoff],
  ['NCE', COLOURS.nce], ['collision', COLOURS.collision], ['success', COLOURS.success], ['boundary exit', COLOURS.boundary],
  ['timeout', COLOURS.timeout], ['halo: safety layer changed the command at this step', COLOURS.intervention],
  ['halo: safety layer applied its fallback', COLOURS.fallback]]
  .map(([t, c]) => el('span', {}, el('i', { style: `background:${hex(c)}` }), t)),
  el('span', { text: 'thin ticks under the timeline: steps with safety-layer interventions' }));
main.append(el('section', { id: 'replay' }, el('h2', { text: 'Replay' }),
  el('div', { class: 'controls' }, el('label', { text: 'run' }), runSelect, el('label', { text: 'episode' }), epSelect,
    el('label', { text: 'side by side with' }), cmpSelect, ui.follow),
  el('div', { class: 'controls' }, back, ui.play, fwd, el('div', { class: 'scrub' }, ui.slider, marks), ui.label,
    el('label', { text: 'speed' }), ui.speed),
  ui.panes, legend, eventsBox, replayInfo));

const loadNote = el('div', { class: 'note', id: 'load-note' });
main.append(loadNote);
const replay = new Replay(ui);
let current = { run: -1, episode: -1, compare: -1 };

function fillEpisodes(run) {
  epSelect.replaceChildren(...data.runs[run].embedded.map((e) =>
    new Option(`${e}${failedIn.has(`${run}:${e}`) ? ' (failure)' : ''}`, String(e))));
}
function fillCompare(run, ep, compare) {
  cmpSelect.replaceChildren(new Option('(none)', '-1'), ...data.runs.map((r, i) => [r, i])
    .filter(([, i]) => i !== run && embedded(i, ep))
    .map(([r, i]) => new Option(`${runLabel(r)}${failedIn.has(`${i}:${ep}`) ? ' (failure)' : ''}`, String(i))));
  cmpSelect.value = String(compare);
}
/** The default partner: another run that flew this episode, preferably without a failure. */
function defaultCompare(run, ep) {
  const others = data.runs.map((_, i) => i).filter((i) => i !== run && embedded(i, ep));
  return others.find((i) => !failedIn.has(`${i}:${ep}`)) ?? others[0] ?? -1;
}

function describeEvent(ep, ev) {
  const [t, type, uav, withWhat] = ev;
  let partner = '';
  if (withWhat) {
    const [kind, idx] = String(withWhat).split(':');
    partner = kind === 'structure' ? ` with ${ep.header.components[+idx]?.name ?? withWhat}` : ` with ${kind}${idx}`;
  }
  return { t: eventRecord(ep, ev), text: `uav${uav} ${type}${partner}`, type, step: t };
}

function openReplay(run, ep, compare) {
  const a = episode(run, ep);
  if (!a) return false;
  const list = [a], titles = [`${runLabel(data.runs[run])} · episode ${ep}`];
  const b = compare >= 0 ? episode(compare, ep) : null;
  if (b) {
    list.push(b);
    titles.push(`${runLabel(data.runs[compare])} · episode ${ep}`);
  }
  current = { run, episode: ep, compare: b ? compare : -1 };
  runSelect.value = String(run);
  fillEpisodes(run);
  epSelect.value = String(ep);
  fillCompare(run, ep, current.compare);
  replay.open(list, titles);
  // Event marks on the timeline (one row per pane) and the event lists.
  marks.replaceChildren();
  eventsBox.replaceChildren();
  eventsBox.classList.toggle('two', list.length > 1);
  const maxT = Math.max(1, replay.maxT);
  list.forEach((e, k) => {
    const row = el('div', { class: 'marks', title: titles[k] });
    const box = el('div', { class: 'events' }, el('b', { text: titles[k] }));
    const timeouts = e.status.filter(([, , s]) => s === 'timeout');
    const items = [...e.events.map((ev) => describeEvent(e, ev)),
      ...timeouts.map(([t, uav]) => ({ t, text: `uav${uav} timeout`, type: 'timeout' }))].sort((x, y) => x.t - y.t);
    for (const it of items) {
      const colour = hex(COLOURS[it.type] ?? COLOURS.boundary);
      const tick = el('span', { style: `left:calc(${(100 * it.t) / maxT}% - 1px);background:${colour}`, title: `t = ${it.t}: ${it.text}` });
      tick.addEventListener('click', () => { replay.pause(); replay.setStep(it.t); });
      row.append(tick);
      const link = el('a', { text: `t = ${it.t} (${(it.t * e.header.dt).toFixed(1)} s): ${it.text}`, 'data-t': it.t, style: `color:${colour}` });
      link.addEventListener('click', () => { replay.pause(); replay.setStep(it.t); });
      box.append(el('div', {}, link));
    }
    if (!items.length) box.append(el('div', { text: 'no events' }));
    // Safety-layer interventions: a thin row of ticks (one per step, fallback colour if any
    // UAV took the fallback) and their count.
    const safetyRow = el('div', { class: 'marks safety', title: `${titles[k]}: safety-layer interventions` });
    const byStep = interventionsByStep(e);
    for (const [t, list] of byStep) {
      const nFallback = list.filter((x) => x[2]).length;
      const colour = hex(nFallback ? COLOURS.fallback : COLOURS.intervention);
      const tick = el('span', { style: `left:calc(${(100 * t) / maxT}% - 1px);background:${colour}`, 'data-t': t,
        title: `t = ${t}: safety layer changed ${list.length} command(s)${nFallback ? `, ${nFallback} by its fallback` : ''}` });
      tick.addEventListener('click', () => { replay.pause(); replay.setStep(t); });
      safetyRow.append(tick);
    }
    const nInt = e.interventions?.length ?? 0, nFb = (e.interventions ?? []).filter((x) => x[2]).length;
    box.append(el('div', { class: 'safety-count', style: `color:${hex(COLOURS.intervention)}`,
      text: nInt ? `safety layer: ${nInt} UAV steps with the command changed (${nFb} by its fallback), at ${byStep.size} steps`
        : 'safety layer: no command changed (no layer, or it never intervened)' }));
    box.append(el('div', { class: 'note', text: `${e.clipped.length} UAV steps with the command clipped to the a_max / v_max limits; `
      + `file ${e.file}` }));
    marks.append(row, safetyRow);
    eventsBox.append(box);
  });
  replayInfo.textContent = 'Drag to orbit, wheel to zoom, right-drag to pan; both panes share the camera and the timeline. '
    + 'Positions are embedded to 0.1 mm. A halo marks a UAV at each step where the safety layer (run --safety) applied '
    + 'another command than the controller\'s (the JSONL\'s "safety" records); the status line names the path and |Δa|.';
  return true;
}

function showMoment(run, ep, t) {
  const compare = defaultCompare(run, ep);
  if (current.run !== run || current.episode !== ep) {
    if (!openReplay(run, ep, compare)) return;
  }
  replay.pause();
  replay.setStep(t === 'm' ? failureMoment(episode(run, ep)) : Number(t));
}

function onHash() {
  const m = /^#replay\/(\d+)\/(\d+)\/(m|\d+)$/.exec(location.hash);
  if (!m) return;
  showMoment(Number(m[1]), Number(m[2]), m[3]);
  document.getElementById('replay').scrollIntoView();
}

runSelect.addEventListener('change', () => {
  const run = Number(runSelect.value), ep = data.runs[run].embedded[0];
  if (ep !== undefined) openReplay(run, ep, defaultCompare(run, ep));
  else { fillEpisodes(run); replay.open([], []); }
});
epSelect.addEventListener('change', () => {
  const ep = Number(epSelect.value);
  openReplay(current.run, ep, defaultCompare(current.run, ep));
});
cmpSelect.addEventListener('change', () => {
  const t = replay.t;
  openReplay(current.run, current.episode, Number(cmpSelect.value));
  replay.setStep(t);
});
ui.play.addEventListener('click', () => (replay.playing ? replay.pause() : replay.play()));
back.addEventListener('click', () => { replay.pause(); replay.setStep(replay.t - 1); });
fwd.addEventListener('click', () => { replay.pause(); replay.setStep(replay.t + 1); });
ui.slider.addEventListener('input', () => replay.setStep(Number(ui.slider.value)));
ui.speed.addEventListener('change', () => { replay.speed = Number(ui.speed.value); });
ui.follow.addEventListener('change', () => replay.setFollow(Number(ui.follow.value)));
document.addEventListener('keydown', (e) => {
  if (e.target.tagName === 'INPUT' || e.target.tagName === 'SELECT') return;
  if (e.key === ' ') { e.preventDefault(); ui.play.click(); }
  if (e.key === 'ArrowRight') fwd.click();
  if (e.key === 'ArrowLeft') back.click();
});
window.addEventListener('hashchange', onHash);
window.addEventListener('resize', () => { replay.dirty = true; });

performance.mark('vp-dom');
// First replay: the link in the address, else run 0's first failure, else its first episode.
if (/^#replay\/\d+\/\d+\//.test(location.hash)) {
  onHash();
} else {
  const first = failures.find((f) => f.run === 0 && embedded(0, f.episode));
  const run0 = data.runs.findIndex((r) => r.embedded.length > 0);
  if (first) showMoment(0, first.episode, 'm');
  else if (run0 >= 0) openReplay(run0, data.runs[run0].embedded[0], defaultCompare(run0, data.runs[run0].embedded[0]));
}
if (!replay.panes.length) replayInfo.textContent = 'No recorded episode embedded: record with `vertiport run ... --record`.';
performance.mark('vp-replay');
replay.render();
performance.mark('vp-render');

// Hooks for the browser tests (tests/web): read back what the page shows.
window.vpTest = {
  // Milliseconds from navigation start: script done (first frame submitted), first frame shown.
  scriptMs: performance.now(),
  replayMs: null,
  readyMs: null,
  state: () => ({ ...current, t: replay.t, maxT: replay.maxT, playing: replay.playing, panes: replay.panes.length }),
  open: (run, ep, compare = -1) => openReplay(run, ep, compare),
  setStep: (t) => { replay.pause(); replay.setStep(t); replay.render(); return replay.t; },
  play: () => replay.play(),
  pause: () => replay.pause(),
  render: () => replay.render(),
  /** Positions of the UAV meshes of pane k as drawn, metres. */
  uavPositions: (k = 0) => replay.panes[k].uavs.map((m) => [m.position.x, m.position.y, m.position.z]),
  statuses: (k = 0) => replay.panes[k].ep.header.missions.map((_, i) => statusAt(replay.panes[k].ep, i, replay.panes[k].t)),
  failureMoment: (run, ep) => failureMoment(episode(run, ep)),
  /** Safety-layer marks of pane k at its current step, as drawn: per UAV null | 'changed' |
   *  'fallback'; and the number of intervention ticks on the timeline row of pane k. */
  interventions: (k = 0) => replay.panes[k].halos.map((h) => (h.visible ? h.userData.kind : null)),
  interventionTicks: (k = 0) => document.querySelectorAll('#marks .marks.safety')[k]?.children.length ?? 0,
  interventionCount: (k = 0) => document.querySelectorAll('#events .safety-count')[k]?.textContent ?? '',
};
// The figures are drawn after the first replay frame is shown; `ready` once they are too.
requestAnimationFrame(() => {
  window.vpTest.replayMs = performance.now();
  figures.draw();
  performance.mark('vp-figures');
  window.vpTest.readyMs = performance.now();
  loadNote.textContent = `Page ready in ${Math.round(window.vpTest.readyMs)} ms after navigation start `
    + `(first replay frame at ${Math.round(window.vpTest.replayMs)} ms).`;
  document.body.dataset.ready = '1';
});
