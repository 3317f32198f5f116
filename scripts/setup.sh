#!/usr/bin/env bash
# Installs every Debian package cavebench needs. Idempotent: when everything is present it only
# checks (about a second) and installs nothing. Usage: scripts/setup.sh [--with-slurm]
# clang-format is for the format check (scripts/format.sh). clang and libclang-rt-dev
# (libclang_rt.fuzzer, not pulled in without recommends) are for the
# libFuzzer targets (scripts/fuzz.sh).
set -euo pipefail

packages=(
  build-essential cmake pkg-config git
  libeigen3-dev libyaml-cpp-dev nlohmann-json3-dev libcli11-dev libtbb-dev
  libassimp-dev libembree-dev libopenvdb-dev libtinyxml2-dev
  liboctomap-dev libdynamicedt3d-dev libpcl-dev
  libnlopt-cxx-dev libosmesa6-dev libpng-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  clang libclang-rt-dev clang-format
  python3 python3-matplotlib python3-numpy python3-yaml
)
if [[ "${1:-}" == "--with-slurm" ]]; then
  packages+=(slurm-wlm munge)
fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [[ ${#missing[@]} -eq 0 ]]; then
  exit 0
fi

echo "setup.sh: installing ${#missing[@]} missing package(s): ${missing[*]}"
SUDO=""
if [[ $(id -u) -ne 0 ]]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "setup.sh: done"
