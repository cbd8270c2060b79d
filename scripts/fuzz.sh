#!/usr/bin/env bash
# Builds the libFuzzer targets (fuzz/, clang, ASan + UBSan) and runs each for a bounded time from
# its committed seed corpus and past crash inputs. Fails when any target finds a crash, a sanitizer
# report, a broken invariant, a leak or a timeout; the input is left in $out/<target>/artifacts/
# and its path printed. The build tree is the sanitizer suite's (scripts/configure-sanitized.sh,
# -DLEVELSCAN_FUZZ=ON): after scripts/sanitize.sh nothing is compiled again.
# Usage: scripts/fuzz.sh [target ...]          (default: every target)
#   FUZZ_SECONDS     seconds per target (default 20)
#   FUZZ_JOBS        targets fuzzed at once, one process each (default nproc)
#   FUZZ_BUILD_DIR   build dir (default <repo>/build-asan, shared with scripts/sanitize.sh)
#   FUZZ_OUT         where new corpus entries and crash inputs go (default $FUZZ_BUILD_DIR/fuzz-out)
#   FUZZ_SEED        libFuzzer's random seed (default 1: CI's runs start alike, though libFuzzer
#                    does not replay them exactly; 0 lets libFuzzer pick one, for exploring past
#                    what CI tries)
#   FUZZ_MERGE=1     afterwards, merge what was found back into fuzz/corpus/<target> (minimised;
#                    for growing the committed seeds, not for CI)
#   JOBS             build jobs (default nproc)
set -euo pipefail
top="$(cd "$(dirname "$0")/.." && pwd)"
build="${FUZZ_BUILD_DIR:-$top/build-asan}"
out="${FUZZ_OUT:-$build/fuzz-out}"
seconds="${FUZZ_SECONDS:-20}"
seed="${FUZZ_SEED:-1}"
jobs="${JOBS:-$(nproc)}"
fuzz_jobs="${FUZZ_JOBS:-$(nproc)}"
all_targets=(pointio_pcd pointio_ply pointio_text candump_line protocol_decode scan_assembler
             can_kernel core_scan core_forward core_decompose)
targets=("$@")
[ ${#targets[@]} -eq 0 ] && targets=("${all_targets[@]}")

"$top/scripts/configure-sanitized.sh" "$build"
cmake --build "$build" -j "$jobs" --target "${targets[@]/#/fuzz_}"

export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1}"
# One target: fuzz it, then write its table row (and, on a finding, what and where) to result.
fuzz_one() {
  local t="$1" seeds="$top/fuzz/corpus/$1" work="$out/$1"
  rm -rf "$work/artifacts" "$work/result" "$work/rc"
  mkdir -p "$work/corpus" "$work/artifacts"
  # Past crash inputs run first, as seeds: a fixed bug that comes back fails at once.
  local dirs=("$work/corpus")
  if [ -d "$seeds" ]; then dirs+=("$seeds"); fi
  if [ -d "$top/fuzz/regressions/$t" ]; then dirs+=("$top/fuzz/regressions/$t"); fi
  local log="$work/fuzz.log" rc=0
  # The top-level tree (-DLEVELSCAN_FUZZ=ON) builds them in fuzz/; the standalone fuzz/ project at its top.
  local exe="$build/fuzz/fuzz_$t"
  if [ ! -x "$exe" ]; then exe="$build/fuzz_$t"; fi
  # -timeout: one input running longer than 10 s is a finding too (a hang on bad input).
  # -rss_limit_mb: a parser that allocates what a lying header asks for is a finding.
  "$exe" -seed="$seed" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -max_len=8192 \
    -print_final_stats=1 -artifact_prefix="$work/artifacts/" \
    "${dirs[@]}" >"$log" 2>&1 || rc=$?
  local execs speed cov result
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  speed=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)
  cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1 | cut -d' ' -f2 || true)
  if [ $rc -eq 0 ]; then
    result=ok
  else
    result="FAILED (rc $rc)"
  fi
  {
    printf '%-16s %10s %10s %8s %s\n' "$t" "${execs:-?}" "${speed:-?}" "${cov:-?}" "$result"
    if [ $rc -ne 0 ]; then
      local a
      for a in "$work"/artifacts/*; do
        if [ -e "$a" ]; then echo "    input: $a"; fi
      done
      echo "    log:   $log"
      { grep -E 'ERROR|invariant broken|runtime error|SUMMARY|Test unit written' "$log" || true; } |
        sed -n '1,8s/^/    /p'
    fi
  } >"$work/result"
  echo "$rc" >"$work/rc"
  if [ "${FUZZ_MERGE:-0}" = 1 ] && [ $rc -eq 0 ]; then
    mkdir -p "$seeds"
    "$exe" -merge=1 -max_len=8192 "$seeds" "$work/corpus" >"$work/merge.log" 2>&1
  fi
  return $rc
}

# FUZZ_JOBS targets at a time (each libFuzzer process uses one core).
running=0
for t in "${targets[@]}"; do
  if [ "$running" -ge "$fuzz_jobs" ]; then
    wait -n || true
    running=$((running - 1))
  fi
  fuzz_one "$t" &
  running=$((running + 1))
done
wait || true

failed=()
printf '%-16s %10s %10s %8s %s\n' target execs exec/s cov result
for t in "${targets[@]}"; do
  if [ -f "$out/$t/result" ]; then
    cat "$out/$t/result"
    if [ "$(cat "$out/$t/rc" 2>/dev/null)" != 0 ]; then failed+=("$t"); fi
  else
    echo "$t: no result (the fuzz run did not finish)"
    failed+=("$t")
  fi
done
if [ ${#failed[@]} -gt 0 ]; then
  echo "fuzz: findings in: ${failed[*]} (inputs under $out/<target>/artifacts/, logs fuzz.log)." >&2
  echo "fuzz: each crash becomes a regression: its input in fuzz/regressions/<target>/ and a gtest" >&2
  echo "      in tests/robustness/ (docs/robustness.md)." >&2
  exit 1
fi
echo "fuzz: ${#targets[@]} targets, ${seconds} s each, ${fuzz_jobs} at a time, no findings"
