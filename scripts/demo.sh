#!/usr/bin/env bash
# The main job on the bundled recorded scan, sim backend, no hardware: builds, then replays a
# rangefinder's CAN traffic (candump log) through levelscan-fw, which assembles the scan, finds
# wall and door, and sends the results as CAN frames (written to build/demo-out.log); it prints
# the wall and door areas decoded from the frames it sent.
set -euo pipefail
top="$(cd "$(dirname "$0")/.." && pwd)"
"$top/scripts/install-deps.sh" >/dev/null
build="${LEVELSCAN_BUILD_DIR:-$top/build}"
cmake -S "$top" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$build" -j "$(nproc)" --target levelscan-fw levelscan >/dev/null
scan="${1:-$top/sim/data/office_door_flush.log}"
"$build/firmware/levelscan-fw" --replay "$scan" --emit "$build/demo-out.log"
