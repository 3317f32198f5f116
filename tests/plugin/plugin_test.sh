#!/usr/bin/env bash
# The planner plugin as a user meets it: install cavebench into a fresh prefix, build the example
# plugin out of tree against the installed package (find_package(cavebench)), fly it on the small
# cave with `cavebench run` and in a sweep beside ref-paper, and find it in `cavebench table`. Then
# every way a plugin can go wrong: one message naming the plugin and what went wrong, exit code 2,
# no summary written; a plugin that crashes in a sweep fails its cell, not the sweep.
# Usage: plugin_test.sh BUILD_DIR SOURCE_DIR FAULTY_PLUGIN_DIR WORK_DIR PROJECT_VERSION
set -euo pipefail
build=$1 src=$2 faulty=$3 work=$4 version=$5
rm -rf "$work" && mkdir -p "$work"
prefix=$work/prefix
fail() { echo "FAIL: $*"; exit 1; }

# 1. The installed package.
cmake --install "$build" --prefix "$prefix" >/dev/null
bin=$prefix/bin/cavebench
for f in "$bin" "$prefix/include/cavebench/planner_api.h" "$prefix/lib/cmake/cavebench/cavebenchConfig.cmake" \
         "$prefix/lib/cmake/cavebench/cavebenchConfigVersion.cmake" "$prefix/lib/cmake/cavebench/cavebenchTargets.cmake"; do
  [[ -f $f ]] || fail "not installed: $f"
done
[[ $("$bin" --version) == "cavebench $version" ]] || fail "--version printed '$("$bin" --version)', expected 'cavebench $version'"
# The API header compiles on its own: nothing but the standard library and the installed include/.
printf '#include <cavebench/planner_api.h>\nint main() { return cavebench::kPlannerApiVersion > 0 ? 0 : 1; }\n' > "$work/alone.cc"
c++ -std=c++17 -Wall -Wextra -Werror -I"$prefix/include" "$work/alone.cc" -o "$work/alone" || fail "planner_api.h is not self-contained"
"$work/alone"
echo "ok: installed $(ls "$prefix"/bin) + include/cavebench + lib/cmake/cavebench, version $version"

# 2. The example, built as a user builds it: its own CMake project against the prefix.
cmake -S "$src/examples/planner_plugin" -B "$work/example-build" -DCMAKE_PREFIX_PATH="$prefix" >/dev/null
cmake --build "$work/example-build" >/dev/null
plugin=$work/example-build/libclosest_frontier.so
[[ -f $plugin ]] || fail "the example did not build $plugin"
echo "ok: example plugin built out of tree"

# 3. Flown with `cavebench run`; the library path is relative to the scenario file's directory.
cat > "$work/fly.yaml" <<YAML
world: $src/worlds/small_cave.yaml
seed: 1
mission: {duration_s: 25, checkpoints_s: [10, 25], return_home: true}
vehicle: {max_speed_mps: 1.5, radius_m: 0.4}
sensor: {model: vlp16, max_range_m: 30, rate_hz: 10, noise_std_m: 0.0}
map: {resolution_m: 0.5, insert_range_m: 10}
planner:
  name: plugin
  plugin: {path: example-build/libclosest_frontier.so, options: {tie_tolerance_m: 1.0, gain_radius_m: 1.5}}
controller: {name: nmpc}
YAML
# From another directory than the scenario's: the plugin's relative path must not depend on it.
cd /
"$bin" run "$work/fly.yaml" --out "$work/run1" --quiet --set outputs.wall_clock_columns=false
python3 - "$work/run1/summary.json" "$version" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
assert s["planner"] == "closest-frontier", s["planner"]
assert s["provenance"]["version"] == sys.argv[2], s["provenance"]
assert s["config"]["planner"]["plugin"]["path"] == "example-build/libclosest_frontier.so"
assert s["config"]["planner"]["plugin"]["options"] == {"tie_tolerance_m": 1.0, "gain_radius_m": 1.5}, s["config"]["planner"]["plugin"]
assert s["distance_m"] > 5.0, f"flew only {s['distance_m']} m"
assert s["explored_volume_m3"] > 50.0, f"explored only {s['explored_volume_m3']} m3"
assert s["collisions"] == 0, s["collisions"]
print(f"ok: closest-frontier flew {s['distance_m']:.1f} m, explored {s['explored_volume_m3']:.1f} m3, "
      f"status {s['status']} ({s['status_reason']})")
PY
# The frontier count reaches timeseries.csv and the decisions name the plugin's reasons.
awk -F, 'NR == 1 { for (i = 1; i <= NF; ++i) if ($i == "frontiers") c = i } NR > 1 && $c > 0 { n++ }
         END { exit !(c && n > 0) }' "$work/run1/timeseries.csv" || fail "no frontiers in timeseries.csv"
# The same scenario and seed fly the same flight.
"$bin" run "$work/fly.yaml" --out "$work/run2" --quiet --set outputs.wall_clock_columns=false
cmp -s "$work/run1/trajectory.csv" "$work/run2/trajectory.csv" || fail "two runs of the plugin flew different flights"
echo "ok: cavebench run, twice the same flight"

# 4. In a sweep beside ref-paper, and in the table.
cp "$work/fly.yaml" "$work/sweep.yaml"
printf 'sweep:\n  planner.name: [ref-paper, plugin]\n' >> "$work/sweep.yaml"
sed -i 's/duration_s: 25, checkpoints_s: \[10, 25\]/duration_s: 20, checkpoints_s: [10, 20]/' "$work/sweep.yaml"
"$bin" sweep "$work/sweep.yaml" --out "$work/sweep" -j 2 --quiet
"$bin" table "$work/sweep" > "$work/table.txt"
cat "$work/table.txt"
grep -q "closest-frontier" "$work/table.txt" || fail "the table does not list closest-frontier"
grep -q "ref-paper" "$work/table.txt" || fail "the table does not list ref-paper"
echo "ok: sweep and table"

# 5. Bad plugins: exit 2, one message naming the plugin and what went wrong, no summary.
expect_error() {  # expect_error NAME PATTERN... -- SET...
  local name=$1 patterns=()
  shift
  while [[ $1 != -- ]]; do patterns+=("$1"); shift; done
  shift
  local sets=()
  for s in "$@"; do sets+=(--set "$s"); done
  rm -rf "$work/bad"
  set +e; msg=$("$bin" run "$work/fly.yaml" --out "$work/bad" --quiet "${sets[@]}" 2>&1 >/dev/null); rc=$?; set -e
  [[ $rc -eq 2 ]] || fail "$name: expected exit 2, got $rc: $msg"
  [[ $(grep -c . <<<"$msg") -eq 1 ]] || fail "$name: expected one line, got: $msg"
  for p in "${patterns[@]}"; do grep -qF -- "$p" <<<"$msg" || fail "$name: message lacks '$p': $msg"; done
  [[ ! -e $work/bad/summary.json ]] || fail "$name: a summary was written"
  echo "ok: $name: $msg"
}
echo "not a library" > "$work/libfake.so"
expect_error "missing library" "fly.yaml" "planner.plugin.path" "$work/nowhere/libnothing.so" "no such file" -- \
  "planner.plugin.path=nowhere/libnothing.so"
expect_error "not a shared library" "planner.plugin.path" "$work/libfake.so" "cannot be loaded as a shared library" -- \
  "planner.plugin.path=libfake.so"
expect_error "no entry point" "planner.plugin.path" "libfaulty_no_entry.so" "no entry point cavebench_planner_plugin" -- \
  "planner.plugin.path=$faulty/libfaulty_no_entry.so"
expect_error "API version" "planner.plugin.path" "libfaulty_bad_version.so" "API version 2" "version 1 only" -- \
  "planner.plugin.path=$faulty/libfaulty_bad_version.so"
expect_error "throws when created" "planner.plugin" "planner plugin 'faulty'" "threw while being created: cannot start: no GPU found" -- \
  "planner.plugin.path=$faulty/libfaulty_throw_create.so"
expect_error "bad option value" "fly.yaml" "planner.plugin.options.gain_radius_m" "planner plugin 'closest-frontier'" \
  "expected a number > 0 (got '-2')" -- "planner.plugin.options.gain_radius_m=-2"
expect_error "unknown option" "planner.plugin.options.gain_radius" "unknown option of closest-frontier" -- \
  "planner.plugin.options.gain_radius=2"
expect_error "options not a mapping" "planner.plugin.options" "expected a mapping" -- "planner.plugin.options=[1, 2]"
expect_error "no library named" "planner.plugin.path" "expected the plugin's shared library" -- "planner.plugin.path=''"
expect_error "throws in Plan" "fly.yaml: planner plugin 'faulty'" "Plan() threw: index out of range in the frontier table" "t = 3" -- \
  "planner.plugin.path=$faulty/libfaulty_throw_plan.so"
expect_error "NaN goal" "planner plugin 'faulty'" "(nan, 0, 0), which is not a finite point" -- \
  "planner.plugin.path=$faulty/libfaulty_nan_goal.so"
expect_error "goal outside the bounds" "planner plugin 'faulty'" "outside the exploration bounds" -- \
  "planner.plugin.path=$faulty/libfaulty_outside_goal.so"
expect_error "throws in OnScan" "planner plugin 'faulty'" "OnScan() threw: frontier table full" -- \
  "planner.plugin.path=$faulty/libfaulty_throw_scan.so"

# 6. A plugin that crashes in a sweep fails its cell; the other cell finishes.
cp "$work/fly.yaml" "$work/crash.yaml"
printf 'sweep:\n  planner.plugin.path: [%s, %s]\n' "$faulty/libfaulty_crash.so" "$plugin" >> "$work/crash.yaml"
sed -i 's/duration_s: 25, checkpoints_s: \[10, 25\]/duration_s: 20, checkpoints_s: [10, 20]/' "$work/crash.yaml"
set +e; "$bin" sweep "$work/crash.yaml" --out "$work/crash" -j 2 --quiet > "$work/crash.out" 2>&1; rc=$?; set -e
cat "$work/crash.out"
[[ $rc -eq 1 ]] || fail "a sweep with a failed cell should exit 1, got $rc"
grep -q "2 cells: 1 finished, 1 failed" "$work/crash.out" || fail "expected one finished and one failed cell"
grep -rq "killed by signal" "$work/crash" || fail "the failed cell does not say it was killed by a signal"
[[ $(find "$work/crash" -name summary.json | wc -l) -eq 1 ]] || fail "expected exactly one cell summary"
grep -q '"planner": "closest-frontier"' "$(find "$work/crash" -name summary.json)" || fail "the finished cell is not the example"
echo "plugin test passed"
