#!/usr/bin/python3
"""Side-by-side snapshots of several runs, each panel labelled with its planner, the time and what
had been explored and flown by then (from the run's own files; nothing is drawn here but the
labels: the images are the runs' snapshot_*.png, rendered by `cavebench` off-screen).

Usage: scripts/panels.py RUN_DIR [RUN_DIR...] --out FILE.png [--time T]
Each panel is the run's latest snapshot taken at or before T (default: its last snapshot); the
label's volume and distance are timeseries.csv's values at that snapshot's time. Panels are in the
order given. A run without a snapshot, summary.json or timeseries.csv is an error naming the file.
"""
import argparse
import glob
import math
import os
import re
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.image as mpimg  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402

import cavebench_results as results  # noqa: E402
from cavebench_results import InputError, read_summary  # noqa: E402

SNAPSHOT = re.compile(r"snapshot_(\d+(?:\.\d+)?)s\.png$")


def snapshot_at(run_dir, t_max):
    """(time, path) of the run's latest snapshot at or before t_max (None: the last one)."""
    shots = []
    for path in glob.glob(os.path.join(run_dir, "snapshot_*s.png")):
        m = SNAPSHOT.search(os.path.basename(path))
        if m:
            shots.append((float(m.group(1)), path))
    shots = [s for s in shots if t_max is None or s[0] <= t_max + 1e-9]
    if not shots:
        when = "" if t_max is None else f" at or before {t_max:g} s"
        raise InputError(f"{run_dir}: no snapshot_*.png{when} (outputs.snapshots_s)")
    return max(shots)


def value_at(series, column, t, path):
    """The column's value in the last row at or before t."""
    if column not in series:
        raise InputError(f"{path}: no column {column}")
    best = None
    for ts, v in zip(series["t_s"], series[column]):
        if ts <= t + 1e-9 and not math.isnan(v):
            best = v
    return best


def label(run_dir, t_max):
    summary_path = os.path.join(run_dir, "summary.json")
    series_path = os.path.join(run_dir, "timeseries.csv")
    summary = read_summary(summary_path)
    t, png = snapshot_at(run_dir, t_max)
    series = results.read_timeseries(series_path)
    volume = value_at(series, "explored_volume_m3", t, series_path)
    distance = value_at(series, "distance_m", t, series_path)
    planner = summary.get("planner", "?")
    parts = [f"t = {t:g} s"]
    if volume is not None:
        parts.append(f"{volume:,.0f} m³ explored")
    if distance is not None:
        parts.append(f"{distance:,.0f} m flown")
    return png, planner, ", ".join(parts), summary.get("world", "")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="+", help="run directories, one panel each, in this order")
    ap.add_argument("--out", required=True, help="PNG file to write")
    ap.add_argument("--time", type=float, default=None, help="latest snapshot time to show (s)")
    args = ap.parse_args()
    try:
        panels = [label(r, args.time) for r in args.runs]
        images = [mpimg.imread(png) for png, *_ in panels]
    except (InputError, OSError, ValueError) as e:
        print(f"panels.py: {e}", file=sys.stderr)
        return 2
    h, w = images[0].shape[:2]
    n = len(images)
    worlds = sorted({p[3] for p in panels if p[3]})
    title_in = 0.6 if worlds else 0.0  # a strip above the panels' titles for the world's name
    height_in = h / 100 + 0.9 + title_in
    fig, axes = plt.subplots(1, n, figsize=(n * w / 100, height_in), dpi=100, squeeze=False)
    for ax, img, (_, planner, text, _) in zip(axes[0], images, panels):
        ax.imshow(img)
        ax.set_axis_off()
        ax.set_title(f"{planner}\n{text}", fontsize=20)
    if worlds:
        fig.suptitle(", ".join(worlds), fontsize=22)
    fig.tight_layout(rect=(0, 0, 1, 1 - title_in / height_in))
    tmp = args.out + ".tmp.png"
    fig.savefig(tmp)
    os.replace(tmp, args.out)  # nothing half-written at --out
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
