#!/usr/bin/env python3
"""Plots the scaling figures of docs/performance.md from the benchmarks' summary CSVs.

    bench_scan    --summary_csv=scan.csv
    bench_forward --benchmark_repetitions=3 --summary_csv=forward.csv
    python3 bench/plot_scaling.py scan.csv forward.csv --out docs

Writes perf_points.png (median CPU time vs point count, log-log, with a linear reference) and
perf_qd.png (median CPU time of the 200k-point sweep vs the pixel size qD). Needs matplotlib
(pip install matplotlib).
"""
import argparse
import csv
import os
import re
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read_rows(paths):
    rows = []
    for path in paths:
        with open(path, newline="") as f:
            rows.extend(csv.DictReader(f))
    return rows


def series(rows, prefix):
    """(points, median_ms, worst_ms) of rows named '<prefix>/points:N', sorted by N."""
    out = []
    for r in rows:
        m = re.fullmatch(re.escape(prefix) + r"/points:(\d+)", r["name"])
        if m:
            out.append((int(r["points"]), float(r["median_ms"]), float(r["worst_ms"])))
    return sorted(out)


def plot_points(rows, out_dir):
    fig, ax = plt.subplots(figsize=(7, 4.5))
    styles = [("forward", "ForwardView::analyse (self-alignment on)", "o-"),
              ("forward_noalign", "ForwardView::analyse, self_align off", "s-"),
              ("sweep", "LevelScanner::scan, X sweep, qD 2 cm", "^-"),
              ("plain", "plain pass (sum x, y, z)", "x--")]
    plotted = False
    for prefix, label, style in styles:
        s = series(rows, prefix)
        if not s:
            continue
        pts = [p for p, _, _ in s]
        ax.plot(pts, [m for _, m, _ in s], style, label=label)
        ax.fill_between(pts, [m for _, m, _ in s], [w for _, _, w in s], alpha=0.15)
        plotted = True
        if prefix == "sweep":  # linear reference through the 200k point
            ref = [m for p, m, _ in s if p >= 190000]
            if ref:
                k = ref[0] / 200000.0
                ax.plot(pts, [k * p for p in pts], ":", color="grey", label="linear in points")
    if not plotted:
        print("no '<job>/points:N' rows", file=sys.stderr)
        return
    ax.axhline(2.0, color="red", lw=0.8, ls="--", label="goal 2 ms (200k points)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("points")
    ax.set_ylabel("median CPU time per run, ms (band: up to worst)")
    ax.set_title("levelscan: time vs point count (one core)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(out_dir, "perf_points.png"), dpi=110)


def plot_qd(rows, out_dir):
    s = []
    for r in rows:
        m = re.fullmatch(r"sweep/qD_mm:([0-9.]+)", r["name"])
        if m:
            s.append((float(m.group(1)), float(r["median_ms"]), float(r["worst_ms"])))
    if not s:
        print("no 'sweep/qD_mm:Q' rows", file=sys.stderr)
        return
    s.sort()
    fig, ax = plt.subplots(figsize=(7, 4.5))
    q = [a for a, _, _ in s]
    ax.plot(q, [m for _, m, _ in s], "o-", label="median")
    ax.plot(q, [w for _, _, w in s], "v:", label="worst")
    ax.axhline(2.0, color="red", lw=0.8, ls="--", label="goal 2 ms")
    ax.set_xscale("log")
    ax.set_xticks(q)
    ax.set_xticklabels([f"{a:g}" for a in q])
    ax.invert_xaxis()
    ax.set_xlabel("pixel size qD, mm (finer to the right)")
    ax.set_ylabel("CPU time per sweep, ms")
    ax.set_title("levelscan: 200k-point X sweep vs image resolution (one core)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(out_dir, "perf_qd.png"), dpi=110)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("csv", nargs="+", help="summary CSVs (--summary_csv) of the benchmarks")
    ap.add_argument("--out", default="docs", help="folder for the PNGs")
    a = ap.parse_args()
    rows = read_rows(a.csv)
    os.makedirs(a.out, exist_ok=True)
    plot_points(rows, a.out)
    plot_qd(rows, a.out)


if __name__ == "__main__":
    main()
