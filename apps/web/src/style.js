// The page's stylesheet, injected at start (the page is one file: no separate CSS).
export const CSS = `
:root { --fg:#1d2430; --muted:#667085; --line:#d6dae1; --bg:#f6f7f9; --card:#fff;
  --landing:#2f6fdf; --takeoff:#e8833a; --nce:#8a8f98; --collision:#d92d20; --success:#12a150;
  --boundary:#d4a000; }
* { box-sizing: border-box; }
body { margin:0; font:14px/1.4 system-ui, -apple-system, "Segoe UI", Roboto, sans-serif;
  color:var(--fg); background:var(--bg); }
header { padding:12px 20px; background:#1d2430; color:#fff; display:flex; gap:20px; align-items:baseline; }
header h1 { font-size:18px; margin:0; font-weight:600; }
header nav a { color:#c9d4ff; margin-right:14px; text-decoration:none; }
main { padding:12px 20px 40px; max-width:1500px; margin:0 auto; }
section { background:var(--card); border:1px solid var(--line); border-radius:6px; padding:12px 16px; margin:12px 0; }
h2 { font-size:16px; margin:0 0 8px; }
.scroll { overflow-x:auto; }
.note { color:var(--muted); font-size:12px; }
table.h2h { border-collapse:collapse; font-variant-numeric:tabular-nums; width:100%; }
table.h2h th, table.h2h td { border-bottom:1px solid var(--line); padding:3px 6px; text-align:right; white-space:nowrap; }
table.h2h th:nth-child(-n+2), table.h2h td:nth-child(-n+2) { text-align:left; }
table.h2h tr.paper td { color:var(--muted); font-style:italic; }
table.h2h td[title] { cursor:help; }
.figs { display:grid; grid-template-columns:repeat(auto-fit, minmax(380px, 1fr)); gap:12px; }
.fig { height:260px; position:relative; }
.failures { max-height:220px; overflow:auto; columns:3 300px; font-size:13px; }
.failures div { break-inside:avoid; }
.failures a { color:var(--collision); }
.controls { display:flex; flex-wrap:wrap; gap:8px; align-items:center; margin-bottom:8px; }
.controls button { min-width:34px; padding:3px 8px; }
.controls .scrub { flex:1; min-width:240px; }
.controls .scrub input { width:100%; margin:0; }
.controls label { color:var(--muted); }
.tlabel { font-variant-numeric:tabular-nums; min-width:140px; }
.panes { position:relative; border:1px solid var(--line); border-radius:4px; overflow:hidden; background:#eef1f5; }
.panes canvas { display:block; width:100%; height:440px; }
.pane { position:absolute; top:0; bottom:0; pointer-events:none; }
.pane .title { position:absolute; top:6px; left:8px; font-weight:600; background:rgba(255,255,255,.8); padding:1px 6px; border-radius:3px; }
.pane .status { position:absolute; bottom:6px; left:8px; right:8px; font-size:12px; background:rgba(255,255,255,.85); padding:2px 6px; border-radius:3px; }
.event-cols { display:grid; gap:8px; margin-top:6px; }
.event-cols.two { grid-template-columns:1fr 1fr; }
.marks { position:relative; height:9px; margin:1px 7px 0; }
.marks span { position:absolute; top:0; width:3px; height:9px; cursor:pointer; }
.marks.safety { height:5px; }
.marks.safety span { width:2px; height:5px; }
.events { font-size:12px; max-height:150px; overflow:auto; }
.events a { cursor:pointer; }
.legend span { display:inline-block; margin-right:12px; }
.legend i { display:inline-block; width:10px; height:10px; border-radius:50%; margin-right:4px; vertical-align:-1px; }
`;
