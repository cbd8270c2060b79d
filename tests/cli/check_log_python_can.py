#!/usr/bin/env python3
"""python-can must read a log `levelscan record` wrote: every line a frame, in time order, with
the ids of a levelscan scan (ScanStart first, ScanEnd last, Points or PointsFd between).

  check_log_python_can.py LOG FRAMES.json [--base-id 0x300]

Writes the frames as python-can read them to FRAMES.json, for cli_decode_frames to decode with
the protocol codec. With cantools installed it also decodes ScanStart/ScanEnd with the DBC.
Exit 77 (skipped) when python-can is not installed.
"""
import json
import os
import sys

try:
    import can
except ImportError:
    print("python-can is not installed (pip install python-can): skipped")
    sys.exit(77)


def main():
    log, out = sys.argv[1], sys.argv[2]
    base = int(sys.argv[sys.argv.index("--base-id") + 1], 0) if "--base-id" in sys.argv else 0x300
    msgs = list(can.CanutilsLogReader(log))
    with open(log) as f:
        lines = sum(1 for line in f if line.strip())
    failures = []
    if len(msgs) != lines:
        failures.append(f"python-can read {len(msgs)} frames from {lines} lines")
    if len(msgs) < 2:
        failures.append("fewer than two frames")
    else:
        if msgs[0].arbitration_id != base or msgs[0].is_fd or msgs[0].dlc != 8:
            failures.append(f"first frame is not a classic ScanStart: {msgs[0]}")
        if msgs[-1].arbitration_id != base + 1 or msgs[-1].dlc != 8:
            failures.append(f"last frame is not ScanEnd: {msgs[-1]}")
        for n, m in enumerate(msgs[1:-1], start=2):
            if m.arbitration_id not in (base + 2, base + 3) or m.is_error_frame or m.is_remote_frame:
                failures.append(f"frame {n}: not a Points/PointsFd frame: {m}")
                break
            if m.is_fd != (m.arbitration_id == base + 3):
                failures.append(f"frame {n}: FD flag {m.is_fd} does not fit id 0x{m.arbitration_id:X}")
                break
    for n in range(1, len(msgs)):
        if msgs[n].timestamp < msgs[n - 1].timestamp:
            failures.append(f"frame {n + 1}: timestamp goes back")
            break
    try:
        import cantools
        dbc = os.environ.get("LEVELSCAN_DBC")
        if dbc and len(msgs) >= 2 and base == 0x300:
            db = cantools.database.load_file(dbc)
            start = db.decode_message(msgs[0].arbitration_id, bytes(msgs[0].data))
            end = db.decode_message(msgs[-1].arbitration_id, bytes(msgs[-1].data))
            frames = len(msgs) - 2
            count = start["point_count"]
            if end["point_count"] != count:
                failures.append(f"DBC: ScanStart announces {count}, ScanEnd {end['point_count']}")
            want = (count + 9) // 10 if msgs[1].is_fd else count
            if want != frames:
                failures.append(f"DBC: {count} points announced, {frames} point frames")
            print(f"cantools: ScanStart point_count {count}, ScanEnd crc 0x{end['points_crc32']:08X}")
    except ImportError:
        print("cantools not installed: DBC decode skipped")
    with open(out, "w") as f:
        json.dump([{"t": m.timestamp, "id": m.arbitration_id, "ext": m.is_extended_id,
                    "fd": m.is_fd, "brs": m.bitrate_switch, "data": bytes(m.data).hex()}
                   for m in msgs], f)
    for line in failures:
        print(line)
    print(f"check_log_python_can: {log}: {len(msgs)} frames, {len(failures)} problems")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
