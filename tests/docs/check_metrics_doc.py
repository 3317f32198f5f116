#!/usr/bin/env python3
"""Checks docs/metrics.md against what the binary writes.

Usage: check_metrics_doc.py CAVEBENCH SOURCE_DIR WORK_DIR

Runs a short mission (with a snapshot asked for, so the snapshot keys appear) and `cavebench table`
on its directory, then fails when
  - the header of timeseries.csv, trajectory.csv, table_runs.csv, table_ratios.csv or the fixed
    columns of table.csv
    differ from the columns docs/metrics.md lists for them (names and order);
  - summary.json holds a key that docs/metrics.md does not document, or docs/metrics.md documents
    a summary key the run did not write (unless its definition says "present only when", or it is
    a key of the elements of an array the run left empty);
  - the keys of summary.json's `config` differ from the keys docs/scenario-keys.md lists.

docs/metrics.md's columns and keys are the first cells, in backticks, of the rows of its tables; a
table belongs to the file named by the latest `## FILE` heading or by a paragraph opening with
`` `FILE`, one row``.
"""
import csv
import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

FILES = ("timeseries.csv", "trajectory.csv", "summary.json", "table.csv", "table_runs.csv", "table_ratios.csv")


def documented(metrics_md):
    """{file: [(name, definition), ...]} in the order of the document."""
    out = {f: [] for f in FILES}
    context = None
    for line in metrics_md.read_text(encoding="utf-8").splitlines():
        m = re.match(r"^## (\S+)\s*$", line)
        if m:
            context = m.group(1) if m.group(1) in FILES else None
            continue
        if line.startswith("## "):
            context = None
            continue
        m = re.match(r"^`([^`]+)`, one row", line)
        if m:
            context = m.group(1) if m.group(1) in FILES else None
            continue
        m = re.match(r"^\| `([^`]+)` \|(.*)$", line)
        if m and context:
            out[context].append((m.group(1), m.group(2)))
    return out


def scenario_keys(keys_md):
    keys = []
    for line in keys_md.read_text(encoding="utf-8").splitlines():
        m = re.match(r"^\| `([^`]+)` \|", line)
        if m:
            keys.append(m.group(1))
    return keys


def flatten(value, path, out, nonempty_arrays):
    """Paths of a summary: object keys joined with '.', array elements as '[]'."""
    if isinstance(value, dict):
        for k, v in value.items():
            flatten(v, f"{path}.{k}" if path else k, out, nonempty_arrays)
    elif isinstance(value, list):
        out.add(path)
        if value:
            nonempty_arrays.add(path)
        for e in value:
            if isinstance(e, dict):
                flatten(e, path + "[]", out, nonempty_arrays)
    else:
        out.add(path)


def leaves(value, path, out):
    """Dotted paths of the scalar and list leaves of a configuration (lists are leaves, and so is an
    empty mapping: a free-form block such as planner.plugin.options with nothing in it)."""
    if isinstance(value, dict) and value:
        for k, v in value.items():
            leaves(v, f"{path}.{k}" if path else k, out)
    else:
        out.append(path)


def header(path):
    with open(path, newline="", encoding="utf-8") as f:
        return next(csv.reader(f))


def main():
    binary, source, work = sys.argv[1], Path(sys.argv[2]), Path(sys.argv[3])
    shutil.rmtree(work, ignore_errors=True)  # `cavebench table` reads every summary below it
    run_dir = work / "run"
    subprocess.run(
        [binary, "run", str(source / "scenarios/smoke_ref.yaml"), "--quiet", "--out", str(run_dir),
         "--set", "mission.duration_s=6", "--set", "mission.checkpoints_s=[2,6]", "--set", "mission.return_home=false",
         "--set", "outputs.snapshots_s=[3]"],
        check=True, stdout=subprocess.DEVNULL)
    subprocess.run([binary, "table", str(work)], check=True, stdout=subprocess.DEVNULL)

    doc = documented(source / "docs/metrics.md")
    errors = []

    def same_columns(name, got):
        want = [n for n, _ in doc[name]]
        if got != want:
            errors.append(f"{name}: the file's columns {got}\n  differ from docs/metrics.md's {want}")

    same_columns("timeseries.csv", header(run_dir / "timeseries.csv"))
    same_columns("trajectory.csv", header(run_dir / "trajectory.csv"))
    same_columns("table_runs.csv", header(work / "table_runs.csv"))
    same_columns("table_ratios.csv", header(work / "table_ratios.csv"))
    table = header(work / "table.csv")
    # Between `group` and `n` sit the keys that label the groups: one run, so the planner alone.
    if table[2:3] != ["planner"]:
        errors.append(f"table.csv: expected the group key column 'planner' after 'group', got {table}")
    same_columns("table.csv", table[:2] + table[3:])

    summary = json.loads((run_dir / "summary.json").read_text(encoding="utf-8"))
    config = summary.pop("config")
    written, nonempty = set(), set()
    flatten(summary, "", written, nonempty)
    written.add("config")
    docs = {n: d for n, d in doc["summary.json"]}
    for key in sorted(written - docs.keys()):
        errors.append(f"summary.json: key '{key}' is not documented in docs/metrics.md")
    for key, definition in docs.items():
        if key in written or "present only when" in definition:
            continue
        if "[]" in key and key[: key.rindex("[]")] not in nonempty:
            continue  # an element key of an array this run left empty
        errors.append(f"docs/metrics.md documents summary.json key '{key}', which the run did not write")

    config_keys = []
    leaves(config, "", config_keys)
    listed = scenario_keys(source / "docs/scenario-keys.md")
    for key in sorted(set(config_keys) - set(listed)):
        errors.append(f"summary.json: config key '{key}' is not in docs/scenario-keys.md")
    for key in sorted(set(listed) - set(config_keys)):
        errors.append(f"docs/scenario-keys.md lists '{key}', which summary.json's config does not hold")

    for e in errors:
        print("error:", e, file=sys.stderr)
    if not errors:
        print(f"docs/metrics.md documents every column and key: {len(written)} summary keys, "
              f"{len(config_keys)} configuration keys")
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())
