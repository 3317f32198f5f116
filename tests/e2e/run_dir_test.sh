#!/usr/bin/env bash
# A run directory reused by a later run holds that run's files only (an earlier run's map.bt is
# removed when the new run saves no map), and summary.json's world_file is relative to the run
# directory, so the folder can be moved with its worlds. Usage: run_dir_test.sh CAVEBENCH SOURCE_DIR WORK_DIR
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
# The world file, relative to the run directory, names the world the run flew; and after moving
# the run directory and the world tree together (same layout) it still does.
python3 - "$out" "$src/worlds/small_cave.yaml" <<'PY'
import json, os, sys
out, world = sys.argv[1], sys.argv[2]
wf = json.load(open(os.path.join(out, "summary.json")))["world_file"]
assert not os.path.isabs(wf), wf
assert os.path.samefile(os.path.join(out, wf), world), (wf, world)
print("world_file:", wf)
PY
mkdir -p "$work/moved/tree"
cp -r "$src/worlds" "$work/moved/tree/worlds"
rel=$(python3 -c "import os,sys; print(os.path.relpath(sys.argv[1], sys.argv[2]))" "$out" "$src")
mkdir -p "$work/moved/tree/$(dirname "$rel")"
cp -r "$out" "$work/moved/tree/$rel"
python3 - "$work/moved/tree/$rel" "$work/moved/tree/worlds/small_cave.yaml" <<'PY'
import json, os, sys
out, world = sys.argv[1], sys.argv[2]
wf = json.load(open(os.path.join(out, "summary.json")))["world_file"]
assert os.path.samefile(os.path.join(out, wf), world), (wf, world)
PY
echo "run dir test passed"
