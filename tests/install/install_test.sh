#!/usr/bin/env bash
# Installs the build tree into a scratch prefix and builds a consumer project against it with
# find_package(levelscan); the consumer must find levelscan::core, link and run.
set -euo pipefail
build="$1"; src="$2"
work="$(mktemp -d)"; trap 'rm -rf "$work"' EXIT
cmake --install "$build" --prefix "$work/prefix" >/dev/null
cmake -S "$src/consumer" -B "$work/consumer" -G Ninja -DCMAKE_PREFIX_PATH="$work/prefix" >/dev/null
cmake --build "$work/consumer" >/dev/null
"$work/consumer/consumer"
test -x "$work/prefix/bin/levelscan" || { echo "levelscan not installed"; exit 1; }
