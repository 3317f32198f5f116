#!/usr/bin/env bash
# Bad input through the CLI: one message naming the file and the key, exit code 2, and nothing
# already in the output directory lost. Every command runs under a time limit (timeout), so an
# input that hangs or crashes the binary fails the test with its exit code (124: hang; 134, 139:
# abort, segfault). Usage: bad_input_test.sh CAVEBENCH SOURCE_DIR WORK_DIR
set -euo pipefail
bin=$1 src=$2 work=$3
rm -rf "$work" && mkdir -p "$work/out"
cd "$src"
echo "keep me" > "$work/out/summary.json"
expect_error() {  # expect_error PATTERN... -- ARGS...
  local patterns=()
  while [[ $1 != -- ]]; do patterns+=("$1"); shift; done
  shift
  set +e; msg=$(timeout -k 5 30 "$bin" "$@" 2>&1 >/dev/null); rc=$?; set -e
  [[ $rc -eq 2 ]] || { echo "expected exit 2, got $rc for: $*"; echo "$msg"; exit 1; }
  if grep -q "internal error" <<<"$msg"; then echo "internal error for: $*"; echo "$msg"; exit 1; fi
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

# ---- YAML the readers cannot take: recursive aliases, billion laughs, duplicate keys, a second
# document, empty and non-finite values.
printf 'world: worlds/small_cave.yaml\nmission: &a {x: *a}\n' > "$work/rec1.yaml"
expect_error "rec1.yaml" "recursive alias" -- run "$work/rec1.yaml" --out "$work/out"
expect_error "rec1.yaml" "recursive alias" -- dump-config "$work/rec1.yaml"
printf 'world: worlds/small_cave.yaml\nfoo: &a [*a]\n' > "$work/rec2.yaml"
expect_error "rec2.yaml" "recursive alias" -- run "$work/rec2.yaml" --out "$work/out"
{ echo 'l0: &l0 [x, x, x, x, x, x, x, x, x, x]'
  for i in 1 2 3 4 5 6 7 8 9; do
    p="*l$((i - 1))"; echo "l$i: &l$i [$p, $p, $p, $p, $p, $p, $p, $p, $p, $p]"
  done; } > "$work/laughs.yaml"
expect_error "laughs.yaml" "expands to more than" -- dump-config "$work/laughs.yaml"
expect_error "expands to more than" -- run scenarios/smoke.yaml --out "$work/out" \
  --set 'planner.waypoints=[&a [1, 1, 1, 1, 1, 1, 1, 1, 1, 1], &b [*a, *a, *a, *a, *a, *a, *a, *a, *a, *a], &c [*b, *b, *b, *b, *b, *b, *b, *b, *b, *b], &d [*c, *c, *c, *c, *c, *c, *c, *c, *c, *c], &e [*d, *d, *d, *d, *d, *d, *d, *d, *d, *d], &f [*e, *e, *e, *e, *e, *e, *e, *e, *e, *e], &g [*f, *f, *f, *f, *f, *f, *f, *f, *f, *f]]'
printf 'world: worlds/small_cave.yaml\nmap: {resolution_m: 0.5}\nmap: {resolution_m: 0.9}\n' > "$work/dup.yaml"
expect_error "dup.yaml" "key 'map'" "given twice" -- run "$work/dup.yaml" --out "$work/out"
printf 'world: worlds/small_cave.yaml\nmap: {resolution_m: 0.5, resolution_m: 0.9}\n' > "$work/dup2.yaml"
expect_error "dup2.yaml" "key 'map.resolution_m'" "given twice" -- run "$work/dup2.yaml" --out "$work/out"
printf 'world: worlds/small_cave.yaml\n---\nmap: {resolution_m: 0.9}\n' > "$work/twodocs.yaml"
expect_error "twodocs.yaml" "2 YAML documents" -- run "$work/twodocs.yaml" --out "$work/out"
printf 'world:\nplanner: {waypoints: [[6.3, 12.0, 6.5]]}\n' > "$work/noworld.yaml"
expect_error "noworld.yaml" "key 'world': empty value" -- run "$work/noworld.yaml" --out "$work/out"
expect_error "key 'world'" "empty value" -- run scenarios/smoke.yaml --out "$work/out" --set world=
expect_error "mission.duration_s" "finite" -- run scenarios/smoke.yaml --out "$work/out" --set mission.duration_s=.inf
expect_error "mission.duration_s" "finite" -- run scenarios/smoke.yaml --out "$work/out" --set mission.duration_s=.nan
head -c $((33 * 1024 * 1024)) /dev/zero | tr '\0' '1' | sed 's/^/world: worlds\/small_cave.yaml\nl: [/; s/$/]/' > "$work/huge.yaml"
expect_error "huge.yaml" "limited to" -- run "$work/huge.yaml" --out "$work/out"

# ---- Worlds: non-finite and absurd bounds, waypoints outside them, a truncated mesh.
world_with() {  # world_with FILE BOUNDS MESH
  printf 'name: w\nmeshes:\n  - {file: %s}\nstart: {x: 5, y: 10, z: 4}\nbounds: %s\n' "$3" "$2" > "$1"
}
cp worlds/small_cave.ply "$work/cave.ply"
world_with "$work/w_inf.yaml" '{min: [0, 0, 0], max: [.inf, 30, 12]}' cave.ply
printf 'world: %s\nplanner: {waypoints: [[6, 12, 6]]}\n' "$work/w_inf.yaml" > "$work/s_inf.yaml"
expect_error "w_inf.yaml" "bounds.max[0]" "finite" -- run "$work/s_inf.yaml" --out "$work/out"
world_with "$work/w_1e9.yaml" '{min: [-1e9, -1e9, -1e9], max: [1e9, 1e9, 1e9]}' cave.ply
printf 'world: %s\nplanner: {waypoints: [[6, 12, 6]]}\n' "$work/w_1e9.yaml" > "$work/s_1e9.yaml"
expect_error "w_1e9.yaml" "key 'bounds'" "reach beyond" -- run "$work/s_1e9.yaml" --out "$work/out"
world_with "$work/w_1e3.yaml" '{min: [-1e3, -1e3, -1e3], max: [1e3, 1e3, 1e3]}' cave.ply
printf 'world: %s\nplanner: {waypoints: [[6, 12, 6]]}\n' "$work/w_1e3.yaml" > "$work/s_1e3.yaml"
expect_error "s_1e3.yaml" "map.resolution_m" "of memory" -- run "$work/s_1e3.yaml" --out "$work/out"
expect_error "planner.waypoints[1]" "outside the world's bounds" -- run scenarios/smoke.yaml --out "$work/out" \
  --set 'planner.waypoints=[[6.3, 12.0, 6.5], [500, 8.5, 5.7]]'
printf 'v 0 0 0\nv 10 0 0\nv 0 10 0\nv 0 0 10\nf 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3' > "$work/cut.obj"
world_with "$work/w_cut.yaml" '{min: [0, 0, 0], max: [10, 10, 10]}' cut.obj
printf 'world: %s\nplanner: {waypoints: [[1, 1, 1]]}\n' "$work/w_cut.yaml" > "$work/s_cut.yaml"
sed -i 's/start: {x: 5, y: 10, z: 4}/start: {x: 1, y: 1, z: 1}/' "$work/w_cut.yaml"
expect_error "cut.obj" "truncated" -- run "$work/s_cut.yaml" --out "$work/out"

# ---- Configurations that would not fit in memory: refused before anything is allocated.
expect_error "map.resolution_m" "of memory" -- run scenarios/smoke.yaml --out "$work/big" --set map.resolution_m=0.02
[[ ! -e "$work/big" ]] || { echo "an output folder was created for a refused configuration"; exit 1; }
expect_error "sensor.channels" "of memory" -- run scenarios/smoke.yaml --out "$work/out" --set sensor.channels=100000
expect_error "sensor.azimuth_steps" "of memory" -- run scenarios/smoke.yaml --out "$work/out" --set sensor.azimuth_steps=100000000
expect_error "sensor.width_px" "of memory" -- run scenarios/smoke.yaml --out "$work/out" --set sensor.model=depth-camera \
  --set sensor.width_px=100000 --set sensor.height_px=100000 --set sensor.max_range_m=10

# ---- File-system problems: the path named, exit 2.
echo x > "$work/a_file"
expect_error "$work/a_file" -- run scenarios/smoke.yaml --out "$work/a_file"
expect_error "$work/a_file/sub" -- run scenarios/smoke.yaml --out "$work/a_file/sub"
expect_error "/proc/cavebench_out" -- run scenarios/smoke.yaml --out /proc/cavebench_out
expect_error "$work" "directory" -- run "$work"
ln -sfn "$work/loop_a" "$work/loop_b"; ln -sfn "$work/loop_b" "$work/loop_a"
expect_error "loop_a" -- run "$work/loop_a"
expect_error "loop_a" -- run scenarios/smoke.yaml --out "$work/loop_a/run"
long=$(printf 'n%.0s' $(seq 300))
expect_error "$long" -- run "$work/$long.yaml"
expect_error "$long" -- run scenarios/smoke.yaml --out "$work/$long"
if [[ $(id -u) -ne 0 ]]; then
  mkdir -p "$work/ro" && chmod 555 "$work/ro"
  expect_error "$work/ro" "cannot write" -- run scenarios/smoke.yaml --out "$work/ro"
  chmod 755 "$work/ro"
fi

# ---- The command line: every parse error exits 2, with a message that says what is wrong.
expect_error "unknown command 'runn'" -- runn scenarios/smoke.yaml
expect_error "scenario" -- run
expect_error "--bogus" -- run scenarios/smoke.yaml --bogus
expect_error "not in range 1 to 4096" -- sweep scenarios/smoke.yaml -j 0
set +e; help=$("$bin" --help); rc=$?; set -e
[[ $rc -eq 0 ]] && grep -q "Exit codes: 0 done" <<<"$help" || { echo "--help lacks the exit codes"; exit 1; }
opts=$("$bin" options)
grep -q "timing.planner_latency_s = 0.1 " <<<"$opts" || { echo "options prints float noise:"; grep planner_latency <<<"$opts"; exit 1; }
! grep -q "0000000000" <<<"$opts" || { echo "options prints float noise:"; grep 0000000000 <<<"$opts"; exit 1; }

printf "<sdf version='1.6'>\n<world name='w'>\n<model name='m'>\n</world></sdf>\n" > "$work/bad.sdf"
expect_error "bad.sdf" "line 3" -- import-sdf "$work/bad.sdf" --out "$work/out/imported.yaml"
printf "<sdf version='1.6'><world name='w'><include><uri>model://nowhere</uri></include></world></sdf>\n" > "$work/missing.sdf"
expect_error "missing.sdf" "nowhere" "--skip-missing" -- import-sdf "$work/missing.sdf" --out "$work/out/imported.yaml"
[[ $(cat "$work/out/summary.json") == "keep me" ]] || { echo "existing output was overwritten"; exit 1; }
[[ $(ls "$work/out") == "summary.json" ]] || { echo "files written on bad input: $(ls "$work/out")"; exit 1; }
echo "bad input test passed"
