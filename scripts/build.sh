#!/usr/bin/env bash
# Configures and builds cavebench. Usage: scripts/build.sh [BUILD_DIR] [extra cmake args...]
# BUILD_DIR defaults to build/ (Release). The cavebench binary lands in BUILD_DIR/apps/cavebench.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build_dir=${1:-"$root/build"}
shift || true
jobs=${CAVEBENCH_JOBS:-$(nproc)}
# ccache when installed (a cold cache costs nothing extra; CCACHE_DISABLE=1 switches it off).
launcher=()
if command -v ccache >/dev/null; then
  launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
fi
cmake -S "$root" -B "$build_dir" -DCMAKE_BUILD_TYPE=${CAVEBENCH_BUILD_TYPE:-Release} "${launcher[@]}" "$@" >/dev/null
cmake --build "$build_dir" -j "$jobs"
