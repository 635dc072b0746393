#!/usr/bin/env python3
"""Spread against round under the plate, at equal strain of each cell.

    python3 examples/spread_vs_round.py SWEEP_DIR

Reads the two runs of `examples/spread_vs_round.sweep.json` or
`examples/spread_vs_round_flat.sweep.json` (the k_BM > 0 run:
spread; k_BM = 0: round). The plate starts clear of both cells, so the strain
each phase names (the plate's travel over the plate-BM gap at t = 0) is not the
cell's. This script takes each cell's own height when its compression starts
(`max_height_um` at the end of the `spread` phase in `summary.json`), turns the
plate's travel in `force_displacement.csv` into the cell's strain,
(h0 - gap) / h0, and prints eq 13's plate force of both cells at 5 to 30% of
their own height, with their ratio (validation case 13 asks for spread > round).
"""
import csv
import json
import sys
from pathlib import Path

import numpy as np


def curve(run):
    summary = json.loads((run / "summary.json").read_text())
    phases = {p["name"]: p for p in summary["phases"]}
    h0 = phases["spread"]["metrics"]["max_height_um"] * 1e-6
    scene = json.loads((run / "scene.resolved.json").read_text())
    walls = {w["name"]: w for w in scene["walls"]}
    gap0 = walls["plate"]["point"][1] - walls["bm"]["point"][1]
    rows = [r for r in csv.DictReader(open(run / "force_displacement.csv")) if r["wall"] == "plate"]
    travel = np.array([float(r["displacement_m"]) for r in rows])
    force = np.array([float(r["force_eq13_N"]) for r in rows])
    strain = (h0 - (gap0 - travel)) / h0
    return h0, strain, force


def main():
    sweep = Path(sys.argv[1])
    rows = list(csv.DictReader(open(sweep / "sweep.csv")))
    runs = {float(r["k_BM_N_per_m"]): sweep / "runs" / r["run"] for r in rows}
    spread, round_ = curve(runs[max(runs)]), curve(runs[0.0])
    print(f"cell height as the compression starts: spread {spread[0] * 1e6:.2f} um, round {round_[0] * 1e6:.2f} um")
    print("| strain of the cell | spread: eq 13 (N) | round: eq 13 (N) | spread / round |")
    print("|---|---|---|---|")
    for e in [0.05, 0.10, 0.15, 0.20, 0.25, 0.30]:
        if e > min(spread[1].max(), round_[1].max()):
            break
        fs, fr = np.interp(e, spread[1], spread[2]), np.interp(e, round_[1], round_[2])
        ratio = f"{fs / fr:.2f}" if fr > 0 else "n/a"
        print(f"| {100 * e:.0f}% | {fs:.3g} | {fr:.3g} | {ratio} |")


if __name__ == "__main__":
    main()
