#!/usr/bin/python3
"""The refactoring gate: a change that restructures code must not change a single flight.

  record --binary BIN --out DIR [-j N] [--quick] [--only REGEX]
                                                   fly the gate's missions with BIN into DIR
  compare BEFORE AFTER                             exit 1 unless every mission is the same

The missions: every run of the regression reference set (results/reference/manifest.yaml), the
1200 s REF benchmark (scenarios/profile_ref.yaml) with the map pipeline on and off, every cell of
scenarios/safety_sweep.yaml, and the REF smoke mission with timing.parallel_stages=false (the
serial loop). `--quick` leaves out the two 1200 s benchmark missions. Every mission runs with
outputs.wall_clock_columns=false, outputs.save_map=true and --verbose (its decision trace).

Two recordings are the same when, for every mission, trajectory.csv, timeseries.csv and map.bt
are byte-identical, the decision trace is identical once the wall time of each path plan is
removed from it, and summary.json is equal apart from what measures the host rather than the
flight: wall times, real-time factor, peak memory, stage times, controller solve times and
provenance. Record BEFORE with the binary before the change and AFTER with the binary after it,
both from the same checkout (the scenarios are read from this repository).

Exit codes: 0 the same, 1 a difference (each one is printed), 2 bad input (a missing recording,
a mission that failed to run).
"""
import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor

import yaml

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
COMMON_SET = ["outputs.wall_clock_columns=false", "outputs.save_map=true"]
BYTE_FILES = ["trajectory.csv", "timeseries.csv", "map.bt"]
# summary.json keys that measure the host, not the flight.
HOST_KEYS = {"wall_time_s", "real_time_factor", "peak_rss_mb", "stage_times", "provenance"}
HOST_CONTROLLER_KEYS = {"solve_ms_median", "solve_ms_p99", "solve_ms_max"}
# The trace's only wall-clock figure: the time a path plan took.
PLAN_TIME = re.compile(r", [-+0-9.eE]+ ms$")


class GateError(Exception):
    pass


def json_value(v):
    """A plan.json override value as `--set` takes it (YAML flow syntax)."""
    if isinstance(v, str):
        return v
    return json.dumps(v)


def missions(binary, quick):
    """[(name, scenario, [set...])] in a fixed order."""
    out = []
    with open(os.path.join(REPO, "results", "reference", "manifest.yaml")) as f:
        manifest = yaml.safe_load(f)
    for r in manifest["runs"]:
        out.append(("reference-" + r["name"], r["scenario"], [str(s) for s in r.get("set") or []]))
    if not quick:
        out.append(("profile_ref-pipeline", "scenarios/profile_ref.yaml", ["timing.map_pipeline=true"]))
        out.append(("profile_ref-serial", "scenarios/profile_ref.yaml", ["timing.map_pipeline=false"]))
    with tempfile.TemporaryDirectory() as tmp:
        plan_dir = os.path.join(tmp, "plan")
        p = subprocess.run([binary, "sweep", "scenarios/safety_sweep.yaml", "--plan", "--out", plan_dir],
                           cwd=REPO, capture_output=True, text=True)
        if p.returncode != 0:
            raise GateError(f"cannot plan scenarios/safety_sweep.yaml: {p.stderr.strip()}")
        with open(os.path.join(plan_dir, "plan.json")) as f:
            plan = json.load(f)
    for c in plan["cells"]:
        sets = [f"{k}={json_value(v)}" for k, v in c["overrides"].items()]
        out.append(("safety_sweep-" + c["id"], "scenarios/safety_sweep.yaml", sets))
    out.append(("smoke_ref-serial", "scenarios/smoke_ref.yaml", ["timing.parallel_stages=false"]))
    return out


def fly(binary, out, mission):
    name, scenario, sets = mission
    d = os.path.join(out, name)
    os.makedirs(d, exist_ok=True)
    cmd = [binary, "run", scenario, "--out", d, "--verbose"]
    for s in sets + COMMON_SET:
        cmd += ["--set", s]
    with open(os.path.join(d, "trace.txt"), "w") as err, open(os.path.join(d, "stdout.txt"), "w") as so:
        rc = subprocess.run(cmd, cwd=REPO, stdout=so, stderr=err).returncode
    if rc != 0:
        raise GateError(f"{name}: `{' '.join(cmd)}` exited {rc} (see {d}/trace.txt)")
    return name


def record(args):
    binary = os.path.abspath(args.binary)
    if not os.path.isfile(binary):
        raise GateError(f"{args.binary}: no such binary")
    ms = missions(binary, args.quick)
    if args.only:
        ms = [m for m in ms if re.search(args.only, m[0])]
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "missions.json"), "w") as f:
        json.dump([{"name": n, "scenario": s, "set": st} for n, s, st in ms], f, indent=1)
    with ThreadPoolExecutor(max_workers=args.jobs) as pool:
        for name in pool.map(lambda m: fly(binary, args.out, m), ms):
            print(f"gate.py: flew {name}", flush=True)
    return 0


def strip_summary(s):
    s = {k: v for k, v in s.items() if k not in HOST_KEYS}
    if isinstance(s.get("controller"), dict):
        s["controller"] = {k: v for k, v in s["controller"].items() if k not in HOST_CONTROLLER_KEYS}
    return s


def trace_lines(path):
    with open(path) as f:
        return [PLAN_TIME.sub("", line.rstrip("\n")) for line in f]


def first_difference(a, b):
    for i, (x, y) in enumerate(zip(a, b)):
        if x != y:
            return i
    return min(len(a), len(b))


def compare_mission(before, after, name):
    diffs = []
    a, b = os.path.join(before, name), os.path.join(after, name)
    if not os.path.isdir(b):
        return [f"{name}: not in {after}"]
    for fname in BYTE_FILES:
        pa, pb = os.path.join(a, fname), os.path.join(b, fname)
        if os.path.exists(pa) != os.path.exists(pb):
            diffs.append(f"{name}/{fname}: present in one recording only")
        elif os.path.exists(pa):
            with open(pa, "rb") as fa, open(pb, "rb") as fb:
                da, db = fa.read(), fb.read()
            if da != db:
                at = first_difference(da, db)
                line = da[:at].count(b"\n") + 1
                diffs.append(f"{name}/{fname}: differs from byte {at} (line {line})")
    ta, tb = trace_lines(os.path.join(a, "trace.txt")), trace_lines(os.path.join(b, "trace.txt"))
    if ta != tb:
        i = first_difference(ta, tb)
        diffs.append(f"{name}/trace.txt: differs at line {i + 1}:\n  before: {ta[i] if i < len(ta) else '(end)'}"
                     f"\n  after:  {tb[i] if i < len(tb) else '(end)'}")
    with open(os.path.join(a, "summary.json")) as fa, open(os.path.join(b, "summary.json")) as fb:
        sa, sb = strip_summary(json.load(fa)), strip_summary(json.load(fb))
    for key in sorted(set(sa) | set(sb)):
        if sa.get(key) != sb.get(key):
            va, vb = json.dumps(sa.get(key))[:200], json.dumps(sb.get(key))[:200]
            diffs.append(f"{name}/summary.json: {key}: {va} -> {vb}")
    return diffs


def compare(args):
    for d in (args.before, args.after):
        if not os.path.isfile(os.path.join(d, "missions.json")):
            raise GateError(f"{d}: no missions.json here: not a recording of `gate.py record`")
    with open(os.path.join(args.before, "missions.json")) as f:
        names = [m["name"] for m in json.load(f)]
    failed = 0
    for name in names:
        diffs = compare_mission(args.before, args.after, name)
        if diffs:
            failed += 1
            for d in diffs:
                print(f"DIFFERENT {d}")
        else:
            print(f"same      {name}")
    print(f"gate.py: {len(names) - failed} of {len(names)} missions the same")
    return 1 if failed else 0


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("record")
    r.add_argument("--binary", required=True)
    r.add_argument("--out", required=True)
    r.add_argument("-j", "--jobs", type=int, default=2)
    r.add_argument("--quick", action="store_true", help="leave out the two 1200 s benchmark missions")
    r.add_argument("--only", metavar="REGEX", help="fly only the missions whose name matches")
    c = sub.add_parser("compare")
    c.add_argument("before")
    c.add_argument("after")
    args = ap.parse_args()
    try:
        return record(args) if args.cmd == "record" else compare(args)
    except (GateError, OSError, json.JSONDecodeError, yaml.YAMLError) as e:
        print(f"gate.py: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
