#!/usr/bin/env bash
# Builds the libFuzzer targets (fuzz/, clang, ASan + UBSan) and runs each for a bounded time from
# its committed seed corpus. Fails when any target finds a crash, a sanitizer report, a broken
# invariant, a leak or a timeout; the input is left in $out/<target>/crash-* (and printed).
# Usage: scripts/fuzz.sh [target ...]          (default: every target)
#   FUZZ_SECONDS     seconds per target (default 20)
#   FUZZ_BUILD_DIR   build dir (default <repo>/build-fuzz)
#   FUZZ_OUT         where new corpus entries and crash inputs go (default $FUZZ_BUILD_DIR/out)
#   FUZZ_MERGE=1     afterwards, merge what was found back into fuzz/corpus/<target> (minimised;
#                    for growing the committed seeds, not for CI)
#   JOBS             build jobs (default nproc)
set -euo pipefail
top="$(cd "$(dirname "$0")/.." && pwd)"
build="${FUZZ_BUILD_DIR:-$top/build-fuzz}"
out="${FUZZ_OUT:-$build/out}"
seconds="${FUZZ_SECONDS:-20}"
jobs="${JOBS:-$(nproc)}"
all_targets=(pointio_pcd pointio_ply pointio_text candump_line protocol_decode scan_assembler
             can_kernel core_scan core_forward core_decompose)
targets=("$@")
[ ${#targets[@]} -eq 0 ] && targets=("${all_targets[@]}")

cmake -S "$top/fuzz" -B "$build" -G Ninja -DCMAKE_C_COMPILER="${CC:-clang}" \
  -DCMAKE_CXX_COMPILER="${CXX:-clang++}" >/dev/null
cmake --build "$build" -j "$jobs" --target "${targets[@]/#/fuzz_}"

export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1}"
failed=()
printf '%-16s %10s %10s %8s %s\n' target execs exec/s cov result
for t in "${targets[@]}"; do
  seeds="$top/fuzz/corpus/$t"
  work="$out/$t"
  rm -rf "$work/artifacts"
  mkdir -p "$work/corpus" "$work/artifacts"
  # Past crash inputs run first, as seeds: a fixed bug that comes back fails at once.
  dirs=("$work/corpus")
  [ -d "$seeds" ] && dirs+=("$seeds")
  [ -d "$top/fuzz/regressions/$t" ] && dirs+=("$top/fuzz/regressions/$t")
  log="$work/fuzz.log"
  # -timeout: one input running longer than 10 s is a finding too (a hang on bad input).
  # -rss_limit_mb: a parser that allocates what a lying header asks for is a finding.
  set +e
  "$build/fuzz_$t" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -max_len=8192 \
    -print_final_stats=1 -artifact_prefix="$work/artifacts/" \
    "${dirs[@]}" >"$log" 2>&1
  rc=$?
  set -e
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  speed=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)
  cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1 | cut -d' ' -f2 || true)
  if [ $rc -eq 0 ]; then
    result=ok
  else
    result="FAILED (rc $rc): $(ls "$work/artifacts" | head -1)"
    failed+=("$t")
  fi
  printf '%-16s %10s %10s %8s %s\n' "$t" "${execs:-?}" "${speed:-?}" "${cov:-?}" "$result"
  if [ $rc -ne 0 ]; then
    { grep -E 'ERROR|invariant broken|runtime error|SUMMARY|Test unit written' "$log" || true; } |
      sed -n '1,8s/^/    /p'
  fi
  if [ "${FUZZ_MERGE:-0}" = 1 ] && [ $rc -eq 0 ]; then
    mkdir -p "$seeds"
    "$build/fuzz_$t" -merge=1 -max_len=8192 "$seeds" "$work/corpus" >"$work/merge.log" 2>&1
  fi
done
if [ ${#failed[@]} -gt 0 ]; then
  echo "fuzz: findings in: ${failed[*]} (inputs under $out/<target>/artifacts; logs fuzz.log)" >&2
  exit 1
fi
echo "fuzz: ${#targets[@]} targets, ${seconds} s each, no findings"
