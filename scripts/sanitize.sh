#!/usr/bin/env bash
# Builds the whole project with clang under AddressSanitizer + UndefinedBehaviorSanitizer (every
# finding fatal) in its own build dir and runs the CTest suite, except the VM tests (label hil).
# Usage: scripts/sanitize.sh [extra ctest args]
#   LEVELSCAN_ASAN_BUILD_DIR  build dir (default: <repo>/build-asan)
#   LEVELSCAN_ASAN_WERROR     ON/OFF for -Werror (default OFF: clang's warnings differ from gcc's,
#                             and this job is about runtime findings; static-analysis.sh and the
#                             gcc build keep the warnings honest)
#   JOBS                      parallel build/test jobs (default: nproc)
set -euo pipefail
top="$(cd "$(dirname "$0")/.." && pwd)"
build="${LEVELSCAN_ASAN_BUILD_DIR:-$top/build-asan}"
jobs="${JOBS:-$(nproc)}"
cc="${CC:-clang}"
cxx="${CXX:-clang++}"
# -fno-sanitize=vptr: UBSan's vptr check needs RTTI, and the onboard libraries are built with
# -fno-rtti (levelscan_no_exceptions); tests linking them would miss their typeinfo.
san="-fsanitize=address,undefined -fno-sanitize=vptr -fno-sanitize-recover=all -fno-omit-frame-pointer"

cmake -S "$top" -B "$build" -G Ninja \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_C_COMPILER="$cc" -DCMAKE_CXX_COMPILER="$cxx" \
  -DCMAKE_C_FLAGS="$san" -DCMAKE_CXX_FLAGS="$san" \
  -DCMAKE_EXE_LINKER_FLAGS="$san" -DCMAKE_SHARED_LINKER_FLAGS="$san" \
  -DLEVELSCAN_WERROR="${LEVELSCAN_ASAN_WERROR:-OFF}" \
  -DLEVELSCAN_BUILD_BENCH=OFF -DLEVELSCAN_HIL=OFF >/dev/null
cmake --build "$build" -j "$jobs"

# halt_on_error and abort make a finding fail the test; detect_leaks also catches lost buffers.
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:halt_on_error=1:abort_on_error=1:strict_string_checks=1:detect_stack_use_after_return=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1}"
# Sanitized code runs 2-5x slower: a longer per-test timeout than the plain suite's.
# install_find_package builds a consumer with the default compiler and no sanitizer runtime
# against these instrumented libraries: it cannot link, and it tests packaging, not memory.
ctest --test-dir "$build" --output-on-failure -j "$jobs" -LE hil -E '^install_find_package$' \
  --timeout 1200 "$@"
