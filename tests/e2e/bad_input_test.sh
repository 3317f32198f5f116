#!/usr/bin/env bash
# Bad input through the CLI: one message naming the file and the key, exit code 2, and nothing
# already in the output directory lost. Usage: bad_input_test.sh CAVEBENCH SOURCE_DIR WORK_DIR
set -euo pipefail
bin=$1 src=$2 work=$3
rm -rf "$work" && mkdir -p "$work/out"
cd "$src"
echo "keep me" > "$work/out/summary.json"
expect_error() {  # expect_error PATTERN... -- ARGS...
  local patterns=()
  while [[ $1 != -- ]]; do patterns+=("$1"); shift; done
  shift
  set +e; msg=$("$bin" "$@" 2>&1 >/dev/null); rc=$?; set -e
  [[ $rc -eq 2 ]] || { echo "expected exit 2, got $rc for: $*"; echo "$msg"; exit 1; }
  for p in "${patterns[@]}"; do
    grep -qF -- "$p" <<<"$msg" || { echo "message lacks '$p' for: $*"; echo "$msg"; exit 1; }
  done
  echo "ok: $msg"
}
expect_error "scenarios/smoke.yaml" "map.resolution_m" -- run scenarios/smoke.yaml --out "$work/out" --set map.resolution_m=0
expect_error "sensor.channels" -- run scenarios/smoke.yaml --out "$work/out" --set sensor.model=custom --set sensor.channels=0
expect_error "sensor.max_range_m" -- run scenarios/smoke.yaml --out "$work/out" --set sensor.max_range_m=-5
expect_error "mission.duraton_s" "unknown key" -- run scenarios/smoke.yaml --out "$work/out" --set mission.duraton_s=5
expect_error "nonexistent.yaml" -- run "$work/nonexistent.yaml" --out "$work/out"
printf 'world: worlds/small_cave.yaml\nmap: {resolution_m: [\n' > "$work/broken.yaml"
expect_error "broken.yaml" "line" -- run "$work/broken.yaml" --out "$work/out"
printf 'name: w\nmeshes:\n  - {file: missing_mesh.ply}\nstart: {x: 1, y: 1, z: 1}\n' > "$work/w.yaml"
printf 'world: %s\nplanner: {waypoints: [[1, 1, 1]]}\n' "$work/w.yaml" > "$work/s.yaml"
expect_error "missing_mesh.ply" -- run "$work/s.yaml" --out "$work/out"
printf 'ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n' > "$work/bad.ply"
printf 'name: w\nmeshes:\n  - {file: bad.ply}\nstart: {x: 1, y: 1, z: 1}\n' > "$work/w2.yaml"
printf 'world: %s\nplanner: {waypoints: [[1, 1, 1]]}\n' "$work/w2.yaml" > "$work/s2.yaml"
expect_error "bad.ply" -- run "$work/s2.yaml" --out "$work/out"
printf "<sdf version='1.6'>\n<world name='w'>\n<model name='m'>\n</world></sdf>\n" > "$work/bad.sdf"
expect_error "bad.sdf" "line 3" -- import-sdf "$work/bad.sdf" --out "$work/out/imported.yaml"
printf "<sdf version='1.6'><world name='w'><include><uri>model://nowhere</uri></include></world></sdf>\n" > "$work/missing.sdf"
expect_error "missing.sdf" "nowhere" "--skip-missing" -- import-sdf "$work/missing.sdf" --out "$work/out/imported.yaml"
[[ $(cat "$work/out/summary.json") == "keep me" ]] || { echo "existing output was overwritten"; exit 1; }
[[ $(ls "$work/out") == "summary.json" ]] || { echo "files written on bad input: $(ls "$work/out")"; exit 1; }
echo "bad input test passed"
