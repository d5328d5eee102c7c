#!/usr/bin/python3
"""Figures of a `vertiport bench` output directory (Debian's python3-matplotlib).

Usage: /usr/bin/python3 scripts/bench-figures.py DIR [--learning-curves data/policies]

Reads DIR/cells.csv and DIR/cells.json (and the *_learning_curve.csv files of the policies) and
writes DIR/figures/<name>.svg and .png, plus DIR/head_to_head.md (the base cells as a Markdown
table): Table II as a figure, Fig. 5 learning curves, Fig. 6 collision breakdown, Fig. 7 success
against UAV count and NCE count, success and arrival time against edge latency, arrival-time
distributions; with multi-seed rows (`policies:` in the suite), their performance profile on the
base scenario. The figures go to a staging directory renamed into place, so DIR/figures holds
the figures of one run only.
"""

import argparse
import csv
import glob
import json
import os
import shutil
import sys

import matplotlib

matplotlib.use("Agg")  # headless
import matplotlib.pyplot as plt  # noqa: E402

PAPER_ROWS = [  # Table II of the paper, for reference (success %, collision %, arrival s)
    ("paper: NNO", "none", 79.5, 20.5, "12.3 ± 1.2"),
    ("paper: DREAM", "none", 91.5, 8.5, "11.8 ± 1.1"),
    ("paper: DREAM", "QP", 98.0, 2.0, "15.2 ± 1.5"),
]


PAPER_FIG7_8_UAVS = [(96.5, "DREAM + safety"), (84.6, "DREAM"), (67.0, "NNO")]  # success %


def fail(what):
    print(f"error: {what}", file=sys.stderr)
    sys.exit(2)


def label(row):
    """'dream:../policies/dream.pt' + safety -> 'dream + ipopt,...' (the file's stem kept only
    when it is not the family's name: 'dream:../policies/dream_scratch.pt' -> 'dream (dream_scratch)')."""
    name = row["controller"]
    family, _, arg = name.partition(":")
    if arg and ("/" in arg or arg.endswith(".pt")):
        stem = os.path.splitext(os.path.basename(arg))[0]
        name = family if stem == family else f"{family} ({stem})"
    return name if row["safety"] == "none" else f"{name} + {row['safety']}"


# The cells.csv versions this script reads: 1 (no schema_version column) to this one (apps/bench,
# kCellsCsvSchemaVersion).
CELLS_SCHEMA_VERSION = 2


def check_schema_version(path, rows):
    for r in rows:
        v = r.get("schema_version", "1")
        if not (v.isdigit() and 1 <= int(v) <= CELLS_SCHEMA_VERSION):
            fail(f"{path}: schema_version: value {v} is not supported (this build reads 1-{CELLS_SCHEMA_VERSION})")


def read_cells(out_dir):
    path = os.path.join(out_dir, "cells.csv")
    try:
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
        check_schema_version(path, rows)
        with open(os.path.join(out_dir, "cells.json")) as f:
            cells_json = json.load(f)["cells"]
    except (OSError, ValueError, KeyError) as e:
        fail(f"{path}: cannot read the bench output ({e})")
    if len(rows) != len(cells_json):
        fail(f"{path}: {len(rows)} rows but cells.json has {len(cells_json)} cells")
    for r, j in zip(rows, cells_json):
        r["arrival_times_s"] = j.get("arrival_times_s", [])
        for k in list(r):
            if k.endswith(("_rate", "_lo", "_hi", "_s")) and k != "arrival_times_s" and r[k] != "":
                r[k] = float(r[k])
        r["label"] = label(r)
        # Multi-seed rows (apps/bench): the runs' success rates and their IQM; empty otherwise.
        r["seed_success_rates"] = [float(x) for x in r.get("seed_success_rates", "").split(";") if x]
        if r.get("iqm", "") != "":
            r["iqm"] = float(r["iqm"])
    return rows


def save(fig, staging, name):
    fig.savefig(os.path.join(staging, name + ".svg"), bbox_inches="tight")
    fig.savefig(os.path.join(staging, name + ".png"), bbox_inches="tight", dpi=110)
    plt.close(fig)


def table2(base, staging):
    cols = ["controller", "missions", "success % [95 % CI]", "collision %", "timeout %",
            "arrival s (mean ± std)"]
    text = []
    for r in base:
        text.append([r["label"], r["missions"],
                     f"{100 * r['success_rate']:.1f} [{100 * r['success_ci_lo']:.1f}, {100 * r['success_ci_hi']:.1f}]",
                     f"{100 * r['collision_rate']:.1f}", f"{100 * r['timeout_rate']:.1f}",
                     f"{r['arrival_mean_s']:.1f} ± {r['arrival_std_s']:.1f}"])
    for name, safety, ok, col, arr in PAPER_ROWS:
        text.append([f"{name}" + ("" if safety == "none" else f" + {safety}"), "600", f"{ok:.1f}",
                     f"{col:.1f}", "", arr])
    fig, ax = plt.subplots(figsize=(11, 0.26 * len(text) + 0.5))
    ax.axis("off")
    t = ax.table(cellText=text, colLabels=cols, bbox=[0, 0, 1, 1], cellLoc="left", colLoc="left")
    t.auto_set_font_size(False)
    t.set_fontsize(8.5)
    t.auto_set_column_width(list(range(len(cols))))
    for i in range(len(base) + 1, len(text) + 1):
        for j in range(len(cols)):
            t[i, j].set_facecolor("#eeeeee")
    ax.set_title(f"Table II: head to head on the base scenario, {base[0]['episodes']} episodes, seed "
                 f"{base[0]['seed']} (grey: the paper's rows)", fontsize=10)
    save(fig, staging, "table2")


def fig5(curves_dir, staging):
    files = sorted(glob.glob(os.path.join(curves_dir, "*_learning_curve.csv")))
    if not files:
        print(f"bench-figures: no {curves_dir}/*_learning_curve.csv: Fig. 5 skipped", file=sys.stderr)
        return
    fig, ax = plt.subplots(figsize=(6.5, 4))
    for path in files:
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
        if not rows or "env_steps" not in rows[0] or "mean_episode_reward" not in rows[0]:
            fail(f"{path}: columns env_steps and mean_episode_reward are required")
        name = os.path.basename(path).replace("_learning_curve.csv", "").upper()
        ax.plot([float(r["env_steps"]) for r in rows], [float(r["mean_episode_reward"]) for r in rows],
                label=name)
    ax.set_xlabel("environment steps")
    ax.set_ylabel("mean episode reward (sum over UAVs)")
    # The early dip (boundary exits, -100 per step outside) is 3 orders below the plateau.
    ax.set_yscale("symlog", linthresh=1000)
    ax.set_title("Fig. 5: learning curves (data/policies/*_learning_curve.csv)")
    ax.grid(alpha=0.3)
    ax.legend()
    save(fig, staging, "fig5_learning_curves")


def fig6(base, staging):
    fig, ax = plt.subplots(figsize=(9, 0.3 * len(base) + 1.5))
    y = range(len(base))
    left = [0.0] * len(base)
    for key, name, color in [("uav_uav_rate", "UAV-UAV", "#d62728"),
                             ("uav_structure_rate", "UAV-structure", "#ff7f0e"),
                             ("uav_nce_rate", "UAV-NCE", "#9467bd"),
                             ("timeout_rate", "timeout", "#7f7f7f")]:
        vals = [100 * r[key] for r in base]
        ax.barh(list(y), vals, left=left, color=color, label=name)
        left = [a + b for a, b in zip(left, vals)]
    # One row far above the others (straight) would flatten them all: clip it and say its value.
    totals = sorted(left, reverse=True)
    if len(totals) > 1 and totals[0] > 3 * totals[1] and totals[1] > 0:
        limit = 1.6 * totals[1]
        ax.set_xlim(0, limit)
        for i, t in enumerate(left):
            if t > limit:
                ax.text(limit * 0.98, i, f"{t:.1f} % (clipped)", va="center", ha="right", fontsize=8,
                        color="white", fontweight="bold")
    ax.set_yticks(list(y))
    ax.set_yticklabels([r["label"] for r in base], fontsize=8)
    ax.invert_yaxis()
    ax.set_xlabel("% of UAV missions")
    ax.set_title(f"Fig. 6: failures by kind, base scenario, {base[0]['missions']} missions per row")
    ax.legend(loc="lower right", fontsize=8)
    ax.grid(axis="x", alpha=0.3)
    save(fig, staging, "fig6_collision_breakdown")


def sweep_rows(rows, axis):
    """{label: [(value, row), ...]} of one axis, values ascending."""
    out = {}
    for r in rows:
        if r["axis"] == axis:
            out.setdefault(r["label"], []).append((float(r["value"]), r))
    for v in out.values():
        v.sort(key=lambda t: t[0])
    return out


MARKERS = "osD^vP*Xhp"


def offsets(series, _unused):
    """Small horizontal offsets so that the intervals of the series do not hide each other."""
    values = sorted({x for pts in series.values() for x, _ in pts})
    step = min((b - a for a, b in zip(values, values[1:])), default=1.0)
    n = len(series)
    return {name: (i - (n - 1) / 2) * 0.1 * step / max(1, n - 1) * 2 for i, name in enumerate(series)}


def plot_rate(ax, series, key="success"):
    shift = offsets(series, None)
    for i, (name, points) in enumerate(series.items()):
        xs = [x + shift[name] for x, _ in points]
        ys = [100 * r[f"{key}_rate"] for _, r in points]
        lo = [100 * (r[f"{key}_rate"] - r[f"{key}_ci_lo"]) for _, r in points]
        hi = [100 * (r[f"{key}_ci_hi"] - r[f"{key}_rate"]) for _, r in points]
        ax.errorbar(xs, ys, yerr=[lo, hi], marker=MARKERS[i % len(MARKERS)], markersize=4, capsize=2,
                    linewidth=1.2, label=name)
    ax.grid(alpha=0.3)


def fig7(rows, staging):
    uav, nce = sweep_rows(rows, "uav.count"), sweep_rows(rows, "nce.count")
    if not uav and not nce:
        return
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.5), sharey=True)
    for ax, series, xlabel in [(axes[0], uav, "UAVs"), (axes[1], nce, "NCEs")]:
        plot_rate(ax, series)
        ax.set_xlabel(xlabel)
        ax.set_xticks(sorted({x for pts in series.values() for x, _ in pts}))
    if uav:
        # The paper's Fig. 7 at 8 UAVs, for comparison.
        for value, name in PAPER_FIG7_8_UAVS:
            axes[0].plot([8.25], [value], marker="x", color="black", markersize=7, linestyle="none")
            axes[0].annotate(f"paper: {name} {value}", (8.25, value), xytext=(-6, 0),
                             textcoords="offset points", ha="right", va="center", fontsize=7)
    axes[0].set_ylabel("success % (95 % Wilson interval)")
    any_rows = next(iter((uav or nce).values()))
    axes[0].set_title("Fig. 7: success against UAV count")
    axes[1].set_title("and against NCE count")
    axes[1].legend(fontsize=7, loc="lower left")
    fig.suptitle(f"{any_rows[0][1]['episodes']} episodes per cell (fewer for some rows: cells.csv), "
                 f"seed {any_rows[0][1]['seed']}", fontsize=9, y=0.02)
    save(fig, staging, "fig7_density")


def latency(rows, staging):
    series = sweep_rows(rows, "link.latency_ms")
    if not series:
        return
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.5))
    plot_rate(axes[0], series)
    axes[0].set_xlabel("edge link latency (ms)")
    axes[0].set_ylabel("success % (95 % Wilson interval)")
    axes[0].set_title("success against edge latency")
    shift = offsets(series, None)
    for i, (name, points) in enumerate(series.items()):
        axes[1].errorbar([x + shift[name] for x, _ in points], [r["arrival_mean_s"] for _, r in points],
                         yerr=[r["arrival_std_s"] for _, r in points], marker=MARKERS[i % len(MARKERS)],
                         markersize=4, capsize=2, linewidth=1.2, label=name)
    axes[1].set_xlabel("edge link latency (ms)")
    axes[1].set_ylabel("arrival time s (mean ± std, successful missions)")
    axes[1].set_title("arrival time against edge latency")
    axes[1].grid(alpha=0.3)
    axes[1].legend(fontsize=7)
    for ax in axes:
        ax.set_xticks(sorted({x for pts in series.values() for x, _ in pts}))
    save(fig, staging, "latency")


def arrivals(base, staging):
    data = [r["arrival_times_s"] or [float("nan")] for r in base]
    fig, ax = plt.subplots(figsize=(9, 0.3 * len(base) + 1.5))
    ax.boxplot(data, vert=False, labels=[r["label"] for r in base], showfliers=True,
               flierprops={"markersize": 2})
    ax.invert_yaxis()
    ax.tick_params(axis="y", labelsize=8)
    ax.set_xlabel("arrival time of successful missions (s)")
    ax.set_title("arrival-time distributions, base scenario (box: quartiles, whiskers: 1.5 IQR)")
    ax.grid(axis="x", alpha=0.3)
    save(fig, staging, "arrival_times")


def performance_profile(base, staging):
    """Per multi-seed row of the base scenario, the fraction of its runs (training seeds) whose
    success rate exceeds each threshold (Agarwal et al. 2021, Fig. 4 style), with the IQM."""
    multi = [r for r in base if r["seed_success_rates"]]
    if not multi:
        return
    thresholds = [i / 200 for i in range(201)]
    fig, ax = plt.subplots(figsize=(6.5, 4))
    for i, r in enumerate(multi):
        rates = r["seed_success_rates"]
        ys = [sum(x > t for x in rates) / len(rates) for t in thresholds]
        iqm = f", IQM {100 * r['iqm']:.1f} [{100 * r['iqm_lo']:.1f}, {100 * r['iqm_hi']:.1f}]" if r.get("iqm", "") != "" else ""
        ax.step([100 * t for t in thresholds], ys, where="post", linewidth=1.4,
                label=f"{r['label']} ({len(rates)} seeds{iqm})")
    lo = min(min(r["seed_success_rates"]) for r in multi)
    ax.set_xlim(max(0.0, 100 * lo - 5), 100)
    ax.set_ylim(-0.02, 1.02)
    ax.set_xlabel("success % threshold t")
    ax.set_ylabel("fraction of runs with success > t")
    ax.set_title(f"performance profile over training seeds, base scenario, {base[0]['episodes']} episodes")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="lower left")
    save(fig, staging, "performance_profile")


def markdown(base, path):
    lines = ["| controller | safety | missions | success % [95 % CI] | collision % | uav-uav | "
             "uav-structure | uav-nce | timeout % | arrival s (mean ± std) | median | p5-p95 |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in base:
        lines.append(
            f"| {r['controller']} | {r['safety']} | {r['missions']} | {100 * r['success_rate']:.1f} "
            f"[{100 * r['success_ci_lo']:.1f}, {100 * r['success_ci_hi']:.1f}] | "
            f"{100 * r['collision_rate']:.1f} | {100 * r['uav_uav_rate']:.1f} | "
            f"{100 * r['uav_structure_rate']:.1f} | {100 * r['uav_nce_rate']:.1f} | "
            f"{100 * r['timeout_rate']:.1f} | {r['arrival_mean_s']:.1f} ± {r['arrival_std_s']:.1f} | "
            f"{r['arrival_median_s']:.1f} | {r['arrival_p5_s']:.1f}-{r['arrival_p95_s']:.1f} |")
    for name, safety, ok, col, arr in PAPER_ROWS:
        lines.append(f"| *{name}* | {safety} | 600 | {ok} | {col} | | | | | {arr} | | |")
    tmp = path + f".tmp.{os.getpid()}"
    with open(tmp, "w") as f:
        f.write("\n".join(lines) + "\n")
    os.replace(tmp, path)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("dir", help="a `vertiport bench` output directory")
    p.add_argument("--learning-curves", default="data/policies",
                   help="folder of *_learning_curve.csv (columns env_steps, mean_episode_reward)")
    args = p.parse_args()
    rows = read_cells(args.dir)
    base = [r for r in rows if r["axis"] == "base"]
    if not base:
        fail(f"{args.dir}/cells.csv: no base cells")
    final = os.path.join(args.dir, "figures")
    staging = final + f".tmp.{os.getpid()}"
    os.makedirs(staging)
    try:
        table2(base, staging)
        fig5(args.learning_curves, staging)
        fig6(base, staging)
        fig7(rows, staging)
        latency(rows, staging)
        arrivals(base, staging)
        performance_profile(base, staging)
        if os.path.exists(final):
            shutil.rmtree(final)
        os.replace(staging, final)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    markdown(base, os.path.join(args.dir, "head_to_head.md"))
    names = sorted(f for f in os.listdir(final) if f.endswith(".png"))
    print(f"bench-figures: wrote {final}/ ({', '.join(n[:-4] for n in names)}; .svg and .png) and "
          f"{args.dir}/head_to_head.md")


if __name__ == "__main__":
    main()
