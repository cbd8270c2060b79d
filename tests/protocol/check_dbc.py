#!/usr/bin/env python3
"""Prove a DBC and a candump log agree: decode every frame of LOG with cantools and compare every
signal with the intended physical values in EXPECT, within half the signal's resolution.

  check_dbc.py --dbc levelscan.dbc --log frames.log --expect frames.json [--full-coverage]

EXPECT is JSON: {"frames": [{"frame": N, "message": "WallResult", "signals": {"wall_area": 1.5,
...}}, ...]} where N is the frame's 0-based position in the log. For each expected frame the
message name, frame format (FD / extended), length and the exact set of decoded signals must match.
The log is read with python-can's CanutilsLogReader, so this also checks that python-can reads it.
Exit status 0 when everything agrees, 1 otherwise (each disagreement printed on its own line).
"""
import argparse
import json
import sys

import can
import cantools


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dbc", required=True, help="the DBC file")
    ap.add_argument("--log", required=True, help="candump -l log of the frames")
    ap.add_argument("--expect", required=True, help="JSON of the intended signal values")
    ap.add_argument("--allow-unexpected", action="store_true",
                    help="frames with no expectation are decoded but not compared")
    ap.add_argument("--full-coverage", action="store_true",
                    help="every signal of every DBC message (every mux page) must be compared")
    args = ap.parse_args()

    db = cantools.database.load_file(args.dbc, strict=True)
    frames = list(can.CanutilsLogReader(args.log))
    with open(args.expect) as f:
        expect = json.load(f)["frames"]

    failures = []
    compared = 0
    covered = set()
    by_index = {}
    for e in expect:
        n = e["frame"]
        if n in by_index:
            failures.append(f"expectation for frame {n} given twice")
        by_index[n] = e
        if not 0 <= n < len(frames):
            failures.append(f"expectation for frame {n}, but the log has {len(frames)} frames")

    for n, msg in enumerate(frames):
        where = f"frame {n} (log line {n + 1}, id 0x{msg.arbitration_id:X})"
        e = by_index.get(n)
        try:
            m = db.get_message_by_frame_id(msg.arbitration_id)
        except KeyError:
            failures.append(f"{where}: id not in the DBC")
            continue
        data = bytes(msg.data)
        if m.is_fd != msg.is_fd:
            failures.append(f"{where}: {m.name} is {'FD' if m.is_fd else 'classic'} in the DBC "
                            f"but the frame is {'FD' if msg.is_fd else 'classic'}")
        if m.is_extended_frame != msg.is_extended_id:
            failures.append(f"{where}: {m.name}: extended id flag disagrees with the DBC")
        if (not m.is_fd and len(data) != m.length) or len(data) > m.length:
            failures.append(f"{where}: {m.name}: {len(data)} bytes, DBC says {m.length}")
            continue
        try:
            decoded = m.decode(data, decode_choices=False, scaling=True,
                               allow_truncated=m.is_fd)
        except Exception as ex:  # noqa: BLE001 - any decode failure is a disagreement
            failures.append(f"{where}: {m.name}: cantools cannot decode it: {ex}")
            continue
        if e is None:
            if not args.allow_unexpected:
                failures.append(f"{where}: {m.name}: no expectation for this frame")
            continue
        if e["message"] != m.name:
            failures.append(f"{where}: DBC decodes it as {m.name}, expected {e['message']}")
            continue
        want = e["signals"]
        missing = sorted(set(want) - set(decoded))
        extra = sorted(set(decoded) - set(want))
        if missing:
            failures.append(f"{where}: {m.name}: expected signals not decoded: {missing}")
        if extra:
            failures.append(f"{where}: {m.name}: decoded signals not expected: {extra}")
        for name in sorted(set(want) & set(decoded)):
            sig = m.get_signal_by_name(name)
            value, target = float(decoded[name]), float(want[name])
            tol = abs(sig.scale) / 2 * 1.001 + 1e-9
            compared += 1
            covered.add((m.name, name))
            if abs(value - target) > tol:
                failures.append(f"{where}: {m.name}.{name} = {value!r}, expected {target!r} "
                                f"(resolution {sig.scale})")
            lo, hi = sig.minimum, sig.maximum
            if lo is not None and hi is not None and not lo - tol <= target <= hi + tol:
                failures.append(f"{where}: {m.name}.{name}: expected {target!r} lies outside the "
                                f"DBC range [{lo}, {hi}]")

    if args.full_coverage:
        for m in db.messages:
            for s in m.signals:
                if (m.name, s.name) not in covered:
                    failures.append(f"coverage: {m.name}.{s.name} was never compared")

    for line in failures:
        print(line)
    print(f"check_dbc: {len(frames)} frames, {compared} signals compared, "
          f"{len(failures)} disagreements")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
