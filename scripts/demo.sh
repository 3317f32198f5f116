#!/usr/bin/env bash
# Installs what is missing, builds in Release, and runs the main job on the bundled default: REF
# against the mbplanner-style baseline in the REF paper's own cave (scenarios/demo.yaml), leaving
# the paper-style table (with REF's ratio to mbplanner beside the paper's), curves and labelled
# snapshots in a results folder named at the end.
# Usage: scripts/demo.sh [extra `cavebench sweep` arguments, e.g. --set mission.duration_s=100]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/scripts/setup.sh"
"$root/scripts/build.sh" "$root/build" >/dev/null
out="$root/results/demo-$(date -u +%Y%m%dT%H%M%SZ)"
cd "$root"
bin="$root/build/cavebench"
"$bin" sweep scenarios/demo.yaml --out "$out" -j 2 "$@"
"$bin" table "$out" >/dev/null
# Side-by-side snapshot of the two planners at the end of their runs (REF left).
cells=()
for planner in ref-paper mbplanner; do
  for d in "$out"/cells/*/; do
    if grep -q "\"planner\": \"$planner\"" "$d/summary.json" 2>/dev/null; then cells+=("$d"); break; fi
  done
done
# Each panel is labelled with its planner, the time, and the volume explored and distance flown by then.
if [[ ${#cells[@]} -eq 2 ]]; then
  "$root/scripts/panels.py" "${cells[0]}" "${cells[1]}" --out "$out/ref_vs_mbplanner.png" >/dev/null ||
    echo "demo.sh: the side-by-side panels failed (results kept)"
fi
"$root/scripts/plot.py" "$out" --out "$out/plots" >/dev/null || echo "demo.sh: plotting failed (results kept)"
echo
cat "$out/table.md"
echo
echo "demo.sh: results in $out"
echo "  table:     $out/table.md, $out/table.csv, $out/table_runs.csv, $out/table_ratios.csv, $out/results.csv"
echo "  curves:    $out/plots/"
echo "  snapshots: $out/ref_vs_mbplanner.png and $out/cells/*/snapshot_*.png"
