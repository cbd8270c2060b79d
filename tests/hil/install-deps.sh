#!/bin/sh
# Installs what tests/hil/run-vm.sh needs on a Debian bookworm host (run as root).
# The guest's own parts (kernel, headers, busybox, can-utils, libc of the guest's arch) are not
# installed: run-vm.sh fetches them with `apt-get download` into its cache.
set -eu

if [ "$(id -u)" -ne 0 ]; then
  echo "install-deps.sh: run as root" >&2
  exit 1
fi

# arm64 package lists, so that run-vm.sh can `apt-get download <pkg>:arm64`.
if ! dpkg --print-foreign-architectures | grep -qx arm64; then
  dpkg --add-architecture arm64
fi
apt-get update

export DEBIAN_FRONTEND=noninteractive
apt-get install -y --no-install-recommends \
  build-essential cmake ninja-build make gcc libc6-dev \
  libgtest-dev googletest libgpiod-dev libeigen3-dev \
  gcc-aarch64-linux-gnu g++-aarch64-linux-gnu libc6-dev-arm64-cross \
  qemu-system-x86 qemu-system-arm qemu-user-static \
  busybox-static xz-utils zstd gzip dpkg-dev binutils util-linux \
  libelf1 zlib1g  # objtool of linux-kbuild (x86 module build)

# cantools (PyPI) decodes the loop stage's result frames with the DBC (tests/hil/check_loop.py).
if ! python3 -c 'import cantools' 2> /dev/null; then
  apt-get install -y --no-install-recommends python3 python3-pip
  python3 -m pip install --quiet cantools ||
    python3 -m pip install --quiet --break-system-packages cantools
fi
