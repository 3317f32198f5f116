#!/usr/bin/env bash
# The whole test suite in an AddressSanitizer + UndefinedBehaviorSanitizer build (build-asan/,
# CAVEBENCH_SANITIZE=ON): any ASan, LSan or UBSan report fails the test that triggered it.
# Third-party false positives are silenced by the narrow suppression files in tests/sanitize/.
# Left out: tests labelled `slurm` (the cluster round trip: it installs packages and starts daemons;
# the sweep code it drives is covered by the sweep tests) and `asan_slow`: the 90 s smoke-world
# missions whose scenario Regress.ReferenceSetMatches runs under ASan too (its first 30 s); each
# label and its reason are in tests/exploration/ and tests/sim/CMakeLists.txt.
# Usage: scripts/sanitize.sh [ctest args...]   (for example -R World to run a subset)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build_dir=${CAVEBENCH_ASAN_BUILD_DIR:-"$root/build-asan"}
"$root/scripts/setup.sh"
start=$(date +%s)
# -O1 -g1: quicker to compile than -O2 -g and still fast enough to run; line tables for the reports.
CAVEBENCH_BUILD_TYPE=RelWithDebInfo "$root/scripts/build.sh" "$build_dir" -DCAVEBENCH_SANITIZE=ON \
  -DCAVEBENCH_BUILD_BENCH=OFF "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1 -DNDEBUG" \
  "-DCMAKE_C_FLAGS_RELWITHDEBINFO=-O1 -g1 -DNDEBUG"
built=$(date +%s)
supp="$root/tests/sanitize"
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=0:halt_on_error=1:strict_string_checks=1:detect_stack_use_after_return=0:check_initialization_order=1:suppressions=$supp/asan.supp${ASAN_OPTIONS:+:$ASAN_OPTIONS}"
export LSAN_OPTIONS="suppressions=$supp/lsan.supp:print_suppressions=0${LSAN_OPTIONS:+:$LSAN_OPTIONS}"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:suppressions=$supp/ubsan.supp${UBSAN_OPTIONS:+:$UBSAN_OPTIONS}"
cd "$build_dir"
rc=0
ctest --output-on-failure -j "$(nproc)" --timeout 2400 -LE 'asan_slow|slurm' "$@" || rc=$?
end=$(date +%s)
echo "sanitize.sh: build $((built - start)) s, tests $((end - built)) s"
exit $rc
