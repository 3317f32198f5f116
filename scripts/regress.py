#!/usr/bin/python3
"""Regression check of cavebench results against the committed reference set.

The set and its per-metric tolerances (with the reason for each) are defined in
results/reference/manifest.yaml; the reference results (summary.json, timeseries.csv per run) sit
beside it. Subcommands:

  generate --binary BIN --out DIR     run every manifest entry into DIR/<name>
  compare NEW [--reference REF]       compare NEW/<name> against REF/<name>; exit 1 on a regression
          [--plot FILE.png]           and write an overlay plot of reference against new curves
  check --binary BIN --work DIR       generate into DIR, then compare (the CI check, run by ctest)
  update --binary BIN                 regenerate the reference set in place (commit the result)
  selftest --work DIR                 the reference passes against itself; doctored copies fail

Exit codes: 0 pass, 1 regression, 2 bad input (missing run, malformed file).
"""
import argparse
import copy
import csv
import json
import math
import os
import shutil
import subprocess
import sys
import time

import yaml

from cavebench_results import InputError, read_summary, read_timeseries

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DEFAULT_REFERENCE = os.path.join(REPO, "results", "reference")
KEPT_FILES = ["summary.json", "timeseries.csv"]


def load_manifest(reference):
    path = os.path.join(reference, "manifest.yaml")
    try:
        with open(path) as f:
            m = yaml.safe_load(f)
    except OSError as e:
        raise InputError(f"{path}: cannot read ({e.strerror})")
    except yaml.YAMLError as e:
        raise InputError(f"{path}: malformed YAML ({e})")
    if not isinstance(m, dict) or not isinstance(m.get("runs"), list) or not m["runs"]:
        raise InputError(f"{path}: expected a non-empty 'runs' list")
    for i, r in enumerate(m["runs"]):
        if not isinstance(r, dict) or "name" not in r or "scenario" not in r:
            raise InputError(f"{path}: runs[{i}]: expected name and scenario")
    for key, tol in (m.get("tolerances") or {}).items():
        if not isinstance(tol, dict) or not ({"equal", "rel", "abs"} & tol.keys()):
            raise InputError(f"{path}: tolerances.{key}: expected one of equal, rel, abs")
    return m


# --------------------------------------------------------------------------------------------------
# Running

def generate(binary, out, manifest, quiet=False):
    if not os.path.isfile(binary):
        raise InputError(f"{binary}: no such binary")
    os.makedirs(out, exist_ok=True)
    for r in manifest["runs"]:
        d = os.path.join(out, r["name"])
        shutil.rmtree(d, ignore_errors=True)
        cmd = [os.path.abspath(binary), "run", r["scenario"], "--out", d, "--quiet"]
        for s in r.get("set") or []:
            cmd += ["--set", str(s)]
        t0 = time.monotonic()
        p = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True)
        if p.returncode != 0:
            raise InputError(f"{r['name']}: `{' '.join(cmd)}` exited {p.returncode}:\n{p.stderr}")
        if not quiet:
            print(f"regress.py: ran {r['name']} in {time.monotonic() - t0:.1f} s")


# --------------------------------------------------------------------------------------------------
# Comparing

def within(tol, ref, new):
    """(ok, allowed) for one value under one tolerance entry."""
    if "equal" in tol:
        return ref == new, "equal"
    if ref is None or new is None:
        return ref == new, "present"
    ref, new = float(ref), float(new)
    if math.isnan(ref) or math.isnan(new):
        return math.isnan(ref) and math.isnan(new), "nan"
    if "rel" in tol:
        allowed = max(tol["rel"] * abs(ref), tol.get("min", 0.0))
        return abs(new - ref) <= allowed, f"±{allowed:.4g} ({100 * tol['rel']:g} %)"
    allowed = tol["abs"]
    return abs(new - ref) <= allowed, f"±{allowed:g}"


def fmt(v):
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def compare_run(name, ref_dir, new_dir, manifest):
    """Returns a list of (what, ref, new, allowed, ok)."""
    rows = []
    ref_s = read_summary(os.path.join(ref_dir, "summary.json"))
    new_path = os.path.join(new_dir, "summary.json")
    if not os.path.exists(new_path):
        return [("run", "present", "missing", "present", False)]
    new_s = read_summary(new_path)
    tols = manifest.get("tolerances") or {}
    for key, tol in tols.items():
        if key not in ref_s:
            continue
        ok, allowed = within(tol, ref_s.get(key), new_s.get(key))
        rows.append((key, ref_s.get(key), new_s.get(key), allowed, ok))
    new_cps = {round(float(c["t_s"]), 6): c for c in new_s.get("checkpoints") or []}
    for c in ref_s.get("checkpoints") or []:
        t = round(float(c["t_s"]), 6)
        n = new_cps.get(t)
        if n is None:
            rows.append((f"checkpoint {t:g} s", "present", "missing", "present", False))
            continue
        if c.get("reached") != n.get("reached"):
            rows.append((f"checkpoint {t:g} s reached", c.get("reached"), n.get("reached"), "equal", False))
        for f in manifest.get("checkpoint_fields") or []:
            if f in c and f in tols:
                ok, allowed = within(tols[f], c[f], n.get(f))
                rows.append((f"checkpoint {t:g} s {f}", c[f], n.get(f), allowed, ok))
    ref_ts = read_timeseries(os.path.join(ref_dir, "timeseries.csv"))
    new_ts = read_timeseries(os.path.join(new_dir, "timeseries.csv"))
    for col, tol in (manifest.get("curves") or {}).items():
        if col not in ref_ts:
            continue
        if col not in new_ts:
            rows.append((f"curve {col}", "present", "missing", "present", False))
            continue
        ref_by_t = {round(t, 6): v for t, v in zip(ref_ts["t_s"], ref_ts[col])}
        diffs = [abs(v - ref_by_t[round(t, 6)]) for t, v in zip(new_ts["t_s"], new_ts[col])
                 if round(t, 6) in ref_by_t and not math.isnan(v) and not math.isnan(ref_by_t[round(t, 6)])]
        final = next((v for v in reversed(ref_ts[col]) if not math.isnan(v)), 0.0)
        allowed = max(tol["rel_of_final"] * abs(final), 1e-9)
        worst = max(diffs) if diffs else math.inf
        rows.append((f"curve {col} max |diff| over {len(diffs)} s", 0.0, worst, f"≤{allowed:.4g}",
                     worst <= allowed))
    return rows


def overlay_plot(results, reference, new, manifest, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    cols = [c for c in (manifest.get("curves") or {"explored_volume_m3": {}, "distance_m": {}})]
    runs = manifest["runs"]
    fig, axes = plt.subplots(len(runs), len(cols), figsize=(4.5 * len(cols), 2.6 * len(runs)),
                             squeeze=False)
    for i, r in enumerate(runs):
        name = r["name"]
        ok = all(row[4] for row in results.get(name, []))
        ref_ts = read_timeseries(os.path.join(reference, name, "timeseries.csv"))
        new_file = os.path.join(new, name, "timeseries.csv")
        new_ts = read_timeseries(new_file) if os.path.exists(new_file) else None
        for j, col in enumerate(cols):
            ax = axes[i][j]
            ax.plot(ref_ts["t_s"], ref_ts.get(col, []), "k--", lw=1.5, label="reference")
            if new_ts is not None and col in new_ts:
                ax.plot(new_ts["t_s"], new_ts[col], color="tab:green" if ok else "tab:red", lw=1,
                        label="new")
            ax.set_title(f"{name}: {col} ({'pass' if ok else 'FAIL'})", fontsize=8)
            ax.set_xlabel("time (s)", fontsize=7)
            ax.tick_params(labelsize=7)
            ax.grid(alpha=0.3)
            if i == 0 and j == 0:
                ax.legend(fontsize=7)
    fig.tight_layout()
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    fig.savefig(path, dpi=100)
    plt.close(fig)


def compare(new, reference, plot=None, quiet=False):
    manifest = load_manifest(reference)
    results = {}
    failed = []
    for r in manifest["runs"]:
        name = r["name"]
        ref_dir = os.path.join(reference, name)
        if not os.path.isdir(ref_dir):
            raise InputError(f"{ref_dir}: reference run missing (regenerate with `regress.py update`)")
        rows = compare_run(name, ref_dir, os.path.join(new, name), manifest)
        results[name] = rows
        bad = [row for row in rows if not row[4]]
        if bad:
            failed.append(name)
        if not quiet or bad:
            print(f"{name}: {'REGRESSION' if bad else 'ok'} ({len(rows) - len(bad)}/{len(rows)} within tolerance)")
            for what, ref, nv, allowed, ok in rows:
                if not ok or not quiet:
                    print(f"  {'  ' if ok else '!!'} {what:<40} ref {fmt(ref):>12}  new {fmt(nv):>12}  {allowed}")
    if plot:
        overlay_plot(results, reference, new, manifest, plot)
        if not quiet:
            print(f"regress.py: overlay plot {plot}")
    print(f"regress.py: {len(manifest['runs']) - len(failed)}/{len(manifest['runs'])} runs pass"
          + (f"; regressions: {', '.join(failed)}" if failed else ""))
    return 1 if failed else 0


def update(binary, reference):
    manifest = load_manifest(reference)
    tmp = os.path.join(reference, ".update_tmp")
    shutil.rmtree(tmp, ignore_errors=True)
    generate(binary, tmp, manifest)
    for r in manifest["runs"]:
        d = os.path.join(reference, r["name"])
        shutil.rmtree(d, ignore_errors=True)
        os.makedirs(d)
        for f in KEPT_FILES:
            shutil.copy(os.path.join(tmp, r["name"], f), os.path.join(d, f))
    shutil.rmtree(tmp)
    print(f"regress.py: updated {len(manifest['runs'])} reference runs in {reference}")
    return 0


def selftest(work, reference):
    """The reference passes against itself; each doctored copy must fail."""
    manifest = load_manifest(reference)
    if compare(reference, reference, quiet=True) != 0:
        print("selftest: the reference does not pass against itself")
        return 1
    name = manifest["runs"][0]["name"]
    doctors = {
        "explored_volume_m3 +10 %": lambda s: s.update(explored_volume_m3=s["explored_volume_m3"] * 1.10),
        "one more collision": lambda s: s.update(collisions=s["collisions"] + 1),
        "status changed": lambda s: s.update(status="collision"),
        "coverage -0.05": lambda s: s.update(coverage=s["coverage"] - 0.05),
    }
    bad = 0
    for what, doctor in doctors.items():
        d = os.path.join(work, "doctored")
        shutil.rmtree(d, ignore_errors=True)
        shutil.copytree(reference, d)
        p = os.path.join(d, name, "summary.json")
        s = read_summary(p)
        doctor(s)
        with open(p, "w") as f:
            json.dump(s, f, indent=2)
        rc = compare(d, reference, quiet=True)
        print(f"selftest: doctored summary ({what}): compare exited {rc} "
              f"({'caught' if rc == 1 else 'NOT CAUGHT'})")
        bad += rc != 1
    # A doctored curve (timeseries) fails too.
    d = os.path.join(work, "doctored")
    shutil.rmtree(d, ignore_errors=True)
    shutil.copytree(reference, d)
    p = os.path.join(d, name, "timeseries.csv")
    with open(p, newline="") as f:
        rows = list(csv.reader(f))
    k = rows[0].index("explored_volume_m3")
    mid = len(rows) // 2
    rows[mid][k] = str(float(rows[mid][k]) * 1.5 + 50)
    with open(p, "w", newline="") as f:
        csv.writer(f).writerows(rows)
    rc = compare(d, reference, quiet=True, plot=os.path.join(work, "doctored_overlay.png"))
    print(f"selftest: doctored curve: compare exited {rc} ({'caught' if rc == 1 else 'NOT CAUGHT'})")
    bad += rc != 1
    return 1 if bad else 0


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    g = sub.add_parser("generate")
    g.add_argument("--binary", required=True)
    g.add_argument("--out", required=True)
    g.add_argument("--reference", default=DEFAULT_REFERENCE)
    c = sub.add_parser("compare")
    c.add_argument("new")
    c.add_argument("--reference", default=DEFAULT_REFERENCE)
    c.add_argument("--plot")
    k = sub.add_parser("check")
    k.add_argument("--binary", required=True)
    k.add_argument("--work", required=True)
    k.add_argument("--reference", default=DEFAULT_REFERENCE)
    u = sub.add_parser("update")
    u.add_argument("--binary", required=True)
    u.add_argument("--reference", default=DEFAULT_REFERENCE)
    s = sub.add_parser("selftest")
    s.add_argument("--work", required=True)
    s.add_argument("--reference", default=DEFAULT_REFERENCE)
    a = ap.parse_args(argv)
    try:
        if a.cmd == "generate":
            generate(a.binary, a.out, load_manifest(a.reference))
            return 0
        if a.cmd == "compare":
            return compare(a.new, a.reference, plot=a.plot)
        if a.cmd == "check":
            runs = os.path.join(a.work, "runs")
            generate(a.binary, runs, load_manifest(a.reference))
            return compare(runs, a.reference, plot=os.path.join(a.work, "overlay.png"))
        if a.cmd == "update":
            return update(a.binary, a.reference)
        if a.cmd == "selftest":
            os.makedirs(a.work, exist_ok=True)
            return selftest(a.work, a.reference)
    except InputError as e:
        print(f"regress.py: error: {e}", file=sys.stderr)
        return 2
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
