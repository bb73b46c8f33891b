#!/usr/bin/env bash
# Installs every Debian 12 package obsfm needs (idempotent), then configures and
# builds obsfm in build/ (Release). Run as root on a fresh machine, or with sudo.
#   tools/setup.sh              install + build
#   OBSFM_SKIP_APT=1 tools/setup.sh   build only
#   OBSFM_CHECKS=1 tools/setup.sh     also the sanitized check build in
#     build-check/ (Clang, ASan + UBSan, libFuzzer targets) that the
#     checks/ tests run; CI sets it
set -euo pipefail
cd "$(dirname "$0")/.."

# One list for the whole project, later stages included.
PACKAGES=(
  build-essential cmake ninja-build pkg-config git clang-format
  libeigen3-dev libopenblas-dev libceres-dev libopencv-dev
  libvulkan-dev mesa-vulkan-drivers glslang-tools spirv-tools vulkan-tools
  ocl-icd-opencl-dev opencl-headers opencl-clhpp-headers pocl-opencl-icd clinfo
  libnanoflann-dev libboost-dev libboost-graph-dev
  libsqlite3-dev sqlite3 libproj-dev proj-bin libgeographiclib-dev
  libexiv2-dev libcli11-dev libspdlog-dev nlohmann-json3-dev
  libgtest-dev libgmock-dev libvlfeat-dev clang libclang-rt-14-dev
  openmpi-bin libopenmpi-dev
  qemu-user
  colmap chromium
)

if [[ "${OBSFM_SKIP_APT:-0}" != 1 ]]; then
  missing=()
  for p in "${PACKAGES[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" ||
      missing+=("$p")
  done
  if ((${#missing[@]})); then
    SUDO=""
    [[ $(id -u) -ne 0 ]] && SUDO=sudo
    export DEBIAN_FRONTEND=noninteractive
    $SUDO apt-get update -qq
    $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
  fi
fi

# COLMAP 4.1.1, a peer of the COLMAP 4 database tests, from the shared
# peers folder where a machine has one (CI's does; elsewhere those tests
# skip and read as skipped).
PEER4=../shared/peers/colmap-4.1.1
if [[ "${OBSFM_SKIP_APT:-0}" != 1 && -x $PEER4/install.sh ]] &&
  ! command -v colmap4 > /dev/null 2>&1; then
  SUDO=""
  [[ $(id -u) -ne 0 ]] && SUDO=sudo
  $SUDO "$PEER4/install.sh" /usr/local/bin
fi

BUILD_TYPE=${OBSFM_BUILD_TYPE:-Release}
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE="$BUILD_TYPE" ${OBSFM_CMAKE_ARGS:-}
cmake --build build -j"$(nproc)"

if [[ "${OBSFM_CHECKS:-0}" == 1 ]]; then
  # The GPU backends stay out: their drivers are not ours to sanitize.
  CC=clang CXX=clang++ cmake -S . -B build-check -G Ninja \
    -DCMAKE_BUILD_TYPE=None -DCMAKE_CXX_FLAGS="-O1 -gline-tables-only" \
    -DOBSFM_SANITIZE=ON -DOBSFM_FUZZ=ON -DOBSFM_VULKAN=OFF -DOBSFM_OPENCL=OFF
  cmake --build build-check -j"$(nproc)" --target obsfm_checks
fi
