#!/usr/bin/env bash
# Configures one clang build tree with -DLEVELSCAN_FUZZ=ON: every target (libraries, tests, tools)
# built with ASan + UBSan + libFuzzer coverage (fuzz/FuzzFlags.cmake), plus the fuzz_* targets.
# scripts/sanitize.sh runs the tests of that tree and scripts/fuzz.sh its fuzz targets, so CI
# compiles the project once for both. Usage: scripts/configure-sanitized.sh BUILD_DIR
#   LEVELSCAN_ASAN_WERROR  ON/OFF for -Werror (default OFF: clang warns where gcc does not; the
#                          gcc build keeps -Werror and static-analysis.sh reports clang's warnings)
set -euo pipefail
top="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:?usage: configure-sanitized.sh BUILD_DIR}"
# Benchmarks and the qemu VM tests are not built: a benchmark under ASan measures the sanitizer,
# and the VM tests run their own (uninstrumented) guest binaries.
cmake -S "$top" -B "$build" -G Ninja \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_C_COMPILER="${CC:-clang}" -DCMAKE_CXX_COMPILER="${CXX:-clang++}" \
  -DLEVELSCAN_FUZZ=ON \
  -DLEVELSCAN_WERROR="${LEVELSCAN_ASAN_WERROR:-OFF}" \
  -DLEVELSCAN_BUILD_BENCH=OFF -DLEVELSCAN_HIL=OFF >/dev/null
