// The head-to-head table, the figures (Chart.js) and the list of episodes with failures.
import {
  Chart, BarController, BarElement, CategoryScale, LinearScale, Tooltip, Legend,
  ScatterController, PointElement,
} from 'chart.js';

Chart.register(BarController, BarElement, CategoryScale, LinearScale, Tooltip, Legend,
  ScatterController, PointElement);

/// A DOM element with attributes (`text` sets its text) and children.
export const el = (tag, attrs = {}, ...children) => {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (k === 'text') e.textContent = v; else e.setAttribute(k, v);
  }
  for (const c of children) e.append(c);
  return e;
};

/** "potential" or "potential + ipopt": the row label of a run. */
export function runLabel(run) {
  const s = run.summary;
  // A learned controller's name carries its policy path ("dream:data/policies/dream.pt"): the
  // label keeps the kind and the file's base name when it differs from the kind.
  let name = s.controller;
  const m = /^([a-z]+):(.*\/)?([^/]+?)(\.pt)?$/.exec(name);
  if (m && m[2]) name = m[3] === m[1] ? m[1] : `${m[1]}:${m[3]}`;
  return s.safety && s.safety !== 'none' ? `${name} + ${s.safety}` : name;
}

const pct = (x) => (100 * x).toFixed(1);
const rateText = (r) => `${pct(r.rate)} [${pct(r.ci95[0])}, ${pct(r.ci95[1])}]`;
const rateTitle = (name, r, n) =>
  `${name}: ${r.count} / ${n} missions = ${pct(r.rate)} %, 95 % Wilson interval [${pct(r.ci95[0])}, ${pct(r.ci95[1])}] %`;

// The same columns and rounding as `vertiport report` (head_to_head.md).
export function buildTable(data) {
  const head = ['controller', 'safety', 'missions', 'success % [95 % CI]', 'collision % [95 % CI]',
    'uav-uav', 'uav-structure', 'uav-nce', 'timeout %', 'arrival s (mean ± std)', 'median',
    'p5-p95', 'wall s'];
  const table = el('table', { class: 'h2h', id: 'h2h' });
  table.append(el('thead', {}, el('tr', {}, ...head.map((h) => el('th', { text: h })))));
  const body = el('tbody');
  data.runs.forEach((run, i) => {
    const s = run.summary, r = s.rates, a = s.arrival_time_s, n = s.uav_missions;
    const cell = (field, text, title) => {
      const td = el('td', { 'data-field': field, text });
      if (title) td.title = title;
      return td;
    };
    const tr = el('tr', { 'data-run': String(i) },
      cell('controller', s.controller, run.dir),
      cell('safety', s.safety),
      cell('uav_missions', String(n), `${s.episodes} episodes, seed ${s.seed}, scenario ${s.scenario}`),
      cell('success', rateText(r.success), rateTitle('success', r.success, n)),
      cell('collision', rateText(r.collision), rateTitle('collision', r.collision, n)),
      cell('uav_uav', pct(r.uav_uav.rate), rateTitle('UAV-UAV collision', r.uav_uav, n)),
      cell('uav_structure', pct(r.uav_structure.rate), rateTitle('UAV-structure collision', r.uav_structure, n)),
      cell('uav_nce', pct(r.uav_nce.rate), rateTitle('UAV-NCE collision', r.uav_nce, n)),
      cell('timeout', pct(r.timeout.rate), rateTitle('timeout', r.timeout, n)),
      cell('arrival', `${a.mean.toFixed(1)} ± ${a.std.toFixed(1)}`, `over ${a.count} successful missions; min ${a.min.toFixed(1)} s, max ${a.max.toFixed(1)} s`),
      cell('median', a.median.toFixed(1)),
      cell('p5_p95', `${a.p5.toFixed(1)}-${a.p95.toFixed(1)}`),
      cell('wall', s.wall_time_s.toFixed(1), `${Math.round(s.env_steps_per_s)} env steps/s`));
    body.append(tr);
  });
  // The paper's rows (Table II / Fig. 6), for reference, as in `vertiport report`.
  for (const p of [['paper: NNO', 'none', '79.5', '20.5', '12.3 ± 1.2', '12.3'],
    ['paper: DREAM', 'none', '91.5', '8.5', '11.8 ± 1.1', '11.8'],
    ['paper: DREAM', 'QP', '98.0', '2.0', '15.2 ± 1.5', '15.2']]) {
    body.append(el('tr', { class: 'paper' }, ...[p[0], p[1], '600', p[2], p[3], '', '', '', '', p[4], p[5], '', '']
      .map((t) => el('td', { text: t }))));
  }
  table.append(body);
  return table;
}

// Draws each bar's 95 % Wilson interval (dataset.ci[i] = [lo, hi] in %) as a whisker.
const whiskers = {
  id: 'vpWhiskers',
  afterDatasetsDraw(chart) {
    const { ctx } = chart, y = chart.scales.y;
    ctx.save();
    ctx.strokeStyle = '#1d2430';
    ctx.lineWidth = 1.5;
    chart.data.datasets.forEach((d, k) => {
      if (!d.ci || !chart.isDatasetVisible(k)) return;
      chart.getDatasetMeta(k).data.forEach((bar, i) => {
        const [lo, hi] = d.ci[i], x = bar.x, w = Math.min(8, bar.width / 4);
        ctx.beginPath();
        ctx.moveTo(x, y.getPixelForValue(lo)); ctx.lineTo(x, y.getPixelForValue(hi));
        ctx.moveTo(x - w, y.getPixelForValue(lo)); ctx.lineTo(x + w, y.getPixelForValue(lo));
        ctx.moveTo(x - w, y.getPixelForValue(hi)); ctx.lineTo(x + w, y.getPixelForValue(hi));
        ctx.stroke();
      });
    });
    ctx.restore();
  },
};

// Bars of rates (% of UAV missions) with their 95 % Wilson intervals as whiskers.
function rateChart(canvas, data, keys) {
  const labels = data.runs.map(runLabel);
  const colours = { success: '#12a150', collision: '#d92d20', timeout: '#9e77ed',
    uav_uav: '#7a5af8', uav_structure: '#d92d20', uav_nce: '#8a8f98' };
  const datasets = keys.map((k) => ({
    label: k.replace('_', '-'), key: k,
    data: data.runs.map((r) => 100 * r.summary.rates[k].rate),
    ci: data.runs.map((r) => r.summary.rates[k].ci95.map((x) => 100 * x)),
    backgroundColor: colours[k] + 'cc',
  }));
  return new Chart(canvas, {
    type: 'bar',
    data: { labels, datasets },
    plugins: [whiskers],
    options: {
      animation: false, maintainAspectRatio: false,
      scales: { y: { title: { display: true, text: '% of UAV missions' }, beginAtZero: true,
        suggestedMax: Math.min(100, 5 + Math.max(...datasets.flatMap((d) => d.ci.map((c) => c[1])))) } },
      plugins: {
        tooltip: { callbacks: { label: (ctx) => {
          const r = data.runs[ctx.dataIndex].summary;
          const rate = r.rates[ctx.dataset.key];
          return `${ctx.dataset.key.replace('_', '-')}: ${rate.count} / ${r.uav_missions} = ${pct(rate.rate)} % `
            + `[${pct(rate.ci95[0])}, ${pct(rate.ci95[1])}] (95 % Wilson)`;
        } } },
      },
    },
  });
}

// Arrival time of successful missions: p5-p95 as a floating bar, median and mean as points.
function arrivalChart(canvas, data) {
  const labels = data.runs.map(runLabel);
  const a = data.runs.map((r) => r.summary.arrival_time_s);
  return new Chart(canvas, {
    type: 'bar',
    data: { labels, datasets: [
      { label: 'p5-p95', data: a.map((d) => [d.p5, d.p95]), backgroundColor: '#2f6fdf55', order: 2 },
      { type: 'scatter', label: 'median', data: a.map((d, i) => ({ x: labels[i], y: d.median })),
        backgroundColor: '#1d2430', pointRadius: 5, order: 1 },
      { type: 'scatter', label: 'mean', data: a.map((d, i) => ({ x: labels[i], y: d.mean })),
        backgroundColor: '#e8833a', pointStyle: 'rectRot', pointRadius: 5, order: 1 },
    ] },
    options: {
      animation: false, maintainAspectRatio: false,
      scales: { x: { type: 'category', labels }, y: { title: { display: true, text: 'arrival time, s' }, beginAtZero: true } },
      plugins: { tooltip: { callbacks: { label: (ctx) => {
        const d = a[ctx.dataIndex];
        return `${d.count} successful missions: mean ${d.mean.toFixed(2)} ± ${d.std.toFixed(2)} s, `
          + `median ${d.median.toFixed(2)}, p5-p95 ${d.p5.toFixed(2)}-${d.p95.toFixed(2)} s`;
      } } } },
    },
  });
}

export function buildFigures(data) {
  const box = el('div', { class: 'figs' });
  const specs = [
    ['Success and collision, % of missions (whiskers: 95 % Wilson)', (c) => rateChart(c, data, ['success', 'collision'])],
    ['Failures by kind, % of missions', (c) => rateChart(c, data, ['uav_uav', 'uav_structure', 'uav_nce', 'timeout'])],
    ['Arrival time of successful missions', (c) => arrivalChart(c, data)],
  ];
  const charts = [];
  for (const [title, make] of specs) {
    const canvas = el('canvas');
    box.append(el('div', {}, el('div', { class: 'note', text: title }), el('div', { class: 'fig' }, canvas)));
    charts.push(() => make(canvas));
  }
  return { box, draw: () => charts.map((f) => f()) };
}

/** Failed missions per run and episode from episodes.csv rows, as {run, episode, items[]}. */
export function failureList(data) {
  const out = [];
  data.runs.forEach((run, r) => {
    const byEpisode = new Map();
    for (const m of run.missions) {
      const [episode, uav, mission, outcome, partner, , exits] = m;
      if (outcome === 'success' && exits === 0) continue;
      if (!byEpisode.has(episode)) byEpisode.set(episode, []);
      const what = outcome === 'success' ? `success after ${exits} boundary exit(s)`
        : outcome + (partner ? ` with ${partner}` : '') + (exits ? `, ${exits} boundary exit(s)` : '');
      byEpisode.get(episode).push(`uav${uav} (${mission}) ${what}`);
    }
    for (const [episode, items] of [...byEpisode.entries()].sort((x, y) => x[0] - y[0])) {
      out.push({ run: r, episode, items });
    }
  });
  return out;
}
