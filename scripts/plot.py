#!/usr/bin/python3
"""Plots from cavebench result files alone (no paths or data written into this script).

Given run or sweep directories, finds every run below them (a directory holding summary.json and
timeseries.csv) and writes, per world:
  explored_volume_<world>.png     explored volume against time, one line per planner (and voxel
                                  resolution when several), mean over seeds with a band
  distance_<world>.png            distance flown against time, same grouping
  volume_vs_resolution_<world>.png final explored volume against voxel resolution, per planner
  stage_times_<world>.png         wall time per pipeline stage (summary.json stage_times), stacked

Usage: scripts/plot.py DIR [DIR...] --out OUTDIR [--band minmax|std]
The band is min-max over seeds by default (with few seeds, an honest envelope), or mean +- 1 std.
A run that ended early (completed, collided) holds its last value to the group's end time.
"""
import argparse
import math
import os
import sys
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import cavebench_results as results  # noqa: E402
from cavebench_results import InputError, read_summary  # noqa: E402


def read_timeseries(path):
    """Returns {column: np.array} from a timeseries.csv; empty cells are NaN."""
    return {h: np.asarray(v, dtype=float) for h, v in results.read_timeseries(path).items()}


def find_runs(dirs):
    runs = []
    for top in dirs:
        if not os.path.isdir(top):
            raise InputError(f"{top}: not a directory")
        for root, subdirs, files in os.walk(top):
            subdirs.sort()
            if "summary.json" in files and "timeseries.csv" in files:
                s = read_summary(os.path.join(root, "summary.json"))
                ts = read_timeseries(os.path.join(root, "timeseries.csv"))
                runs.append({"dir": root, "summary": s, "ts": ts})
    return runs


def group_key(run):
    s = run["summary"]
    return (s.get("planner", "?"), s.get("controller", {}).get("name", "")
            if isinstance(s.get("controller"), dict) else "", float(s.get("voxel_res_m", math.nan)))


def label(key, several_res, several_ctrl):
    planner, ctrl, res = key
    out = planner
    if several_ctrl and ctrl:
        out += f" / {ctrl}"
    if several_res:
        out += f" @ {res:g} m"
    return out


def band_curves(runs, column, band):
    """Common 1 s grid; each run held at its last value to the group's end."""
    t_end = max(float(np.nanmax(r["ts"]["t_s"])) for r in runs)
    grid = np.arange(0.0, t_end + 1e-9, 1.0)
    curves = []
    for r in runs:
        t, y = r["ts"]["t_s"], r["ts"].get(column)
        if y is None:
            raise InputError(f"{r['dir']}/timeseries.csv: no column {column}")
        ok = ~np.isnan(y)
        if not ok.any():
            continue
        curves.append(np.interp(grid, t[ok], y[ok], right=y[ok][-1]))
    if not curves:
        return grid, None, None, None
    c = np.vstack(curves)
    mean = c.mean(axis=0)
    if band == "std":
        sd = c.std(axis=0)
        return grid, mean, mean - sd, mean + sd
    return grid, mean, c.min(axis=0), c.max(axis=0)


def plot_curves(groups, column, ylabel, title, path, band, labels):
    fig, ax = plt.subplots(figsize=(7, 4.2))
    for key in sorted(groups):
        runs = groups[key]
        grid, mean, lo, hi = band_curves(runs, column, band)
        if mean is None:
            continue
        line, = ax.plot(grid, mean, label=f"{labels[key]} (n={len(runs)})")
        if len(runs) > 1:
            ax.fill_between(grid, lo, hi, color=line.get_color(), alpha=0.2, linewidth=0)
    ax.set_xlabel("time (s)")
    ax.set_ylabel(ylabel)
    band_name = "min-max" if band == "minmax" else "mean ± 1 std"
    ax.set_title(f"{title}  (mean over seeds, band {band_name})", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_resolution(runs, path):
    by_planner = defaultdict(lambda: defaultdict(list))
    for r in runs:
        s = r["summary"]
        by_planner[s.get("planner", "?")][float(s.get("voxel_res_m", math.nan))].append(
            float(s.get("explored_volume_m3", math.nan)))
    fig, ax = plt.subplots(figsize=(6, 4))
    for planner in sorted(by_planner):
        res = sorted(by_planner[planner])
        vals = [np.asarray(by_planner[planner][x]) for x in res]
        mean = np.array([v.mean() for v in vals])
        lo = mean - np.array([v.min() for v in vals])
        hi = np.array([v.max() for v in vals]) - mean
        ax.errorbar(res, mean, yerr=[lo, hi], marker="o", capsize=3, label=planner)
    ax.set_xlabel("voxel resolution (m)")
    ax.set_ylabel("final explored volume (m³)")
    ax.set_title("final explored volume against resolution (mean, min-max over seeds)", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_stages(groups, path, labels):
    keys = sorted(groups)
    stages = set()
    for k in keys:
        for r in groups[k]:
            stages.update((r["summary"].get("stage_times") or {}).keys())
    # overlap_s is not a stage: the time stages saved by running side by side (timing.parallel_stages);
    # nor are map_wait_s and its parts by site (map_wait_*_s), the main thread's wait for the map
    # update (timing.map_pipeline).
    stages.discard("overlap_s")
    stages = {st for st in stages if not st.startswith("map_wait")}
    # Largest stages at the bottom.
    totals = {st: sum(float((r["summary"].get("stage_times") or {}).get(st, 0.0))
                      for k in keys for r in groups[k]) for st in stages}
    stages = sorted(stages, key=lambda st: -totals[st])
    fig, ax = plt.subplots(figsize=(max(5, 1.4 * len(keys) + 3), 4.5))
    bottom = np.zeros(len(keys))
    cmap = plt.get_cmap("tab20")
    for i, st in enumerate(stages):
        vals = np.array([np.mean([float((r["summary"].get("stage_times") or {}).get(st, 0.0))
                                  for r in groups[k]]) for k in keys])
        ax.bar(range(len(keys)), vals, bottom=bottom, label=st, color=cmap(i % 20))
        bottom += vals
    ax.set_xticks(range(len(keys)))
    ax.set_xticklabels([labels[k] for k in keys], rotation=20, ha="right", fontsize=8)
    ax.set_ylabel("stage time (s, mean over seeds; side-by-side stages count in full)")
    ax.set_title("time per pipeline stage", fontsize=10)
    ax.legend(fontsize=7, bbox_to_anchor=(1.01, 1), loc="upper left")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("dirs", nargs="+", help="run or sweep directories (searched recursively)")
    ap.add_argument("--out", required=True, help="output directory for the PNGs")
    ap.add_argument("--band", choices=["minmax", "std"], default="minmax")
    args = ap.parse_args(argv)
    try:
        runs = find_runs(args.dirs)
        if not runs:
            raise InputError(f"{', '.join(args.dirs)}: no run directory (summary.json + timeseries.csv) found")
        os.makedirs(args.out, exist_ok=True)
        by_world = defaultdict(list)
        for r in runs:
            by_world[r["summary"].get("world", "world")].append(r)
        written = []
        for world, wruns in sorted(by_world.items()):
            groups = defaultdict(list)
            for r in wruns:
                groups[group_key(r)].append(r)
            several_res = len({k[2] for k in groups}) > 1
            several_ctrl = len({k[1] for k in groups}) > 1
            labels = {k: label(k, several_res, several_ctrl) for k in groups}
            p = os.path.join(args.out, f"explored_volume_{world}.png")
            plot_curves(groups, "explored_volume_m3", "explored volume (m³)", f"{world}: explored volume", p, args.band, labels)
            written.append(p)
            p = os.path.join(args.out, f"distance_{world}.png")
            plot_curves(groups, "distance_m", "distance flown (m)", f"{world}: distance", p, args.band, labels)
            written.append(p)
            p = os.path.join(args.out, f"volume_vs_resolution_{world}.png")
            plot_resolution(wruns, p)
            written.append(p)
            p = os.path.join(args.out, f"stage_times_{world}.png")
            plot_stages(groups, p, labels)
            written.append(p)
        print(f"plot.py: {len(runs)} run(s), {len(by_world)} world(s)")
        for p in written:
            print("  " + p)
    except InputError as e:
        print(f"plot.py: error: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
