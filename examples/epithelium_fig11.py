#!/usr/bin/env python3
"""The shape of the buckle under each adhesion set of Fig 11.

    python3 examples/epithelium_fig11.py RUN_DIR [RUN_DIR ...] [--time T]

Each RUN_DIR is a `tessera run` of one of the Fig 11 scenes
(`examples/epithelium_fig11{a,b,c,d}.json`, or any epithelium scene). Prints
one Markdown row per run, at its last frame (or the frame nearest to
simulated time T s):

- the adhesions of its scene: k_BM^a and delta_BM (the M-BM pair), k_M^a and
  delta_M (the M-M pair between cells), as the scene gives them;
- `buckles`, the buckles' positions along the layer (um from the still wall,
  as `examples/epithelium_convergence.py` gives them), `max_height_um` and
  `detached_cells` from `metrics.csv`;
- the junctions of the cells side by side as the layer is built (cell ids k
  and k + 1): how many still touch, that is have a membrane particle of one
  within the M-M adhesion's reach (the two radii plus delta_M) of a
  membrane particle of the other, and the junction's length, the membrane
  each cell holds within that reach of the other (its particles there times
  their diameter, the mean of the two cells), averaged over the junctions
  and at its shortest. A longer junction carries more of the layer's bending
  across the cell-cell contact, which the paper names as what shapes the
  buckle;
- the cells' mean and largest aspect ratio, and the mean height over width;
- the left wall's normal force averaged over the last 5% of strain.

Reads the frames with VTK's reader (`pip install vtk`).
"""
import csv
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from epithelium_convergence import (  # noqa: E402
    buckle_positions,
    frame_near,
    mean_force,
    scene_kind_index,
    up_to,
    wall_forces,
)


def adhesions(scene):
    """(k_BM^a, delta_BM, k_M^a, delta_M) of the scene's two adhesion pairs."""
    pairs = {tuple(p["kinds"]): p for p in scene["interactions"]["pairs"]}
    bm, mm = pairs[("M", "BM")], pairs[("M", "M")]
    return bm["attraction_stiffness"], bm["influence_radius"], mm["attraction_stiffness"], mm["influence_radius"]


def junctions(scene, frame, reach_beyond_contact):
    """(held, of, lengths in m) for the cells built side by side (ids k and k + 1)."""
    membrane = scene_kind_index(scene, "M")
    is_m = frame["kind"] == membrane
    points, radius, cell = frame["points"][is_m], frame["radius"][is_m], frame["cell_id"][is_m]
    ids = sorted(set(cell.tolist()))
    lengths = []
    for a, b in zip(ids, ids[1:]):
        pa, pb = points[cell == a], points[cell == b]
        ra, rb = radius[cell == a], radius[cell == b]
        within = np.linalg.norm(pa[:, None, :] - pb[None, :, :], axis=2) - ra[:, None] - rb[None, :] <= reach_beyond_contact
        lengths.append((2 * ra[within.any(axis=1)]).sum() / 2 + (2 * rb[within.any(axis=0)]).sum() / 2)
    return sum(1 for length in lengths if length > 0), len(lengths), lengths


def describe(run, time):
    scene = json.loads((run / "scene.resolved.json").read_text())
    frame = frame_near(run, time)
    metrics = up_to(list(csv.DictReader(open(run / "metrics.csv"))), time)[-1]
    cells_rows = list(csv.DictReader(open(run / "cells.csv")))
    at = min({r["time_s"] for r in cells_rows}, key=lambda t: abs(float(t) - frame["time"]))
    cells = [r for r in cells_rows if r["time_s"] == at]
    k_bm, d_bm, k_m, d_m = adhesions(scene)
    held, of, lengths = junctions(scene, frame, d_m)
    walls = {w["name"]: w for w in scene["walls"]}
    gap = abs(walls["right"]["point"][0] - walls["left"]["point"][0])
    forces = wall_forces(run, gap, time)
    last = forces[-1, 0] if len(forces) else 0.0
    force = mean_force(forces, last - 0.025) if len(forces) else None
    aspect = [float(c["aspect_ratio"]) for c in cells]
    shape = [float(c["height_m"]) / float(c["width_m"]) for c in cells]
    positions = ", ".join(f"{p:.0f}" for p in buckle_positions(run, scene, frame)) or "none"
    return (
        f"| {scene['name']} | {k_bm:g} | {d_bm * 1e6:g} | {k_m:g} | {d_m * 1e6:g} | {frame['time']:.0f} "
        f"| {last:.1%} | {float(metrics['buckles']):.0f} | {positions} | {float(metrics['max_height_um']):.1f} "
        f"| {float(metrics['detached_cells']):.0f} | {held} of {of} | {np.mean(lengths) * 1e6:.1f} | {min(lengths) * 1e6:.1f} | {np.mean(aspect):.2f} | {max(aspect):.2f} "
        f"| {np.mean(shape):.2f} | " + (f"{force * 1e9:.2f}" if force is not None else "n/a") + " |"
    )


def main(argv):
    time = None
    if "--time" in argv:
        k = argv.index("--time")
        time = float(argv[k + 1])
        argv = argv[:k] + argv[k + 2:]
    print("| scene | k_BM^a (N/m) | delta_BM (um) | k_M^a (N/m) | delta_M (um) | time (s) | strain | buckles "
          "| buckle positions (um) | max_height_um | detached_cells | junctions held | junction length, mean (um) "
          "| junction length, shortest (um) | aspect ratio, mean "
          "| aspect ratio, max | height over width, mean | wall force, last 5% (nN) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for run in argv:
        print(describe(Path(run), time))


if __name__ == "__main__":
    main(sys.argv[1:])
