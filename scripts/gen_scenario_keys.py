#!/usr/bin/env python3
"""Writes docs/scenario-keys.md from `cavebench options`.

Usage:
  scripts/gen_scenario_keys.py [--binary build/cavebench] [--out docs/scenario-keys.md]
  scripts/gen_scenario_keys.py --check docs/scenario-keys.md [--binary ...]

The scenario keys are documented once, in the code (each option's Visit() in the module it
configures); `cavebench options` lists them and this script turns that list into a Markdown page.
--check regenerates the page and exits 1, with a diff, when the committed file differs (the ctest
Docs.ScenarioKeysCurrent). After a key is added, removed or re-documented, run the script once and
commit the page.

`cavebench options` prints one line per key: two spaces, `KEY = DEFAULT` padded to a common column,
the description, and ` [CONSTRAINT]` when the key has one. A line that does not fit that form is an
error: the parser must follow the format, not guess.
"""
import argparse
import difflib
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

HEADER = """\
# Scenario keys

Every key a scenario file can set, with its default, its constraint and what it does. A scenario is
a YAML file of blocks (`mission:`, `vehicle:`, `sensor:`, ...); a key it leaves out keeps its
default, and an unknown key or a value outside its constraint ends the run with one message naming
the file and the key (exit code 2). Any key can be overridden on the command line by its dotted
path, `--set map.resolution_m=0.3`, and is checked in the same way. `cavebench dump-config
SCENARIO` prints the resolved configuration (`--diff`: only what differs from the defaults), and
every run records it in `summary.json` as `config` (see [metrics.md](metrics.md)).

This page is generated from `cavebench options` by `scripts/gen_scenario_keys.py`; do not edit it
by hand. The descriptions live in the code, beside each option; the test
`Docs.ScenarioKeysCurrent` fails when this page is not what the script writes.
"""

# The constraint at the end of a line, as Check::Describe() words it.
CONSTRAINT = re.compile(r" \[((?:one of |a list of at least |a number|a value).*)\]$")


class FormatError(Exception):
    pass


def parse(text):
    """[(key, default, description, constraint)] from the text of `cavebench options`."""
    lines = [l for l in text.splitlines() if l.strip()]
    if not lines:
        raise FormatError("`cavebench options` printed nothing")
    for l in lines:
        if not l.startswith("  ") or l[2] == " " or " = " not in l:
            raise FormatError(f"unexpected line (expected '  KEY = DEFAULT  DESCRIPTION'): {l!r}")
    # The descriptions start at one column: the first column at which every line has two spaces
    # before it and none at it (a line whose description is empty may end there).
    start = None
    for c in range(4, max(len(l) for l in lines) + 1):
        if all(l[c - 2:c] == "  " and (len(l) == c or l[c] != " ") for l in lines):
            start = c
            break
    if start is None:
        raise FormatError("no common description column in `cavebench options`")
    out = []
    for l in lines:
        head, rest = l[2:start].rstrip(), l[start:]
        key, default = head.split(" = ", 1)
        if not re.fullmatch(r"[A-Za-z0-9_.]+", key):
            raise FormatError(f"unexpected key {key!r} in line {l!r}")
        m = CONSTRAINT.search(rest)
        constraint = m.group(1) if m else ""
        description = rest[: m.start()] if m else rest
        out.append((key, shortest(default), description.strip(), constraint))
    return out


def shortest(default):
    """Numbers as the shortest text that reads back to the same double (the listing prints 17
    significant digits: 0.40000000000000002 is 0.4)."""
    return re.sub(r"-?\d+\.\d{15,}(?:e[-+]?\d+)?", lambda m: repr(float(m.group(0))), default)


def cell(text):
    return text.replace("|", "\\|")


def code(text):
    if not text:
        return ""
    fence = "``" if "`" in text else "`"
    pad = " " if fence == "``" else ""
    return f"{fence}{pad}{text}{pad}{fence}"


def markdown(entries):
    blocks = {}
    for key, default, description, constraint in entries:
        block = key.split(".", 1)[0] if "." in key else ""
        blocks.setdefault(block, []).append((key, default, description, constraint))
    out = [HEADER]
    for block, rows in blocks.items():
        out.append(f"\n## {code(block) if block else 'Top level'}\n\n")
        out.append("| key | default | constraint | description |\n|---|---|---|---|\n")
        for key, default, description, constraint in rows:
            out.append(f"| `{key}` | {cell(code(default))} | {cell(constraint)} | {cell(description)} |\n")
    return "".join(out)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--binary", default=str(ROOT / "build" / "cavebench"), help="the cavebench binary")
    ap.add_argument("--out", default=str(ROOT / "docs" / "scenario-keys.md"), help="file to write")
    ap.add_argument("--check", metavar="FILE", help="compare with FILE instead of writing; exit 1 if it differs")
    args = ap.parse_args()
    try:
        text = subprocess.run([args.binary, "options"], check=True, capture_output=True, text=True).stdout
        page = markdown(parse(text))
    except (OSError, subprocess.CalledProcessError, FormatError) as e:
        print(f"gen_scenario_keys.py: error: {e}", file=sys.stderr)
        return 2
    if args.check:
        try:
            committed = Path(args.check).read_text(encoding="utf-8")
        except OSError as e:
            print(f"gen_scenario_keys.py: error: {args.check}: {e.strerror}", file=sys.stderr)
            return 2
        if committed == page:
            return 0
        sys.stdout.writelines(difflib.unified_diff(committed.splitlines(True), page.splitlines(True),
                                                   args.check, "cavebench options"))
        print(f"{args.check} is not current: run scripts/gen_scenario_keys.py and commit it", file=sys.stderr)
        return 1
    Path(args.out).write_text(page, encoding="utf-8")
    print(f"wrote {args.out} ({len(page.splitlines())} lines)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
