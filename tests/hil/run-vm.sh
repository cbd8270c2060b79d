#!/usr/bin/env bash
# Real kernel in the loop. Usage: tests/hil/run-vm.sh amd64 | arm64 | arm64-user
#
#   amd64, arm64  boot Debian bookworm's kernel of that arch under qemu (TCG) from an initramfs with
#                 busybox, can-utils, libgpiod's tools, vcan, an out-of-tree gpio-sim and the
#                 project's kernel tests and firmware (built statically here), and turn the guest's
#                 verdict into the exit code.
#   arm64-user    cross-build the project for aarch64 and run its unit tests under
#                 qemu-aarch64-static (ctest with CMAKE_CROSSCOMPILING_EMULATOR).
#
# Exit code: 0 pass, 1 fail, 77 skipped (qemu, a compiler or the Debian archive not usable here).
# Environment: LEVELSCAN_HIL_CACHE (default ~/.cache/levelscan-hil), LEVELSCAN_HIL_JOBS (2),
# LEVELSCAN_HIL_BOOT_TIMEOUT (seconds for the whole guest run, 1200), LEVELSCAN_HIL_KEEP=1 (keep
# the temporary directory), LEVELSCAN_HIL_SCAN_LOG (candump log the loop stage replays),
# LEVELSCAN_HIL_GUEST_BIN_DIR (more executables for the guest's /hil/bin), LEVELSCAN_HIL_HOST_BUILD
# (a configured build dir of this project whose levelscan and levelscan-fw the loop stage may use),
# LEVELSCAN_HIL_USER_CTEST_ARGS (more ctest arguments for arm64-user, e.g. -LE slow),
# LEVELSCAN_HIL_SOURCE=worktree|head (build the working tree, default, or a copy of the committed
# HEAD kept in the cache: for machines where others edit the tree while this runs).
set -euo pipefail
# The whole script is one { } group: bash parses it all before running any of it, so editing
# this file meanwhile cannot derail a run in progress.
{

SKIP=77
HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
REPO=$(cd "$HERE/../.." && pwd)
CACHE=${LEVELSCAN_HIL_CACHE:-$HOME/.cache/levelscan-hil}
JOBS=${LEVELSCAN_HIL_JOBS:-2}
BOOT_TIMEOUT=${LEVELSCAN_HIL_BOOT_TIMEOUT:-1200}
MODE=${1:-}

usage() {
  echo "usage: $0 amd64|arm64|arm64-user" >&2
  exit 2
}
log() { echo "[hil] $*" >&2; }
die() { echo "[hil] FAIL: $*" >&2; exit 1; }
skip() { echo "[hil] SKIPPED: $*" >&2; exit "$SKIP"; }

case "$MODE" in
  amd64 | arm64) ARCH=$MODE ;;
  arm64-user) ARCH=arm64 ;;
  *) usage ;;
esac
HOST_ARCH=$(dpkg --print-architecture 2>/dev/null) || skip "not a Debian host (no dpkg)"

case "$ARCH" in
  amd64)
    TRIPLET=x86_64-linux-gnu KARCH=x86 CROSS=
    QEMU=qemu-system-x86_64 CONSOLE=ttyS0 RESULT_DEV=/dev/ttyS1
    EXTRA_MODULES=()
    ;;
  arm64)
    TRIPLET=aarch64-linux-gnu KARCH=arm64 CROSS=aarch64-linux-gnu-
    QEMU=qemu-system-aarch64 CONSOLE=ttyAMA0 RESULT_DEV=/dev/hvc0
    # virt has one PL011: the result port is a virtio console.
    EXTRA_MODULES=(virtio_mmio virtio_console)
    ;;
esac
CROSS_BUILD=0
[ "$ARCH" != "$HOST_ARCH" ] && CROSS_BUILD=1

mkdir -p "$CACHE"
exec 9> "$CACHE/.lock"
flock 9 # one run at a time per cache: the runs share downloads and build dirs

TMP=$(mktemp -d "${TMPDIR:-/tmp}/levelscan-hil.XXXXXX")
cleanup() {
  if [ "${LEVELSCAN_HIL_KEEP:-0}" = 1 ]; then log "kept $TMP"; else rm -rf "$TMP"; fi
}
trap cleanup EXIT

STAGE_T0=0
STAGE_NAME=
stage_begin() { STAGE_NAME=$1; STAGE_T0=$(date +%s.%N); log "--- $1"; }
stage_end() {
  local t1
  t1=$(date +%s.%N)
  log "--- $STAGE_NAME: $(awk -v a="$STAGE_T0" -v b="$t1" 'BEGIN{printf "%.1f", b-a}') s"
}
RUN_T0=$(date +%s.%N)

# --------------------------------------------------------------------------------------------
# Tools this host needs.

need_tool() { # need_tool PROGRAM WHY
  command -v "$1" > /dev/null || skip "$1 not found ($2); run tests/hil/install-deps.sh"
}
need_tool cmake "build"
need_tool ninja "build"
if [ "$CROSS_BUILD" = 1 ]; then
  need_tool "${CROSS}gcc" "cross compiler"
  need_tool "${CROSS}g++" "cross compiler"
fi
if [ "$MODE" = arm64-user ]; then
  need_tool qemu-aarch64-static "user-mode emulation of the aarch64 unit tests"
else
  need_tool "$QEMU" "system emulation of the $ARCH guest"
  need_tool apt-get "fetching the guest's Debian packages"
  need_tool dpkg-deb "unpacking the guest's Debian packages"
  need_tool readelf "finding the libraries of guest tools"
  need_tool make "building gpio-sim"
  need_tool gzip "compressing the initramfs"
  if command -v cpio > /dev/null; then CPIO=(cpio); elif command -v busybox > /dev/null; then
    CPIO=(busybox cpio); else skip "neither cpio nor busybox found (initramfs)"; fi
fi

# --------------------------------------------------------------------------------------------
# Debian packages: `apt-get download` into $CACHE/debs, once per package version.

DEBS=$CACHE/debs
mkdir -p "$DEBS"

# deb_resolve SPEC[=VERSION]...: one apt-cache call for all the packages deb_fetch will want.
declare -A DEB_VERSION=()
deb_resolve() {
  local pkg ver arch
  while read -r pkg ver arch; do
    DEB_VERSION[$pkg:$arch]=$ver
  done < <(apt-cache show --no-all-versions "$@" 2> /dev/null | awk '
    /^Package:/ { p = $2 } /^Version:/ { v = $2 } /^Architecture:/ { a = $2 }
    /^$/ { if (p != "") print p, v, a; p = "" } END { if (p != "") print p, v, a }')
}

# deb_fetch SPEC: prints the cached .deb's path. SPEC is pkg or pkg:arch, resolved by deb_resolve.
deb_fetch() {
  local spec=$1 pkg arch ver file dl got
  pkg=${spec%%:*}
  if [ "$pkg" != "$spec" ]; then arch=${spec#*:}; else arch=all; fi
  ver=${DEB_VERSION[$pkg:$arch]:-}
  if [ -z "$ver" ] && [ "$arch" = all ]; then arch=$HOST_ARCH; ver=${DEB_VERSION[$pkg:$arch]:-}; fi
  [ -n "$ver" ] || skip "apt-cache knows no $spec (for :arm64 packages run tests/hil/install-deps.sh)"
  file=$DEBS/${pkg}_${ver//:/%3a}_${arch}.deb
  if [ ! -s "$file" ]; then
    dl=$TMP/dl
    rm -rf "$dl" && mkdir -p "$dl"
    (cd "$dl" && apt-get download -q=2 "$pkg:$arch=$ver" 2>&1 |
      grep -v '^W: Download is performed unsandboxed' >&2) || true
    got=$(ls "$dl"/*.deb 2> /dev/null | head -n 1)
    [ -n "$got" ] || skip "apt-get download $pkg:$arch=$ver failed (no network or archive?)"
    mv "$got" "$file"
    log "downloaded $(basename "$file") ($(du -h "$file" | cut -f1))"
    # Older versions of the same package and arch are not needed any more.
    local old
    for old in "$DEBS/${pkg}_"*"_${arch}.deb"; do
      [ "$old" = "$file" ] || rm -f "$old"
    done
  fi
  echo "$file"
}

# deb_extract DEB DIR [PATTERN...]: unpacks DEB (or only the members matching PATTERNs).
deb_extract() {
  local deb=$1 dir=$2
  shift 2
  mkdir -p "$dir"
  if [ $# -eq 0 ]; then
    dpkg-deb -x "$deb" "$dir"
  else
    dpkg-deb --fsys-tarfile "$deb" | tar -x -C "$dir" --wildcards "$@" 2> /dev/null || true
  fi
}

# --------------------------------------------------------------------------------------------
# Static (or, for arm64-user, cross) build of the project.

TOOLCHAIN=$HERE/aarch64-toolchain.cmake
SYSROOT=$CACHE/sysroot-arm64

# arm64 builds of googletest (from /usr/src/googletest) and libgpiod (Debian's arm64 .debs) in a
# prefix tree the toolchain file searches.
prepare_arm64_sysroot() {
  local stamp=$SYSROOT/.stamp gtest_ver gpiod_dev gpiod_lib key
  [ -d /usr/src/googletest ] || skip "/usr/src/googletest missing (install googletest)"
  gtest_ver=$(dpkg-query -W -f='${Version}' googletest 2> /dev/null || echo unknown)
  deb_resolve libgpiod-dev:arm64 libgpiod2:arm64
  gpiod_dev=$(deb_fetch libgpiod-dev:arm64)
  gpiod_lib=$(deb_fetch libgpiod2:arm64)
  key="gtest=$gtest_ver $(basename "$gpiod_dev") $(basename "$gpiod_lib")"
  if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$key" ]; then return 0; fi
  stage_begin "arm64 sysroot: googletest and libgpiod for aarch64"
  rm -rf "$SYSROOT"
  deb_extract "$gpiod_dev" "$SYSROOT"
  deb_extract "$gpiod_lib" "$SYSROOT"
  cmake -S /usr/src/googletest -B "$TMP/gtest-arm64" -G Ninja -DCMAKE_BUILD_TYPE=Release \
    -DCMAKE_TOOLCHAIN_FILE="$TOOLCHAIN" -DCMAKE_INSTALL_PREFIX="$SYSROOT/usr" \
    -DCMAKE_INSTALL_LIBDIR=lib/$TRIPLET > "$TMP/gtest-configure.log" 2>&1 ||
    { cat "$TMP/gtest-configure.log"; die "googletest configure for arm64"; }
  cmake --build "$TMP/gtest-arm64" -j "$JOBS" > "$TMP/gtest-build.log" 2>&1 ||
    { cat "$TMP/gtest-build.log"; die "googletest build for arm64"; }
  cmake --install "$TMP/gtest-arm64" > /dev/null
  echo "$key" > "$stamp"
  stage_end
}

# The guest gets static binaries; the user-mode unit tests use a normal dynamic build (some unit
# tests replace malloc, which a static glibc does not allow).
if [ "$MODE" = arm64-user ]; then BUILD=$CACHE/build-arm64-user LINK=; else BUILD=$CACHE/build-$ARCH LINK=-static; fi
SOURCE=$REPO
# A copy of HEAD with its own index: only changed files are rewritten, so ninja stays incremental.
snapshot_head() {
  local dir=$CACHE/src-head idx=$CACHE/src-head.index
  export GIT_INDEX_FILE=$idx
  if [ -f "$idx" ] && [ -d "$dir" ]; then
    # One-tree merge: rewrites only the files that differ from the last snapshot.
    git -C "$REPO" --work-tree="$dir" update-index -q --refresh > /dev/null 2>&1 || true
    git -C "$REPO" --work-tree="$dir" read-tree -m -u HEAD 2> /dev/null || rm -rf "$dir" "$idx"
  fi
  if [ ! -f "$idx" ] || [ ! -d "$dir" ]; then
    rm -rf "$dir" "$idx"
    mkdir -p "$dir"
    git -C "$REPO" --work-tree="$dir" read-tree HEAD
    git -C "$REPO" --work-tree="$dir" checkout-index -a -f -q
  fi
  unset GIT_INDEX_FILE
  log "building HEAD $(git -C "$REPO" rev-parse --short HEAD) from $dir"
  SOURCE=$dir
}

SOURCE_READY=0
# configure_build DIR CROSS(0|1) LINKFLAGS
configure_build() {
  local dir=$1 cross=$2 link=$3
  if [ "$SOURCE_READY" = 0 ]; then
    case "${LEVELSCAN_HIL_SOURCE:-worktree}" in
      worktree) ;;
      head) snapshot_head ;;
      *) die "LEVELSCAN_HIL_SOURCE is worktree or head" ;;
    esac
    SOURCE_READY=1
  fi
  # A build dir configured from another source tree is started afresh.
  if [ -f "$dir/CMakeCache.txt" ] &&
    ! grep -qx "CMAKE_HOME_DIRECTORY:INTERNAL=$SOURCE" "$dir/CMakeCache.txt"; then
    rm -rf "$dir"
  fi
  local args=(-S "$SOURCE" -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=Release
    -DCMAKE_EXE_LINKER_FLAGS="$link" -DLEVELSCAN_BUILD_BENCH=OFF -DLEVELSCAN_HIL=OFF)
  if [ "$cross" = 1 ]; then
    prepare_arm64_sysroot
    args+=(-DCMAKE_TOOLCHAIN_FILE="$TOOLCHAIN" -DLEVELSCAN_AARCH64_SYSROOT="$SYSROOT")
  fi
  stage_begin "configure $dir"
  cmake "${args[@]}" > "$TMP/configure.log" 2>&1 || { cat "$TMP/configure.log"; die "configure $dir"; }
  stage_end
}
configure_project() { configure_build "$BUILD" "$CROSS_BUILD" "$LINK"; }

# build_targets DIR TARGET...: builds those the project defines; sets BIN[target]=executable.
declare -A BIN=()
build_targets() {
  local dir=$1 have targets=() t f
  shift
  have=$(ninja -C "$dir" -t targets all 2> /dev/null | sed -n 's/^\([^:]*\): .*/\1/p')
  for t in "$@"; do
    if grep -qx "$t" <<< "$have"; then targets+=("$t"); else log "target $t not defined yet"; fi
  done
  BIN=()
  [ ${#targets[@]} -gt 0 ] || return 0
  stage_begin "build ${targets[*]} in $dir"
  cmake --build "$dir" -j "$JOBS" --target "${targets[@]}" > "$TMP/build.log" 2>&1 ||
    { tail -n 60 "$TMP/build.log"; die "build of ${targets[*]}"; }
  stage_end
  for t in "${targets[@]}"; do
    f=$(find "$dir" -type f -name "$t" -perm -u+x -not -path '*/CMakeFiles/*' | head -n 1)
    [ -n "$f" ] || die "target $t built but no executable $t found in $dir"
    BIN[$t]=$f
  done
}

# The guest's binaries: those of these targets the project defines today.
GUEST_TARGETS=(test_can_kernel test_gpio_kernel levelscan-fw)
BUILT_BINS=()
build_guest_binaries() {
  local t
  configure_project
  build_targets "$BUILD" "${GUEST_TARGETS[@]}"
  for t in "${GUEST_TARGETS[@]}"; do
    [ -n "${BIN[$t]:-}" ] || continue
    if grep -q 'program interpreter' <<< "$(readelf -l "${BIN[$t]}")"; then
      die "$t is not static (the guest has only what the initramfs carries)"
    fi
    BUILT_BINS+=("${BIN[$t]}")
  done
}

# The loop stage's input and reference, made on the host: the recorded scan as a candump log
# (LEVELSCAN_HIL_SCAN_LOG, else `levelscan record POINTS --out scan.log --fd`, else the first *.log
# under sim/), the offline answers of the guest's firmware binary (`levelscan-fw --replay scan.log
# --emit`) and the offline `levelscan scan --json POINTS`, all kept in $OUT.
LOOP_SCAN=${LEVELSCAN_HIL_SCAN_LOG:-}
prepare_loop() {
  local f hostdir points ls= fwh=
  for f in "${BUILT_BINS[@]}"; do [ "$(basename "$f")" = levelscan-fw ] && LOOP_WANTED=1; done
  [ "${LOOP_WANTED:-0}" = 1 ] || return 0
  # Host tools, built normally (the offline levelscan links libpng etc., no static need here):
  # in LEVELSCAN_HIL_HOST_BUILD (CTest passes its own build dir) when that defines both, else in
  # $CACHE/build-host.
  hostdir=${LEVELSCAN_HIL_HOST_BUILD:-}
  local host_targets=
  if [ -n "$hostdir" ] && [ -f "$hostdir/CMakeCache.txt" ]; then
    host_targets=$(ninja -C "$hostdir" -t targets all 2> /dev/null || true)
  fi
  if [ -n "$host_targets" ] &&
    grep -qx "CMAKE_HOME_DIRECTORY:INTERNAL=$SOURCE" "$hostdir/CMakeCache.txt" &&
    grep -q '^levelscan: ' <<< "$host_targets" && grep -q '^levelscan-fw: ' <<< "$host_targets"; then
    log "host tools from $hostdir"
  else
    hostdir=$CACHE/build-host
    configure_build "$hostdir" 0 ""
  fi
  build_targets "$hostdir" levelscan levelscan-fw
  ls=${BIN[levelscan]:-}
  fwh=${BIN[levelscan-fw]:-}
  points=${LEVELSCAN_HIL_SCAN_POINTS:-$SOURCE/sim/data/office_door_flush.pcd}
  stage_begin "loop: recorded scan and offline reference"
  if [ -n "${LEVELSCAN_HIL_SCAN_LOG:-}" ]; then
    LOOP_SCAN=$LEVELSCAN_HIL_SCAN_LOG
  elif [ -n "$ls" ] && [ -f "$points" ]; then
    LOOP_SCAN=$TMP/$(basename "${points%.*}").log
    "$ls" record "$points" --out "$LOOP_SCAN" --fd > "$OUT/record.out" 2>&1 ||
      { cat "$OUT/record.out"; die "levelscan record $points failed"; }
  else
    LOOP_SCAN=$(find "$SOURCE/sim" -name '*.log' -type f 2> /dev/null | sort | head -n 1)
  fi
  if [ -z "$LOOP_SCAN" ]; then
    log "no recorded scan: the loop stage will be skipped (and so fail: levelscan-fw is built)"
    stage_end
    return 0
  fi
  cp "$LOOP_SCAN" "$OUT/scan.log"
  log "scan $(basename "$LOOP_SCAN"): $(wc -l < "$LOOP_SCAN") frames"
  # The guest's own firmware binary, offline (arm64: under qemu-aarch64-static): its answers must
  # be the guest's frame for frame. The host build's answers (another arch) are only compared
  # for information: floating point may round differently there.
  local guest_fw= run=()
  for f in "${BUILT_BINS[@]}"; do [ "$(basename "$f")" = levelscan-fw ] && guest_fw=$f; done
  if [ "$CROSS_BUILD" = 1 ]; then
    need_tool qemu-aarch64-static "the offline replay of the aarch64 firmware"
    run=(qemu-aarch64-static)
  fi
  timeout 900 "${run[@]}" "$guest_fw" --replay "$LOOP_SCAN" --deterministic \
    --emit "$OUT/expected.log" > "$OUT/offline-fw.out" 2>&1 ||
    { cat "$OUT/offline-fw.out"; die "offline levelscan-fw --replay (the guest's binary) failed"; }
  if [ "$CROSS_BUILD" = 1 ] && [ -n "$fwh" ]; then
    timeout 300 "$fwh" --replay "$LOOP_SCAN" --deterministic --emit "$OUT/expected-host.log" \
      > "$OUT/offline-fw-host.out" 2>&1 ||
      { cat "$OUT/offline-fw-host.out"; die "offline levelscan-fw --replay (host build) failed"; }
  fi
  if [ -n "$ls" ] && [ -f "$points" ]; then
    "$ls" scan --json --quiet "$points" > "$OUT/offline-scan.json" 2> "$OUT/offline-scan.err" ||
      { cat "$OUT/offline-scan.err"; die "levelscan scan --json $points failed"; }
  fi
  stage_end
}

# --------------------------------------------------------------------------------------------
# arm64-user: the plain unit tests under qemu-aarch64-static.

if [ "$MODE" = arm64-user ]; then
  configure_project
  stage_begin "build everything (aarch64)"
  cmake --build "$BUILD" -j "$JOBS" > "$TMP/build.log" 2>&1 ||
    { tail -n 60 "$TMP/build.log"; die "aarch64 build"; }
  stage_end
  stage_begin "ctest under qemu-aarch64-static"
  # Kernel tests need vcan/gpio-sim (they run in the arm64 VM); qemu-user reaches the host kernel.
  rc=0
  # The plain unit suites only: end-to-end tests run host tools (python, cmake scripts) on the
  # aarch64 binaries without the emulator, and the scene sweeps take tens of minutes emulated.
  ctest --test-dir "$BUILD" -j "$JOBS" --output-on-failure --timeout 600 -LE 'hil|kernel' \
    -R '^(LevelScanner|BitImage|ForwardView|core_no_allocation|protocol|candump|can|gpio|pointio|replay|robustness|firmware)[.]|^core_no_allocation$' \
    -E '_kernel|^hil_|python|dbc|canplayer|firmware[.]cli|MatchesTheSlowReference' \
    ${LEVELSCAN_HIL_USER_CTEST_ARGS:-} || rc=$?
  stage_end
  if [ "$rc" -ne 0 ]; then
    # ctest exits 8 when no tests matched; anything else is a failure.
    die "aarch64 unit tests failed under qemu-aarch64-static (ctest rc $rc)"
  fi
  log "PASS: aarch64 unit tests under qemu-aarch64-static"
  exit 0
fi

# --------------------------------------------------------------------------------------------
# Kernel, modules and gpio-sim.

stage_begin "resolve $ARCH kernel and packages"
# linux-image-<arch> names the image and its exact version: "Depends: linux-image-6.1.0-58-amd64 (= 6.1.194-1)".
read -r KPKG KVER < <(apt-cache show --no-all-versions "linux-image-$ARCH:$ARCH" 2> /dev/null |
  sed -n 's/^Depends:.*\(linux-image-[0-9][^ ,:]*\) (= \([^)]*\)).*/\1 \2/p' | head -n 1) || true
[ -n "${KPKG:-}" ] && [ -n "${KVER:-}" ] ||
  skip "apt-cache knows no linux-image-$ARCH:$ARCH (run tests/hil/install-deps.sh)"
KREL=${KPKG#linux-image-}                 # 6.1.0-58-amd64
KSERIES=$(cut -d. -f1-2 <<< "$KREL")      # 6.1
# Headers, kbuild and source at the image's exact version; the guest's userland at the newest.
deb_resolve "$KPKG:$ARCH=$KVER" "linux-headers-$KREL:$ARCH=$KVER" \
  "linux-headers-${KREL%-*}-common=$KVER" "linux-kbuild-$KSERIES:$HOST_ARCH=$KVER" \
  "linux-source-$KSERIES=$KVER" "busybox-static:$ARCH" "can-utils:$ARCH" "gpiod:$ARCH" \
  "libgpiod2:$ARCH" "libc6:$ARCH"
log "kernel $KREL (Debian $KVER)"
stage_end

stage_begin "fetch packages"
KDEB=$(deb_fetch "$KPKG:$ARCH")
HDEB=$(deb_fetch "linux-headers-$KREL:$ARCH")
HCDEB=$(deb_fetch "linux-headers-${KREL%-*}-common")
KBDEB=$(deb_fetch "linux-kbuild-$KSERIES:$HOST_ARCH")
SRCDEB=$(deb_fetch "linux-source-$KSERIES")
BBDEB=$(deb_fetch "busybox-static:$ARCH")
CUDEB=$(deb_fetch "can-utils:$ARCH")
GTDEB=$(deb_fetch "gpiod:$ARCH")
LGDEB=$(deb_fetch "libgpiod2:$ARCH")
LCDEB=$(deb_fetch "libc6:$ARCH")
stage_end

# Kernel image and the modules the guest loads, closed over their modinfo "depends=" (the .deb
# has no modules.dep: depmod makes it at install time).
KDIR=$CACHE/kernel-$KREL-$KVER
GUEST_MODULES=(configfs can can-raw can-dev vcan "${EXTRA_MODULES[@]}")
if [ ! -f "$KDIR/.stamp" ]; then
  stage_begin "unpack kernel $KREL"
  rm -rf "$CACHE"/kernel-*-"$ARCH"-* "$KDIR" 2> /dev/null || true
  ex=$TMP/kernel
  deb_extract "$KDEB" "$ex" # 400 MB unpacked, but one pass (3 s) beats picking members
  (cd "$ex" && find "lib/modules/$KREL" -name '*.ko*') > "$TMP/kernel.list"
  mod_path() { # mod_path NAME: the module file (names compare with - and _ alike)
    awk -v m="$1" '{ n = $0; sub(/.*\//, "", n); sub(/\.ko.*$/, "", n); gsub(/_/, "-", n);
        mm = m; gsub(/_/, "-", mm); if (n == mm) { print; exit } }' "$TMP/kernel.list"
  }
  mod_file() { # mod_file PATH: the uncompressed .ko
    local f=$ex/$1
    case "$f" in
      *.ko.xz) [ -f "${f%.xz}" ] || xz -dc "$f" > "${f%.xz}"; f=${f%.xz} ;;
      *.ko.zst) [ -f "${f%.zst}" ] || zstd -qdc "$f" > "${f%.zst}"; f=${f%.zst} ;;
    esac
    echo "$f"
  }
  mod_depends() { tr '\0' '\n' < "$1" | sed -n 's/^depends=//p' | head -n 1 | tr ',' ' '; }
  declare -A member=()
  add_module() { # add_module NAME: it and its depends=, recursively
    local p d
    [ -n "${member[$1]:-}" ] && return 0
    p=$(mod_path "$1")
    if [ -z "$p" ]; then
      grep -q "/${1//[-_]/[-_]}\.ko" "$ex/lib/modules/$KREL/modules.builtin" ||
        die "module $1 is neither a module of nor built into $KREL"
      log "module $1 is built in"
      member[$1]=builtin
      return 0
    fi
    member[$1]=$p
    for d in $(mod_depends "$(mod_file "$p")"); do add_module "$d"; done
  }
  for m in "${GUEST_MODULES[@]}"; do add_module "$m"; done
  # Load order: dependencies first.
  declare -A placed=()
  order=()
  place() {
    local p=$1 d
    [ "$p" = builtin ] || [ -n "${placed[$p]:-}" ] && return 0
    placed[$p]=1
    for d in $(mod_depends "$(mod_file "$p")"); do place "${member[$d]}"; done
    order+=("$p")
  }
  for p in "${member[@]}"; do place "$p"; done
  mkdir -p "$KDIR/modules"
  : > "$KDIR/modules/load-order"
  for p in "${order[@]}"; do
    f=$(mod_file "$p")
    cp "$f" "$KDIR/modules/"
    basename "$f" >> "$KDIR/modules/load-order"
  done
  cp "$ex/boot/vmlinuz-$KREL" "$KDIR/vmlinuz"
  rm -rf "$ex" "$TMP/kernel.list"
  touch "$KDIR/.stamp"
  log "modules: $(tr '\n' ' ' < "$KDIR/modules/load-order")"
  stage_end
fi

# gpio-sim, out of tree: Debian does not enable CONFIG_GPIO_SIM. Its source comes from
# linux-source at the image's exact version; irq_to_desc() is not exported to modules, so the
# copied irq_sim.c calls generic_handle_irq() instead.
SRC=$CACHE/src-gpio-sim-$KVER
if [ ! -f "$SRC/.stamp" ]; then
  stage_begin "extract gpio-sim sources from linux-source-$KSERIES"
  rm -rf "$CACHE"/src-gpio-sim-* 2> /dev/null || true
  mkdir -p "$SRC"
  top=linux-source-$KSERIES
  dpkg-deb --fsys-tarfile "$SRCDEB" | tar -xO "./usr/src/$top.tar.xz" | xz -dc |
    tar -x -C "$TMP" "$top/drivers/gpio/gpio-sim.c" "$top/drivers/gpio/gpiolib.h" \
      "$top/kernel/irq/irq_sim.c" "$top/COPYING"
  cp "$TMP/$top/drivers/gpio/gpio-sim.c" "$SRC/gpio-sim-main.c"
  cp "$TMP/$top/drivers/gpio/gpiolib.h" "$SRC/gpiolib.h"
  cp "$TMP/$top/COPYING" "$SRC/COPYING"
  grep -q 'handle_simple_irq(irq_to_desc(irqnum))' "$TMP/$top/kernel/irq/irq_sim.c" ||
    die "irq_sim.c of $KVER has changed: the generic_handle_irq patch does not apply"
  sed 's/handle_simple_irq(irq_to_desc(irqnum))/generic_handle_irq(irqnum)/' \
    "$TMP/$top/kernel/irq/irq_sim.c" > "$SRC/irq-sim.c"
  printf 'obj-m := gpio-sim.o\ngpio-sim-y := gpio-sim-main.o irq-sim.o\n' > "$SRC/Kbuild"
  rm -rf "${TMP:?}/$top"
  touch "$SRC/.stamp"
  stage_end
fi

SIMKO=$KDIR/gpio-sim.ko
if [ ! -f "$SIMKO" ]; then
  stage_begin "build gpio-sim.ko against linux-headers-$KREL"
  hdr=$TMP/headers
  deb_extract "$HDEB" "$hdr"
  deb_extract "$HCDEB" "$hdr"
  deb_extract "$KBDEB" "$hdr"
  kb=$hdr/usr/src/linux-headers-$KREL
  # The arch tree includes the common tree by its absolute /usr/src path.
  sed -i "s|/usr/src/|$hdr/usr/src/|" "$kb/Makefile"
  cp -r "$SRC" "$TMP/gpio-sim"
  make_args=(-C "$kb" M="$TMP/gpio-sim" -j "$JOBS" modules)
  if [ "$CROSS_BUILD" = 1 ]; then make_args+=(ARCH="$KARCH" CROSS_COMPILE="$CROSS"); fi
  make "${make_args[@]}" > "$TMP/gpio-sim-build.log" 2>&1 ||
    { cat "$TMP/gpio-sim-build.log"; die "gpio-sim build"; }
  cp "$TMP/gpio-sim/gpio-sim.ko" "$SIMKO"
  rm -rf "$hdr" "$TMP/gpio-sim"
  stage_end
fi

# --------------------------------------------------------------------------------------------
# The project's binaries for the guest.

OUT=$CACHE/out-$ARCH
rm -rf "$OUT" && mkdir -p "$OUT"
build_guest_binaries
prepare_loop

# --------------------------------------------------------------------------------------------
# Initramfs.

stage_begin "initramfs"
ROOT=$TMP/root
mkdir -p "$ROOT"/{bin,sbin,usr/bin,lib/modules/hil,hil/bin,hil/data,proc,sys,dev,tmp,etc}
deb_extract "$BBDEB" "$TMP/busybox"
cp "$TMP/busybox/bin/busybox" "$ROOT/bin/busybox"
cp "$KDIR"/modules/*.ko "$SIMKO" "$ROOT/lib/modules/hil/"
{ cat "$KDIR/modules/load-order"; echo gpio-sim.ko; } > "$ROOT/lib/modules/hil/load-order"
install -m 0755 "$HERE/guest-init.sh" "$ROOT/init"

# can-utils and libgpiod's tools are dynamic: copy their interpreter and NEEDED libraries from
# the guest arch's own .debs.
LIBROOT=$TMP/libroot
for d in "$CUDEB" "$GTDEB" "$LGDEB" "$LCDEB"; do deb_extract "$d" "$LIBROOT"; done
find_lib() { # find_lib SONAME: path in LIBROOT
  local d
  for d in "lib/$TRIPLET" "usr/lib/$TRIPLET" lib usr/lib; do
    [ -e "$LIBROOT/$d/$1" ] && { echo "$LIBROOT/$d/$1"; return 0; }
  done
  return 1
}
declare -A copied=()
copy_needed() { # copy_needed ELF: its interpreter and NEEDED closure into ROOT
  local elf=$1 interp lib src
  interp=$(readelf -l "$elf" | sed -n 's/.*Requesting program interpreter: \(.*\)]/\1/p')
  if [ -n "$interp" ] && [ -z "${copied[$interp]:-}" ]; then
    copied[$interp]=1
    mkdir -p "$ROOT$(dirname "$interp")"
    cp -L "$LIBROOT$interp" "$ROOT$interp" || die "interpreter $interp not in libc6:$ARCH"
  fi
  for lib in $(readelf -d "$elf" | sed -n 's/.*(NEEDED).*\[\(.*\)\]/\1/p'); do
    [ -n "${copied[$lib]:-}" ] && continue
    copied[$lib]=1
    src=$(find_lib "$lib") || die "library $lib (needed by $(basename "$elf")) not found"
    mkdir -p "$ROOT/lib/$TRIPLET"
    cp -L "$src" "$ROOT/lib/$TRIPLET/$lib"
    copy_needed "$src"
  done
}
for t in candump cansend canplayer cangen; do
  cp "$LIBROOT/usr/bin/$t" "$ROOT/usr/bin/$t"
  copy_needed "$ROOT/usr/bin/$t"
done
for t in gpiodetect gpioinfo gpioget gpioset gpiomon gpiofind; do
  cp "$LIBROOT/usr/bin/$t" "$ROOT/usr/bin/$t"
  copy_needed "$ROOT/usr/bin/$t"
done
for f in "${BUILT_BINS[@]}"; do cp "$f" "$ROOT/hil/bin/"; done
# More guest executables for trying things by hand (static, or dynamic on the guest's libc).
if [ -n "${LEVELSCAN_HIL_GUEST_BIN_DIR:-}" ]; then
  for f in "$LEVELSCAN_HIL_GUEST_BIN_DIR"/*; do
    [ -f "$f" ] || continue
    cp "$f" "$ROOT/hil/bin/"
    if readelf -h "$f" > /dev/null 2>&1; then copy_needed "$f"; fi
    log "extra guest binary $(basename "$f")"
  done
fi
if [ -n "$LOOP_SCAN" ]; then cp "$LOOP_SCAN" "$ROOT/hil/data/"; fi
INITRD=$TMP/initrd.cpio.gz
(cd "$ROOT" && find . | LC_ALL=C sort | "${CPIO[@]}" -o -H newc 2> /dev/null) | gzip -1 > "$INITRD"
log "initramfs $(du -h "$INITRD" | cut -f1): busybox, can-utils, gpiod tools, $(wc -l < "$ROOT/lib/modules/hil/load-order") modules, ${#BUILT_BINS[@]} project binaries${LOOP_SCAN:+, scan $(basename "$LOOP_SCAN")}"
rm -rf "$ROOT" "$LIBROOT" "$TMP/busybox"
stage_end

# --------------------------------------------------------------------------------------------
# Boot.

CMDLINE="console=$CONSOLE quiet panic=-1 hil_result=$RESULT_DEV hil_arch=$ARCH"
case "$ARCH" in
  amd64)
    QARGS=(-accel tcg -m 512 -smp 1 -nodefaults -display none -no-reboot
      -serial "file:$OUT/console.log" -serial "file:$OUT/result.txt")
    ;;
  arm64)
    QARGS=(-M virt -cpu cortex-a57 -accel tcg -m 512 -smp 1 -nodefaults -display none -no-reboot
      -serial "file:$OUT/console.log"
      -device virtio-serial-device -chardev "file,id=result,path=$OUT/result.txt"
      -device virtconsole,chardev=result)
    ;;
esac
stage_begin "boot $ARCH guest ($QEMU, TCG)"
qrc=0
timeout --kill-after=10 "$BOOT_TIMEOUT" "$QEMU" "${QARGS[@]}" \
  -kernel "$KDIR/vmlinuz" -initrd "$INITRD" -append "$CMDLINE" || qrc=$?
stage_end
if [ "$qrc" -eq 124 ]; then log "qemu timed out after $BOOT_TIMEOUT s"; fi
if [ "$qrc" -ne 0 ] && [ "$qrc" -ne 124 ] && [ ! -s "$OUT/console.log" ]; then
  skip "$QEMU could not run here (rc $qrc)"
fi

echo "----- guest console ($OUT/console.log)"
tr -d '\r' < "$OUT/console.log" || true
echo "----- guest verdict ($OUT/result.txt)"
tr -d '\r' < "$OUT/result.txt" > "$OUT/result.clean" 2> /dev/null || : > "$OUT/result.clean"
# Artifacts (base64 between markers) go to $OUT; the rest is the verdict.
awk -v out="$OUT" '
  /^HIL-ARTIFACT-BEGIN / { name = $2; file = out "/" name ".b64"; printf "" > file; next }
  /^HIL-ARTIFACT-END /   { close(file); name = ""; next }
  name != ""             { print >> file; next }
  { print }' "$OUT/result.clean" | tee "$OUT/verdict.txt"
for f in "$OUT"/*.b64; do
  [ -e "$f" ] || continue
  base64 -d "$f" > "${f%.b64}" 2> /dev/null && rm -f "$f"
done

# Every project binary put in the image must have run, not been skipped.
fail=0
grep -q '^HIL-VERDICT PASS$' "$OUT/verdict.txt" || fail=1
grep -q '^HIL-STAGE [^ ]* FAIL' "$OUT/verdict.txt" && fail=1
for f in "${BUILT_BINS[@]}"; do
  case "$(basename "$f")" in
    test_can_kernel) s=can-kernel ;;
    test_gpio_kernel) s=gpio-kernel ;;
    levelscan-fw) s=loop ;;
  esac
  grep -q "^HIL-STAGE $s PASS" "$OUT/verdict.txt" ||
    { log "stage $s did not pass although $(basename "$f") was built"; fail=1; }
done
# The loop's answers, decoded with the DBC, against the offline replay of the same scan.
if grep -q '^HIL-STAGE loop PASS' "$OUT/verdict.txt"; then
  check=(python3 "$HERE/check_loop.py" --dbc "$SOURCE/drivers/protocol/levelscan.dbc" --got "$OUT/fw.log")
  [ -f "$OUT/expected.log" ] && check+=(--expected "$OUT/expected.log")
  [ -f "$OUT/offline-scan.json" ] && check+=(--offline-json "$OUT/offline-scan.json")
  echo "----- loop check"
  "${check[@]}" || { log "loop: the guest's results do not match the offline reference"; fail=1; }
  if [ -f "$OUT/expected-host.log" ]; then
    echo "----- for information: against the $HOST_ARCH build's offline replay"
    python3 "$HERE/check_loop.py" --dbc "$SOURCE/drivers/protocol/levelscan.dbc" --got "$OUT/fw.log" \
      --expected "$OUT/expected-host.log" > "$OUT/cross-arch.txt" 2>&1 &&
      echo "identical result frames" ||
      echo "$(grep -c '^check_loop: scan' "$OUT/cross-arch.txt") result frames differ ($OUT/cross-arch.txt)"
  fi
fi
for s in vcan gpio-sim rig-can rig-gpio; do
  grep -q "^HIL-STAGE $s PASS" "$OUT/verdict.txt" || { log "rig stage $s did not pass"; fail=1; }
done
total=$(awk -v a="$RUN_T0" -v b="$(date +%s.%N)" 'BEGIN{printf "%.1f", b-a}')
if [ "$fail" -eq 0 ]; then
  log "PASS: $ARCH guest, kernel $KREL, ${total} s in all"
  exit 0
fi
log "FAIL: $ARCH guest (qemu rc $qrc), ${total} s in all; logs in $OUT"
exit 1
}
