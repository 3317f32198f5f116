#!/usr/bin/env bash
# Issue 10's speed benchmark, the plain loop against the pipelined one in the same run: the 1200 s
# REF mission of scenarios/profile_ref.yaml with `--profile`, first with the serial loop
# (timing.map_pipeline=false), then with the map update beside the flight (timing.map_pipeline=true,
# the default). Each prints its per-stage profile, real-time factor, raycast-only
# bound and peak memory; a closing line sets the two side by side.
# Usage: scripts/profile.sh [OUT_DIR] [--set KEY=VALUE ...]   (e.g. --set map.resolution_m=0.3)
# Needs a Release build in build/ (scripts/build.sh). Takes about 4 minutes on a 2-core machine.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
out=${1:-"$root/results/profile"}
shift || true
binary="$root/build/cavebench"
if [[ ! -x "$binary" ]]; then
  echo "profile.sh: no cavebench binary in $root/build (run scripts/build.sh first)" >&2
  exit 2
fi
declare -A rtf
for pipe in false true; do
  echo "== timing.map_pipeline=$pipe"
  log="$out/map_pipeline_$pipe.txt"
  mkdir -p "$out"
  "$binary" run "$root/scenarios/profile_ref.yaml" --quiet --profile --out "$out/map_pipeline_$pipe" \
    --set "timing.map_pipeline=$pipe" "$@" | tee "$log"
  rtf[$pipe]=$(sed -n 's/^profile: .*real-time factor \([0-9.]*\)$/\1/p' "$log")
done
echo "profile.sh: real-time factor ${rtf[false]} (serial loop) and ${rtf[true]} (map pipeline); runs in $out"
