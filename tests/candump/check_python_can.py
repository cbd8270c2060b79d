#!/usr/bin/env python3
"""python-can's CanutilsLogReader must read a log levelscan wrote and get the same frames.

  check_python_can.py LOG JSON    (JSON: the frames as write_sample.cpp meant them)
"""
import json
import sys

import can

CAN_ERR_BUSERROR = 0x80


def main():
    log, expect = sys.argv[1], sys.argv[2]
    with open(expect) as f:
        want = json.load(f)
    got = list(can.CanutilsLogReader(log))
    failures = []
    if len(got) != len(want):
        failures.append(f"python-can read {len(got)} frames, {len(want)} were written")
    for n, (m, w) in enumerate(zip(got, want)):
        where = f"line {n + 1}"
        if abs(m.timestamp - w["t_us"] / 1e6) > 1e-6:
            failures.append(f"{where}: timestamp {m.timestamp!r}, wrote {w['t_us']} us")
        data = bytes.fromhex(w["data"])
        if w["error"]:
            # python-can marks only bus errors as error frames; others come back as the raw id.
            if w["id"] & CAN_ERR_BUSERROR:
                ok = m.is_error_frame
            else:
                ok = (not m.is_error_frame and m.arbitration_id == w["id"] and m.is_extended_id
                      and bytes(m.data) == data)
            if not ok:
                failures.append(f"{where}: error frame 0x{w['id']:X} read back as {m}")
            continue
        checks = [
            ("channel", m.channel, w["interface"]),
            ("arbitration_id", m.arbitration_id, w["id"]),
            ("is_extended_id", m.is_extended_id, w["extended"]),
            ("is_remote_frame", m.is_remote_frame, w["remote"]),
            ("is_fd", m.is_fd, w["fd"]),
            ("dlc/len", m.dlc, w["len"]),
        ]
        if w["fd"]:
            checks += [("bitrate_switch", m.bitrate_switch, w["brs"]),
                       ("error_state_indicator", m.error_state_indicator, w["esi"])]
        if not w["remote"]:
            checks.append(("data", bytes(m.data), data))
        if w["direction"] != 0:
            checks.append(("is_rx", m.is_rx, w["direction"] == 1))
        for name, a, b in checks:
            if a != b:
                failures.append(f"{where}: {name} read {a!r}, wrote {b!r}")
    for line in failures:
        print(line)
    print(f"check_python_can: {len(got)} frames read, {len(failures)} disagreements")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
