#!/usr/bin/env bash
# Installs what is missing, builds in Release, and runs the main job on the bundled default world,
# leaving the table, curves and run files in a results folder named at the end.
# Usage: scripts/demo.sh [extra `cavebench run` arguments, e.g. --set mission.duration_s=60]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/scripts/setup.sh"
"$root/scripts/build.sh" "$root/build" >/dev/null
out="$root/results/demo-$(date -u +%Y%m%dT%H%M%SZ)"
mkdir -p "$out"
cd "$root"
"$root/build/cavebench" run scenarios/demo.yaml --out "$out/run" "$@"
if command -v python3 >/dev/null && python3 -c "import matplotlib" 2>/dev/null && [[ -f scripts/plot.py ]]; then
  python3 scripts/plot.py "$out" --out "$out/plots" >/dev/null || echo "demo.sh: plotting failed (results kept)"
fi
echo
echo "demo.sh: results in $out"
ls -1 "$out"/*
