#!/usr/bin/env bash
# A run directory reused by a later run holds that run's files only: an earlier run's map.bt is
# removed when the new run saves no map. Usage: run_dir_test.sh CAVEBENCH SOURCE_DIR WORK_DIR
set -euo pipefail
bin=$1 src=$2 work=$3
rm -rf "$work" && mkdir -p "$work"
cd "$src"
out="$work/runs/a"
timeout 300 "$bin" run scenarios/smoke.yaml --out "$out" --quiet --set mission.duration_s=3 \
  --set mission.checkpoints_s=[3] --set outputs.save_map=true >/dev/null
[[ -f "$out/map.bt" ]] || { echo "no map.bt written"; exit 1; }
timeout 300 "$bin" run scenarios/smoke.yaml --out "$out" --quiet --set mission.duration_s=2 \
  --set mission.checkpoints_s=[2] >/dev/null
[[ ! -e "$out/map.bt" ]] || { echo "the earlier run's map.bt is still beside the new run"; exit 1; }
echo "run dir test passed"
