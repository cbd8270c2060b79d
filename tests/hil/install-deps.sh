#!/bin/sh
# Installs what tests/hil/run-vm.sh needs on a Debian bookworm host (idempotent; root or sudo).
# The guest's own parts (kernel, headers, busybox, can-utils, libc of the guest's arch) are not
# installed: run-vm.sh fetches them with `apt-get download` into its cache. What is needed here is
# the arm64 package lists (for `apt-get download <pkg>:arm64`), qemu, the cross compiler, and the
# host side of the builds.
set -eu

SUDO=
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo > /dev/null || { echo "install-deps.sh: run as root (or install sudo)" >&2; exit 1; }
  SUDO=sudo
fi

packages="build-essential cmake ninja-build make gcc libc6-dev pkg-config
  libgtest-dev googletest libgpiod-dev libeigen3-dev
  gcc-aarch64-linux-gnu g++-aarch64-linux-gnu libc6-dev-arm64-cross
  qemu-system-x86 qemu-system-arm qemu-user-static
  busybox-static xz-utils zstd gzip dpkg-dev binutils util-linux git python3 python3-pip
  libelf1 zlib1g"
# (libelf1 and zlib1g: objtool of linux-kbuild, run by the x86 module build.)

missing=
for p in $packages; do
  dpkg-query -W -f='${Status}' "$p" 2> /dev/null | grep -q "install ok installed" || missing="$missing $p"
done
update=0
if ! dpkg --print-foreign-architectures | grep -qx arm64; then
  $SUDO dpkg --add-architecture arm64
  update=1
fi
# The arm64 lists must be there even when every package is.
apt-cache show --no-all-versions linux-image-arm64:arm64 > /dev/null 2>&1 || update=1
if [ -n "$missing" ] || [ "$update" = 1 ]; then
  $SUDO apt-get update -qq
fi
if [ -n "$missing" ]; then
  # shellcheck disable=SC2086
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends $missing
fi

# cantools (PyPI) decodes the loop stage's result frames with the DBC (tests/hil/check_loop.py).
if ! python3 -c 'import cantools' 2> /dev/null; then
  python3 -m pip install -q cantools 2> /dev/null ||
    python3 -m pip install -q --break-system-packages cantools
fi
