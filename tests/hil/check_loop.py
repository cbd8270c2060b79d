#!/usr/bin/env python3
"""Checks the loop stage's result frames against an offline reference, decoded with the DBC.

    check_loop.py --dbc drivers/protocol/levelscan.dbc --got fw.log [--expected expected.log]
                  [--offline-json scan.json]

GOT is the candump log levelscan-fw emitted (or candump recorded) in the guest; EXPECTED is what the
same firmware emitted on the host for the same recorded scan (levelscan-fw --replay ... --emit).
Result frames (every message the DBC says the Levelscan node sends, except Heartbeat) are decoded
with cantools and compared signal by signal, scan by scan; time-dependent signals
(Summary.processing_time) are left out. OFFLINE_JSON is `levelscan scan --json` of the point file
the scan was recorded from: the guest's last scan must report the same wall and door (kind exact;
area within 1 % + 0.002 m2 and level within 5 mm, since the bus carries millimetre-quantised
points). Prints the decoded wall and door of every scan.
Exit 0 when they agree, 1 when not, 2 on bad input.
"""

import argparse
import re
import sys

LINE = re.compile(r"^\((\d+\.\d+)\)\s+(\S+)\s+([0-9A-Fa-f]{3}|[0-9A-Fa-f]{8})#(#[0-9A-Fa-f])?([0-9A-Fa-f]*)\s*$")
IGNORED_SIGNALS = {("Summary", "processing_time")}
IGNORED_MESSAGES = {"Heartbeat"}


def read_log(path):
    """Candump log lines -> [(can_id, bytes)]; classic, FD and extended ids."""
    frames = []
    with open(path, encoding="ascii", errors="replace") as f:
        for n, line in enumerate(f, 1):
            if not line.strip():
                continue
            m = LINE.match(line)
            if not m:
                raise ValueError(f"{path}:{n}: not a candump log line: {line.strip()!r}")
            data = m.group(5)
            if len(data) % 2:
                raise ValueError(f"{path}:{n}: odd number of hex digits")
            frames.append((int(m.group(3), 16), bytes.fromhex(data)))
    return frames


def decode_results(db, frames, base_offset):
    """[(name, {signal: value})] of the Levelscan node's result frames, in bus order."""
    out = []
    for can_id, data in frames:
        try:
            msg = db.get_message_by_frame_id(can_id - base_offset)
        except KeyError:
            continue
        if "Levelscan" not in msg.senders or msg.name in IGNORED_MESSAGES:
            continue
        sig = msg.decode(data, decode_choices=False, scaling=True)
        sig = {k: v for k, v in sig.items() if (msg.name, k) not in IGNORED_SIGNALS}
        out.append((msg.name, sig))
    return out


def split_scans(results):
    """Results grouped per scan: a Summary starts each group."""
    scans = []
    for name, sig in results:
        if name == "Summary" or not scans:
            scans.append([])
        scans[-1].append((name, sig))
    return scans


def describe(scan):
    summary = next((s for n, s in scan if n == "Summary"), {})
    wall = next((s for n, s in scan if n == "WallResult"), None)
    door = next((s for n, s in scan if n == "DoorResult" and s.get("door_page") == 0), None)
    text = f"scan {summary.get('scan_seq', '?')} status {summary.get('scan_status', '?')}"
    text += f", {summary.get('plane_count', '?')} planes"
    if wall and wall.get("wall_found"):
        text += f"; wall {wall['wall_area']:.3f} m2 at {wall['wall_level']:.3f} m"
    else:
        text += "; no wall"
    if door:
        text += f"; door kind {door['door_kind']} {door['door_area']:.3f} m2"
    else:
        text += "; no door"
    return text


DOOR_KINDS = {0: None, 1: "leaf", 2: "opening"}


def compare_offline(scan, offline):
    """Messages where the guest's wall/door differ from `levelscan scan --json`; [] if they agree."""
    bad = []
    wall = next((s for n, s in scan if n == "WallResult"), None)
    door = next((s for n, s in scan if n == "DoorResult" and s.get("door_page") == 0), None)

    def close(what, got, want, rel, abs_tol):
        if abs(got - want) > rel * abs(want) + abs_tol:
            bad.append(f"{what}: guest {got:.4f}, offline {want:.4f}")

    ow, od = offline.get("wall"), offline.get("door")
    if ow is None:
        if wall is not None and wall.get("wall_found"):
            bad.append("wall: found in the guest, not offline")
    elif wall is None or not wall.get("wall_found"):
        bad.append("wall: found offline, not in the guest")
    else:
        close("wall area m2", wall["wall_area"], ow["area_m2"], 0.01, 0.002)
        close("wall level m", wall["wall_level"], ow["level_m"], 0.0, 0.005)
    guest_kind = DOOR_KINDS.get(door["door_kind"]) if door else None
    offline_kind = od.get("kind") if od else None
    if guest_kind != offline_kind:
        bad.append(f"door kind: guest {guest_kind}, offline {offline_kind}")
    elif od is not None:
        close("door area m2", door["door_area"], od["area_m2"], 0.01, 0.002)
        close("door level m", door["door_level"], od["level_m"], 0.0, 0.005)
    return bad


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dbc", required=True)
    ap.add_argument("--got", required=True, help="candump log from the guest")
    ap.add_argument("--expected", help="candump log of the offline replay")
    ap.add_argument("--offline-json", help="levelscan scan --json of the recorded point file")
    ap.add_argument("--base-offset", type=lambda s: int(s, 0), default=0,
                    help="id offset of the node (base_id + 0x20 * node_id - 0x300)")
    args = ap.parse_args()
    try:
        import cantools  # noqa: PLC0415 (optional dependency, reported below)
    except ImportError:
        print("check_loop: python3 module cantools missing (pip install cantools)", file=sys.stderr)
        return 2
    try:
        db = cantools.database.load_file(args.dbc)
        got = split_scans(decode_results(db, read_log(args.got), args.base_offset))
        exp = None
        offline = None
        if args.offline_json:
            import json  # noqa: PLC0415
            with open(args.offline_json, encoding="utf-8") as f:
                offline = json.load(f)
        if args.expected:
            exp = split_scans(decode_results(db, read_log(args.expected), args.base_offset))
    except (OSError, ValueError, cantools.database.errors.Error) as e:  # JSONDecodeError is one
        print(f"check_loop: {e}", file=sys.stderr)
        return 2

    if not got:
        print("check_loop: no result frames in the guest's log")
        return 1
    for scan in got:
        print("guest:   " + describe(scan))
    ok = True
    if offline is not None:
        w, d = offline.get("wall"), offline.get("door")
        print("levelscan scan: " + (f"wall {w['area_m2']:.3f} m2 at {w['level_m']:.3f} m" if w else "no wall")
              + (f"; door {d['kind']} {d['area_m2']:.3f} m2" if d else "; no door"))
        for msg in compare_offline(got[-1], offline):
            print("check_loop: against levelscan scan: " + msg)
            ok = False
    if exp is None:
        print("check_loop: " + ("agrees with levelscan scan" if ok else "MISMATCH"))
        return 0 if ok else 1
    for scan in exp:
        print("offline: " + describe(scan))
    if len(got) != len(exp):
        ok = False
        print(f"check_loop: {len(got)} scans answered in the guest, {len(exp)} offline")
    for i, (g, e) in enumerate(zip(got, exp)):
        if len(g) != len(e):
            print(f"check_loop: scan {i}: {len(g)} result frames in the guest, {len(e)} offline")
            ok = False
        for j, ((gn, gs), (en, es)) in enumerate(zip(g, e)):
            if gn != en or gs != es:
                print(f"check_loop: scan {i} frame {j}: guest {gn} {gs} != offline {en} {es}")
                ok = False
    print("check_loop: " + ("guest, offline replay and levelscan scan agree" if ok else "MISMATCH"))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
