#!/usr/bin/env bash
# clang-tidy (rules in .clang-tidy) and cppcheck (rules below) over the project's own code:
# core/, drivers/, sim/, firmware/ (not tests/, bench/, fuzz/ or third-party headers). Fails on any
# finding. compile_commands.json comes from a CMake configure with clang (nothing is built).
# Usage: scripts/static-analysis.sh [tidy|cppcheck]   (default: both)
#   STATIC_BUILD_DIR  configure dir (default <repo>/build-static)
#   JOBS              parallel jobs (default nproc)
set -euo pipefail
top="$(cd "$(dirname "$0")/.." && pwd)"
build="${STATIC_BUILD_DIR:-$top/build-static}"
jobs="${JOBS:-$(nproc)}"
what="${1:-all}"
cmake -S "$top" -B "$build" -G Ninja -DCMAKE_EXPORT_COMPILE_COMMANDS=ON \
  -DCMAKE_C_COMPILER="${CC:-clang}" -DCMAKE_CXX_COMPILER="${CXX:-clang++}" \
  -DLEVELSCAN_BUILD_TESTS=OFF -DLEVELSCAN_BUILD_BENCH=OFF >/dev/null
own='/(core|drivers|sim|firmware)/.*\.cpp$'
mapfile -t files < <(python3 - "$build/compile_commands.json" "$top" <<'PY'
import json, re, sys
top = sys.argv[2].rstrip('/') + '/'
seen = set()
for e in json.load(open(sys.argv[1])):
    f = e['file']
    rel = f[len(top):] if f.startswith(top) else None
    if rel and re.match(r'(core|drivers|sim|firmware)/', rel) and f not in seen:
        seen.add(f)
        print(f)
PY
)
echo "static analysis: ${#files[@]} translation units"
rc=0

if [ "$what" = all ] || [ "$what" = tidy ]; then
  echo "== clang-tidy"
  tidy_log="$build/clang-tidy.log"
  # -quiet: only findings; the .clang-tidy at the top is picked up for every file.
  if run-clang-tidy -quiet -p "$build" -j "$jobs" "${files[@]}" >"$tidy_log" 2>&1; then
    echo "clang-tidy: clean"
  else
    grep -E '(warning|error):' "$tidy_log" | sort -u || true
    echo "clang-tidy: findings (full log: $tidy_log)" >&2
    rc=1
  fi
fi

if [ "$what" = all ] || [ "$what" = cppcheck ]; then
  echo "== cppcheck"
  # Suppressions, each with its reason:
  #  missingIncludeSystem: system and Eigen headers are not given to cppcheck (it would parse
  #    all of Eigen for every file, minutes per file, and report Eigen's own style).
  #  unusedFunction: needs the whole program; public API used only by tests/tools would be flagged.
  #  normalCheckLevelMaxBranches / checkersReport: informational messages of cppcheck itself.
  #  resourceLeak in sim/pointio/src/point_io.cpp: the fd is closed by a local RAII struct
  #    (FdCloser) whose destructor cppcheck 2.10 does not follow; every return path closes it.
  #  CastIntegerToAddressAtReturn in sim/tools/png_image.hpp: `rgb.data() + 3 * (...)` is pointer
  #    arithmetic; cppcheck 2.10 misreads the parenthesised size_t expression as an integer.
  incs=()
  for d in "$top"/{core,drivers/*,sim/*,firmware}/include; do [ -d "$d" ] && incs+=(-I "$d"); done
  cpp_log="$build/cppcheck.log"
  if cppcheck --std=c++17 --language=c++ --enable=warning,performance,portability \
      --error-exitcode=1 --inline-suppr -j "$jobs" --quiet \
      --suppress=missingIncludeSystem --suppress=unusedFunction \
      --suppress='resourceLeak:*/sim/pointio/src/point_io.cpp' \
      --suppress='CastIntegerToAddressAtReturn:*/sim/tools/png_image.hpp' \
      -D__linux__ -D__GNUC__ -D__x86_64__ --library=posix \
      "${incs[@]}" "${files[@]}" >"$cpp_log" 2>&1; then
    echo "cppcheck: clean"
  else
    cat "$cpp_log"
    echo "cppcheck: findings" >&2
    rc=1
  fi
fi
exit $rc
