#!/usr/bin/env bash
# Installs what lbdem needs on a fresh Debian 12 machine (as root), then configures
# and builds one CMake preset. Idempotent: packages already present are not
# reinstalled and an existing build tree is only rebuilt.
#   scripts/setup.sh [PRESET] [--packages-only]   (default: release; --packages-only:
#                                                  install PRESET's packages, no build)
set -euo pipefail
preset=${1:-release}
root=$(cd "$(dirname "$0")/.." && pwd)

packages=(build-essential cmake ninja-build git pkg-config
  libeigen3-dev libhdf5-dev libgtest-dev libgmock-dev libbenchmark-dev
  libtomlplusplus-dev libcli11-dev libfmt-dev nlohmann-json3-dev
  python3 python3-numpy python3-matplotlib python3-h5py)
[ "$preset" = offload-nvptx ] && packages+=(gcc-12-offload-nvptx)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  sudo_cmd=""; [ "$(id -u)" -ne 0 ] && sudo_cmd="sudo"
  $sudo_cmd apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo_cmd apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

[ "${2:-}" = --packages-only ] && exit 0

cd "$root"
# build.ninja, not CMakeCache.txt: a configure that failed (e.g. before the
# packages were there) leaves a cache but no build files
if [ ! -f "build/$preset/build.ninja" ]; then
  cmake --preset "$preset" >/dev/null
fi
cmake --build --preset "$preset" -j"$(nproc)"
