#!/usr/bin/env bash
# Builds the whole project with clang under AddressSanitizer + UndefinedBehaviorSanitizer (every
# finding fatal; scripts/configure-sanitized.sh) in its own build dir and runs the CTest suite,
# except the qemu VM tests (label hil) and the benchmarks (label bench, not built: a benchmark
# under ASan measures the sanitizer). The same tree holds the fuzz targets (scripts/fuzz.sh).
# Usage: scripts/sanitize.sh [extra ctest args]
#   LEVELSCAN_ASAN_BUILD_DIR  build dir (default: <repo>/build-asan)
#   LEVELSCAN_ASAN_WERROR     ON/OFF for -Werror (default OFF, see configure-sanitized.sh)
#   JOBS                      parallel build/test jobs (default: nproc)
set -euo pipefail
top="$(cd "$(dirname "$0")/.." && pwd)"
build="${LEVELSCAN_ASAN_BUILD_DIR:-$top/build-asan}"
jobs="${JOBS:-$(nproc)}"

"$top/scripts/configure-sanitized.sh" "$build"
cmake --build "$build" -j "$jobs"

# halt_on_error and abort make a finding fail the test; detect_leaks also catches lost buffers.
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:halt_on_error=1:abort_on_error=1:strict_string_checks=1:detect_stack_use_after_return=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1}"
# Sanitized code runs 2-5x slower: a longer per-test timeout than the plain suite's.
# install_find_package builds a consumer with the default compiler and no sanitizer runtime
# against these instrumented libraries: it cannot link, and it tests packaging, not memory.
ctest --test-dir "$build" --output-on-failure -j "$jobs" -LE 'hil|bench' \
  -E '^install_find_package$' --timeout 1200 "$@"
