#!/usr/bin/env bash
# Builds the libFuzzer targets (tests/fuzz, clang, ASan + UBSan) in build-fuzz/ and runs each for a
# bounded time, seeded from the committed scenarios/, worlds/*.yaml and tests/fuzz/seeds/.
# A crash, a sanitizer report, an exception other than cb::InputError, a leak, an input slower
# than the per-input timeout or a broken oracle fails the script; the input is saved in
# build-fuzz/artifacts/<target>/ (turn it into a regression test: tests/fuzz/regressions/).
# Usage: scripts/fuzz.sh [SECONDS_PER_TARGET (default 60)] [target...]
# Exit status: 0 no finding, 1 a finding (its input saved as above), anything else the stage itself
# failed (2: a target did not build).
# Runs are reproducible: libFuzzer's -seed is fixed (FUZZ_SEED, default 1), and with
# FUZZ_RUNS=N each target stops after N inputs, so CI replays the very inputs a local run checked
# (.ci/run sets it); SECONDS_PER_TARGET stays a cap, so a slow machine stops early, not late.
# The same seed and cap can still find different inputs on two machines (libFuzzer's search is not
# fully determined by them), so .ci/run only warns on a finding.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
seconds=${1:-60}
shift || true
targets=("$@")
if [[ ${#targets[@]} -eq 0 ]]; then
  targets=(fuzz_scenario fuzz_set fuzz_sweep fuzz_summary fuzz_world fuzz_sdf fuzz_mesh_obj fuzz_mesh_ply fuzz_mesh_stl fuzz_mesh_dae)
fi
build_dir=${CAVEBENCH_FUZZ_BUILD_DIR:-"$root/build-fuzz"}
"$root/scripts/setup.sh"
launcher=()
if command -v ccache >/dev/null; then
  launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
fi
cmake -S "$root" -B "$build_dir" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_C_COMPILER=clang \
  -DCMAKE_CXX_COMPILER=clang++ -DCAVEBENCH_FUZZ=ON -DCAVEBENCH_BUILD_TESTS=OFF -DCAVEBENCH_BUILD_BENCH=OFF \
  "${launcher[@]}" >/dev/null
# A target that does not build is a broken fuzz stage, not a finding: exit 2, which .ci/run fails on.
if ! cmake --build "$build_dir" -j "${CAVEBENCH_JOBS:-$(nproc)}" --target "${targets[@]}"; then
  echo "fuzz.sh: FAILED: the fuzz targets did not build (${targets[*]})"
  exit 2
fi

# The world files of worlds/ without their (megabyte) meshes.
world_seeds="$build_dir/seeds/worlds"
mkdir -p "$world_seeds"
cp "$root"/worlds/*.yaml "$world_seeds/"
# The reference runs' summaries, one file per run.
summary_seeds="$build_dir/seeds/summaries"
mkdir -p "$summary_seeds"
for f in "$root"/results/reference/*/summary.json; do cp "$f" "$summary_seeds/$(basename "$(dirname "$f")").json"; done
seeds() {  # the seed directories of a target
  case $1 in
    fuzz_scenario) echo "$root/scenarios" ;;
    fuzz_set) echo "$root/tests/fuzz/seeds/set" ;;
    fuzz_sweep) echo "$root/scenarios" ;;
    fuzz_summary) echo "$summary_seeds" ;;
    fuzz_world) echo "$world_seeds"; echo "$root/tests/fuzz/seeds/world" ;;
    fuzz_sdf) echo "$root/tests/fuzz/seeds/sdf" ;;
    fuzz_mesh_*) echo "$root/tests/fuzz/seeds/${1#fuzz_mesh_}" ;;
  esac
  [[ -d "$root/tests/fuzz/regressions/$1" ]] && echo "$root/tests/fuzz/regressions/$1"
  return 0
}

export ASAN_OPTIONS="suppressions=$root/tests/sanitize/asan.supp${ASAN_OPTIONS:+:$ASAN_OPTIONS}"
export LSAN_OPTIONS="suppressions=$root/tests/sanitize/lsan.supp:print_suppressions=0${LSAN_OPTIONS:+:$LSAN_OPTIONS}"
export UBSAN_OPTIONS="print_stacktrace=1:suppressions=$root/tests/sanitize/ubsan.supp${UBSAN_OPTIONS:+:$UBSAN_OPTIONS}"
failed=()
summary=""
for t in "${targets[@]}"; do
  corpus="$build_dir/corpus/$t" artifacts="$build_dir/artifacts/$t"
  mkdir -p "$corpus" "$artifacts"
  mapfile -t seed_dirs < <(seeds "$t")
  log="$build_dir/$t.log"
  echo "fuzz.sh: $t for ${seconds} s (log: $log)"
  rc=0
  budget=(-max_total_time="$seconds")
  [[ -n ${FUZZ_RUNS:-} ]] && budget+=(-runs="$FUZZ_RUNS")  # whichever ends first
  rm -rf "$corpus" && mkdir -p "$corpus"  # a fresh corpus: the same inputs on every machine
  "$build_dir/tests/fuzz/$t" "${budget[@]}" -seed="${FUZZ_SEED:-1}" -timeout=10 -rss_limit_mb=2048 -max_len=65536 \
    -print_final_stats=1 -artifact_prefix="$artifacts/" "$corpus" "${seed_dirs[@]}" >"$log" 2>&1 || rc=$?
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo "?")
  cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1 || true)
  summary+=$(printf '%-14s %8s execs  %s  exit %d' "$t" "$execs" "$cov" "$rc")$'\n'
  if [[ $rc -ne 0 ]]; then
    failed+=("$t")
    tail -n 60 "$log"
  fi
done
echo "fuzz.sh: ${seconds} s per target"
printf '%s' "$summary"
if [[ ${#failed[@]} -gt 0 ]]; then
  echo "fuzz.sh: FAILED: ${failed[*]} (inputs in $build_dir/artifacts/)"
  exit 1
fi
