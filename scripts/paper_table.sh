#!/usr/bin/env bash
# Regenerates results/paper_table/: the REF paper's table (explored volume and distance at 100,
# 300, 600, 900 and 1200 s, five seeds, REF/mbplanner ratio beside the paper's) on the paper's own
# cave (scenarios/paper_table.yaml, worlds/ltu_cave.yaml) and on the larger generated cave
# (scenarios/paper_table_generated.yaml, worlds/paper_cave_large.yaml). Per world it writes
#   results/paper_table/<world>/table.md, table.csv, table_runs.csv, table_ratios.csv
#   results/paper_table/<world>/plots/   explored volume and distance against time, per planner
#   results/paper_table/<world>/snapshots.png  one labelled panel per planner (seed 1, 1200 s)
# and results/paper_table/README.md (the binary, the date, this command).
#
# Usage: scripts/paper_table.sh [--sweeps DIR] [-j N] [--binary PATH]
#   --sweeps DIR   where the two sweeps' run directories go (default results/sweeps); a sweep
#                  already there is resumed (`cavebench sweep --resume`: finished cells are kept)
#   -j N           cells in parallel (default 1; each cell keeps about two cores busy)
#   --binary PATH  the cavebench binary (default build/cavebench, built in Release if missing)
# Two sweeps of 25 cells of 1200 s each: about half an hour of a quiet two-core machine at -j 1.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
sweeps="$root/results/sweeps"
jobs=1
bin=""
while [[ $# -gt 0 ]]; do
  case $1 in
    --sweeps) sweeps=$2; shift 2 ;;
    -j) jobs=$2; shift 2 ;;
    --binary) bin=$2; shift 2 ;;
    *) echo "paper_table.sh: unknown argument '$1' (see the usage at the top of this script)" >&2; exit 2 ;;
  esac
done
if [[ -z $bin ]]; then
  bin="$root/build/cavebench"
  [[ -x $bin ]] || "$root/scripts/build.sh" "$root/build" >/dev/null
fi
[[ -x $bin ]] || { echo "paper_table.sh: no cavebench binary at '$bin'" >&2; exit 2; }
cd "$root"
out="$root/results/paper_table"
mkdir -p "$out"
for pair in paper_table:ltu_cave paper_table_generated:paper_cave_large; do
  scenario=${pair%%:*}
  world=${pair##*:}
  sweep="$sweeps/$scenario"
  "$bin" sweep "scenarios/$scenario.yaml" --out "$sweep" -j "$jobs" --resume --quiet
  "$bin" table "$sweep" >/dev/null
  # Written beside the old results first, then swapped in, so a failure keeps the last good set.
  dest="$out/$world"
  tmp="$out/.$world.tmp.$$"
  rm -rf "$tmp"
  mkdir -p "$tmp/plots"
  cp "$sweep"/table.md "$sweep"/table.csv "$sweep"/table_runs.csv "$sweep"/table_ratios.csv "$tmp/"
  "$root/scripts/plot.py" "$sweep" --out "$tmp/plots" >/dev/null
  rm -f "$tmp"/plots/stage_times_*.png "$tmp"/plots/volume_vs_resolution_*.png
  # One snapshot per planner: seed 1's run at its end, drawn from its trajectory and the cave
  # mesh (the table's runs save no map), labelled by scripts/panels.py.
  cells=()
  for planner in ref-paper ref-code mbplanner nearest-frontier rapid-frontier; do
    for d in "$sweep"/cells/"$planner"-seed1-*/; do
      [[ -f $d/summary.json ]] || continue
      t=$(python3 -c 'import json,sys; print("%g" % json.load(open(sys.argv[1]))["duration_s"])' "$d/summary.json")
      "$bin" render "$d" --no-map --time "$t" --out "$d/snapshot_${t}s.png" >/dev/null
      cells+=("$d")
    done
  done
  "$root/scripts/panels.py" "${cells[@]}" --out "$tmp/snapshots.png" >/dev/null
  rm -rf "$dest"
  mv "$tmp" "$dest"
done
{
  echo "# The REF paper's table, reproduced"
  echo
  echo "Regenerate with \`scripts/paper_table.sh\` (docs/fidelity.md reads these tables)."
  echo
  # The build that flew the runs, from their own summary.json (a resumed sweep keeps older runs).
  echo "- flown by: $(python3 -c 'import json, sys
revs = sorted({json.load(open(f))["provenance"].get("git_revision", "unknown") for f in sys.argv[1:]})
print("cavebench built at " + ", ".join(revs))' "$sweeps"/paper_table*/cells/*/summary.json)"
  echo "- tables made at commit $(git -C "$root" rev-parse --short HEAD 2>/dev/null || echo unknown)"
  echo "- made: $(date -u +%Y-%m-%dT%H:%MZ)"
  echo "- ltu_cave/: scenarios/paper_table.yaml (the paper's own cave)"
  echo "- paper_cave_large/: scenarios/paper_table_generated.yaml (the larger generated cave)"
} >"$out/README.md"
echo "paper_table.sh: results in $out"
