"""Readers of cavebench result files (summary.json, timeseries.csv), shared by plot.py and
regress.py. Bad files raise InputError naming the file (and line and column)."""

import csv
import json
import math


class InputError(Exception):
    pass


def read_summary(path):
    try:
        with open(path) as f:
            return json.load(f)
    except OSError as e:
        raise InputError(f"{path}: cannot read ({e.strerror})")
    except json.JSONDecodeError as e:
        raise InputError(f"{path}: malformed JSON ({e})")


def read_timeseries(path):
    """Returns {column: [float]} from a timeseries.csv; empty cells are NaN."""
    try:
        with open(path, newline="") as f:
            rows = list(csv.reader(f))
    except OSError as e:
        raise InputError(f"{path}: cannot read ({e.strerror})")
    if not rows or not rows[0] or rows[0][0] != "t_s":
        raise InputError(f"{path}: expected a header starting with t_s")
    header = rows[0]
    cols = {h: [] for h in header}
    for n, row in enumerate(rows[1:], start=2):
        if not row:
            continue
        if len(row) != len(header):
            raise InputError(f"{path}: line {n}: {len(row)} fields, the header has {len(header)}")
        for h, cell in zip(header, row):
            try:
                cols[h].append(float(cell) if cell.strip() else math.nan)
            except ValueError:
                raise InputError(f"{path}: line {n}: column {h}: expected a number (got {cell!r})")
    return cols
