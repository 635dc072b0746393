#!/usr/bin/env python3
"""How far the push of the moving wall reaches into an epithelial layer.

    python3 examples/epithelium_fig10.py RUN_DIR [RUN_DIR ...]

Reads a run of one of the Fig 10 scenes (`examples/epithelium_fig10*.json`):
`cells.csv` (per frame and cell), `walls.csv` and `metrics.csv`. At each 5% of
strain it prints:

- `reached`: cells whose centroid has moved more than 1 um from where it was
  when the compression started; a layer compressed as a whole moves every cell
  but the last;
- the normal force on the moving wall (`left`) and on the still wall
  (`right`), and the tangential force the basement membrane takes (`bm`'s x
  component: eq 11's relative drag of the membrane particles against the
  BM, and any tangential contact force), which is what holds the layer back;
- `buckles`, `max_height_um`, `detached_cells` and `seepage` from `metrics.csv`;
- the largest aspect ratio of a cell.
"""
import csv
import sys
from pathlib import Path


def table(run):
    cells = list(csv.DictReader(open(run / "cells.csv")))
    walls = list(csv.DictReader(open(run / "walls.csv")))
    metrics = list(csv.DictReader(open(run / "metrics.csv")))
    left = [w for w in walls if w["wall"] == "left"]
    start = next(float(w["time_s"]) for w in left if float(w["travel_m"]) > 0)
    gap = float(next(w for w in walls if w["wall"] == "right")["point_x_m"]) - float(left[0]["point_x_m"])
    frames = sorted({float(c["time_s"]) for c in cells})
    before = max(t for t in frames if t <= start)
    origin = {c["cell"]: float(c["centroid_x_m"]) for c in cells if float(c["time_s"]) == before}

    def at(rows, t):
        return min(rows, key=lambda r: abs(float(r["time_s"]) - t))

    print(f"## {run}")
    print()
    print("| strain | time (s) | reached | left wall (N) | right wall (N) | BM, tangential (N) | buckles "
          "| max height (um) | detached | seepage | largest aspect ratio |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for percent in range(5, 45, 5):
        t_goal = start + percent / 100 * gap / 0.25e-6
        t = min(frames, key=lambda f: abs(f - t_goal))
        if abs(t - t_goal) > 10 or t < start:
            continue
        frame = [c for c in cells if float(c["time_s"]) == t]
        reached = sum(1 for c in frame if abs(float(c["centroid_x_m"]) - origin[c["cell"]]) > 1e-6)
        w = {name: at([r for r in walls if r["wall"] == name], t) for name in ("left", "right", "bm")}
        m = at(metrics, t)
        strain = float(w["left"]["travel_m"]) / gap
        aspect = max(float(c["aspect_ratio"]) for c in frame)
        print(f"| {strain:.1%} | {t:.0f} | {reached} of {len(frame)} | {float(w['left']['normal_force_N']):.2e} "
              f"| {float(w['right']['normal_force_N']):.2e} | {float(w['bm']['force_x_N']):.2e} | {m['buckles']} "
              f"| {float(m['max_height_um']):.1f} | {m['detached_cells']} | {m['seepage']} | {aspect:.2f} |")
    print()


def main():
    for run in sys.argv[1:]:
        table(Path(run))


if __name__ == "__main__":
    main()
