#!/usr/bin/env bash
# Installs what levelscan needs on a fresh Debian bookworm machine (idempotent; root or sudo).
set -euo pipefail
packages=(
  build-essential cmake ninja-build pkg-config python3 python3-pip
  libeigen3-dev libgtest-dev libbenchmark-dev nlohmann-json3-dev libcli11-dev libpng-dev
  libgpiod-dev gpiod can-utils
  # robustness (.ci/robustness, docs/robustness.md): clang with ASan/UBSan/libFuzzer runtimes and
  # FuzzedDataProvider.h (libclang-rt-14-dev), llvm-symbolizer (llvm) for readable reports,
  # clang-tidy (with run-clang-tidy) and cppcheck
  clang libclang-rt-14-dev llvm clang-tidy cppcheck
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${missing[@]}"
fi
# cantools and python-can prove the DBC and our candump logs against independent decoders.
if ! python3 -c "import cantools, can" 2>/dev/null; then
  python3 -m pip install -q cantools python-can 2>/dev/null ||
    python3 -m pip install -q --break-system-packages cantools python-can
fi
# the real-kernel VM tests (tests/hil) need qemu, a cross compiler and busybox
"$(dirname "$0")/../tests/hil/install-deps.sh"
