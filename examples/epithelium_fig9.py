#!/usr/bin/env python3
"""Fig 9's table from a run of its sweep: each cell's shape after spreading.

    python3 examples/epithelium_fig9.py SWEEP_DIR

Reads `sweep.csv` and each run's last frame of `cells.csv`
(`examples/epithelium_fig9.sweep.json`: k_M^a x k_BM^a). A cell's shape is
its height over its width (`height_m / width_m`): above 1 columnar, below 1
squamous. The table gives the middle cell of the row (its neighbours on both
sides, as in a layer) and the mean over the row, with the BM contact and the
seepage. It then checks the caption's two trends (validation case 15a): the
shape rises with k_M^a along every row of the grid and falls with k_BM^a
along every column.
"""
import csv
import json
import sys
from pathlib import Path


def last_frame(run):
    rows = list(csv.DictReader(open(run / "cells.csv")))
    last = max(float(r["time_s"]) for r in rows)
    return sorted((r for r in rows if float(r["time_s"]) == last), key=lambda r: int(r["cell"]))


def main():
    sweep = Path(sys.argv[1])
    grid = {}
    print("| k_M^a (N/m) | k_BM^a (N/m) | spread for (s) | middle cell height/width | row mean height/width "
          "| middle cell BM contact (um) | seepage |")
    print("|---|---|---|---|---|---|---|")
    for r in csv.DictReader(open(sweep / "sweep.csv")):
        k_m, k_bm = float(r["k_M_N_per_m"]), float(r["k_BM_N_per_m"])
        cells = last_frame(sweep / "runs" / r["run"])
        shape = [float(c["height_m"]) / float(c["width_m"]) for c in cells]
        middle = cells[len(cells) // 2]
        grow = json.load(open(sweep / "runs" / r["run"] / "scene.resolved.json"))["protocol"][0]["stop"]["time"]
        spread = float(middle["time_s"]) - grow
        seepage = sum(int(c["seepage"]) for c in cells)
        grid[(k_m, k_bm)] = shape[len(cells) // 2]
        print(f"| {k_m:g} | {k_bm:g} | {spread:.0f} | {shape[len(cells) // 2]:.3f} | {sum(shape) / len(shape):.3f} "
              f"| {float(middle['bm_contact_length_m']) * 1e6:.2f} | {seepage} |")
    ks_m = sorted({k for k, _ in grid})
    ks_bm = sorted({k for _, k in grid})
    rises = all(grid[(a, b)] < grid[(c, b)] for b in ks_bm for a, c in zip(ks_m, ks_m[1:]))
    falls = all(grid[(a, b)] > grid[(a, c)] for a in ks_m for b, c in zip(ks_bm, ks_bm[1:]))
    print()
    print(f"middle cell's height/width rises with k_M^a along every row: {rises}")
    print(f"middle cell's height/width falls with k_BM^a along every column: {falls}")


if __name__ == "__main__":
    main()
