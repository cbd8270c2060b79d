#!/usr/bin/env bash
# clang-tidy (rules in .clang-tidy) and cppcheck (rules below) over the project's own code:
# core/, drivers/, sim/, firmware/ (not tests/, bench/, fuzz/ or third-party headers). Fails on any
# finding that scripts/static-analysis.baseline does not list; each entry there says why it is
# accepted, or names the patch that fixes it and waits for the file's owner
# (scripts/static-analysis-filter.py). clang's own warnings (-Wdouble-promotion, -Wsign-conversion
# ..., the build's warning set with -Werror) come out of clang-tidy as clang-diagnostic-* errors.
# compile_commands.json comes from a CMake configure with clang (nothing is built).
# Usage: scripts/static-analysis.sh [tidy|cppcheck]   (default: both)
#   STATIC_BUILD_DIR  configure dir (default <repo>/build-static)
#   JOBS              parallel jobs (default nproc)
set -euo pipefail
top="$(cd "$(dirname "$0")/.." && pwd)"
build="${STATIC_BUILD_DIR:-$top/build-static}"
jobs="${JOBS:-$(nproc)}"
what="${1:-all}"
baseline="$top/scripts/static-analysis.baseline"
filter=(python3 "$top/scripts/static-analysis-filter.py")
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
  tidy_rc=0
  run-clang-tidy -quiet -p "$build" -j "$jobs" "${files[@]}" >"$tidy_log" 2>&1 || tidy_rc=$?
  "${filter[@]}" clang-tidy "$tidy_log" "$baseline" "$top" "$tidy_rc" || rc=1
  echo "clang-tidy: full log $tidy_log"
fi

if [ "$what" = all ] || [ "$what" = cppcheck ]; then
  echo "== cppcheck"
  # Suppressions, each with its reason:
  #  missingIncludeSystem: system and Eigen headers are not given to cppcheck (it would parse
  #    all of Eigen for every file, minutes per file, and report Eigen's own style).
  #  unusedFunction: needs the whole program; public API used only by tests/tools would be flagged.
  #  normalCheckLevelMaxBranches / checkersReport: informational messages of cppcheck itself.
  # Single false positives are not suppressed here but listed in the baseline, with the reason.
  incs=()
  for d in "$top"/{core,drivers/*,sim/*,firmware}/include; do [ -d "$d" ] && incs+=(-I "$d"); done
  cpp_log="$build/cppcheck.log"
  cpp_rc=0
  cppcheck --std=c++17 --language=c++ --enable=warning,performance,portability \
      --error-exitcode=1 --inline-suppr -j "$jobs" --quiet \
      --template='{file}:{line}:{column}: {severity}: {message} [{id}]' \
      --suppress=missingIncludeSystem --suppress=unusedFunction \
      -D__linux__ -D__GNUC__ -D__x86_64__ --library=posix \
      "${incs[@]}" "${files[@]}" >"$cpp_log" 2>&1 || cpp_rc=$?
  # cppcheck's severities are error, warning, style, performance, portability: one pattern.
  sed -E -i 's/: (style|performance|portability|information): /: warning: /' "$cpp_log"
  "${filter[@]}" cppcheck "$cpp_log" "$baseline" "$top" "$cpp_rc" || rc=1
  echo "cppcheck: full log $cpp_log"
fi
exit $rc
