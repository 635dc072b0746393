#!/usr/bin/env python3
"""How far an epithelium compression moves with its numerical knobs.

    python3 examples/epithelium_convergence.py REFERENCE_RUN RUN [RUN ...] [--time T] [--plot FILE.svg] [--at STRAIN ...]

Each RUN is a `tessera run` directory of the same epithelium scene with
other masses or another time-step safety in its compression phases (the
growth and settling phases the same, so that every run compresses the same
grown layer). Prints one Markdown row per run, the reference first:

- its compression phases' mass scale and safety, its seed, steps and wall
  time, and the speed-up over the reference;
- the left wall's normal force, averaged over a strain window of 5% centred
  on each strain of --at (default 10, 20, 30 and 40%; the last window ends at
  the run's final strain), and its relative difference from the reference's;
- at the end: `buckles`, the buckles' positions along the layer (the centroid
  of the highest cell of each run of lifted cells, um from the still wall),
  `max_height_um`, `detached_cells`, `aspect_ratio_max` and seepage;
- the RMS distance of the final positions from the reference's, over the
  particles both runs hold, by particle id, read from the last frame with
  VTK's reader (`pip install vtk`); n/a for a run of another seed, which
  grows another layer.

With --plot, also draws each run's RMS position difference against its
speed-up in steps over the reference (log-log, the Pareto front joined;
runs of another seed left out), with matplotlib: steps, because the wall
times of runs that share a machine carry its load.

With --time T, every run is compared at the frame nearest to simulated
time T s (frames are written every 5 s in the bundled scenes), its metrics
at the last row up to T and its wall force up to T; the steps are those up
to T, and the wall time is the run's, scaled by that share of its steps.
"""
import csv
import json
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import vtk
from vtk.util.numpy_support import vtk_to_numpy

# as BUCKLE_THRESHOLD in crates/tessera_cells/src/layer.rs
BUCKLE_THRESHOLD_M = 1.0e-6
WINDOW = 0.05


def frame_near(run, time):
    """The frame nearest to `time` (the last frame when `time` is None)."""
    # part 0 holds the particles, part 1 the walls
    sets = [d for d in ET.parse(run / "frames.pvd").getroot().iter("DataSet") if d.get("part", "0") == "0"]
    chosen = sets[-1] if time is None else min(sets, key=lambda d: abs(float(d.get("timestep")) - time))
    reader = vtk.vtkXMLPolyDataReader()
    reader.SetFileName(str(run / chosen.get("file")))
    reader.Update()
    poly = reader.GetOutput()
    data = poly.GetPointData()
    arrays = {name: vtk_to_numpy(data.GetArray(name)) for name in ["id", "kind", "cell_id", "radius"]}
    arrays["points"] = vtk_to_numpy(poly.GetPoints().GetData())
    arrays["time"] = float(chosen.get("timestep"))
    return arrays


def up_to(rows, time):
    """The rows (dicts with `time_s`) up to `time` (all when None)."""
    return rows if time is None else [r for r in rows if float(r["time_s"]) <= time * (1 + 1e-9)]


def wall_forces(run, reference_length, time):
    """(strain, normal force) of the left wall, in time order, up to `time`."""
    rows = [r for r in up_to(list(csv.DictReader(open(run / "walls.csv"))), time) if r["wall"] == "left"]
    return np.array([(float(r["travel_m"]) / reference_length, float(r["normal_force_N"])) for r in rows])


def mean_force(forces, strain):
    """The mean over the window of width WINDOW centred on `strain`, cut at
    the last strain reached; None when the run did not reach `strain`."""
    if len(forces) == 0 or forces[-1, 0] < strain - 1e-3:
        return None
    lo, hi = strain - WINDOW / 2, min(strain + WINDOW / 2, forces[-1, 0])
    inside = forces[(forces[:, 0] >= lo) & (forces[:, 0] <= hi)]
    return inside[:, 1].mean() if len(inside) else None


def buckle_positions(run, scene, frame):
    """Positions along the layer (um from the still wall) of each buckle's highest cell."""
    walls = {w["name"]: w for w in scene["walls"]}
    bm_y = walls["bm"]["point"][1]
    still_x = walls["right"]["point"][0]
    membrane = scene_kind_index(scene, "M")
    rows = list(csv.DictReader(open(run / "cells.csv")))
    # the cells' rows written with the frame
    at = min({r["time_s"] for r in rows}, key=lambda t: abs(float(t) - frame["time"]))
    cells = {int(r["cell"]): r for r in rows if r["time_s"] == at}
    tops = {}
    for cell, kind, y, radius in zip(frame["cell_id"], frame["kind"], frame["points"][:, 1], frame["radius"]):
        if kind == membrane and cell in cells:
            tops[int(cell)] = max(tops.get(int(cell), -np.inf), y - bm_y + radius)
    attached = sorted(tops[c] for c, r in cells.items() if float(r["bm_contact_length_m"]) > 0 and c in tops)
    baseline = np.median(attached) if attached else np.median(list(tops.values()))
    order = sorted(tops, key=lambda c: float(cells[c]["centroid_x_m"]))
    positions, run_cells = [], []
    for c in order + [None]:
        if c is not None and tops[c] > baseline + BUCKLE_THRESHOLD_M:
            run_cells.append(c)
            continue
        if run_cells:
            top = max(run_cells, key=lambda k: tops[k])
            positions.append((still_x - float(cells[top]["centroid_x_m"])) * 1e6)
            run_cells = []
    return positions


def scene_kind_index(scene, name):
    """The index a frame's `kind` array gives kind `name`: the paper's kinds
    first, in their order, then the scene's own (`kinds.set`, in its order)."""
    paper = ["M", "C", "NM", "N", "P", "BM"]
    if name in paper:
        return paper.index(name)
    return len(paper) + [k for k in scene["kinds"]["set"] if k not in paper].index(name)


def describe(run, time):
    summary = json.loads((run / "summary.json").read_text())
    scene = json.loads((run / "scene.resolved.json").read_text())
    compression = [p for p in summary["phases"] if p["name"].startswith("strain")]
    # the strain of the scene's compression stops: of the walls' gap at the
    # start, or of the reference length a stop gives (a run stopped by time
    # has no such stop: the gap)
    stops = [p["stop"]["compression"] for p in scene["protocol"] if "compression" in p.get("stop", {})]
    walls = {w["name"]: w for w in scene["walls"]}
    gap = abs(walls["right"]["point"][0] - walls["left"]["point"][0])
    reference_length = (stops[0].get("reference_length") if stops else None) or gap
    frame = frame_near(run, time)
    metrics = up_to(list(csv.DictReader(open(run / "metrics.csv"))), time)[-1]
    steps = int(metrics["step"]) if time is not None else summary["steps"]
    return {
        "run": run,
        "steps": steps,
        "wall_time": summary["wall_time_s"] * steps / summary["steps"],
        "metrics": {k: float(v) for k, v in metrics.items() if k != "phase"},
        "mass_scale": compression[0]["mass_scale"] if compression else 1.0,
        # a summary from before phases recorded their safety: the scene's
        "safety": (compression[0] if compression else {}).get("safety", scene["numerics"]["time_step"]["safety"]),
        "forces": wall_forces(run, reference_length, time),
        "buckle_positions": buckle_positions(run, scene, frame),
        "positions": dict(zip(frame["id"].tolist(), frame["points"])),
        "seed": scene["seed"],
    }


def main(argv):
    strains = [0.1, 0.2, 0.3, 0.4]
    if "--at" in argv:
        k = argv.index("--at")
        strains = [float(s) / 100 for s in argv[k + 1 :]]
        argv = argv[:k]
    time = None
    if "--time" in argv:
        k = argv.index("--time")
        time = float(argv[k + 1])
        argv = argv[:k] + argv[k + 2 :]
    plot = None
    if "--plot" in argv:
        k = argv.index("--plot")
        if k + 1 >= len(argv):
            sys.exit("--plot needs a file name (FILE.svg)")
        plot = argv[k + 1]
        argv = argv[:k] + argv[k + 2 :]
    runs = [describe(Path(a), time) for a in argv[1:]]
    if len(runs) < 1:
        sys.exit(__doc__)
    ref = runs[0]
    ref_forces = [mean_force(ref["forces"], s) for s in strains]
    header = ["mass scale", "safety", "seed", "steps", "wall time (s)", "speed-up"]
    header += [f"wall force at {round(100 * s)}% (nN)" for s in strains]
    header += ["buckles", "buckle positions (um)", "max_height_um", "detached_cells", "aspect_ratio_max", "seepage"]
    header += ["RMS position difference (um)"]
    print("| " + " | ".join(header) + " |")
    print("|" + "---|" * len(header))
    points = []
    for r in runs:
        m = r["metrics"]
        row = [f"x{r['mass_scale']:g}", f"{r['safety']:g}" if r["safety"] else "-", str(r["seed"]), str(r["steps"])]
        row += [f"{r['wall_time']:.0f}", f"{ref['wall_time'] / r['wall_time']:.1f}x"]
        for strain, f_ref in zip(strains, ref_forces):
            f = mean_force(r["forces"], strain)
            if f is None:
                row.append("-")
            elif r is ref or not f_ref:
                row.append(f"{f * 1e9:.2f}")
            else:
                row.append(f"{f * 1e9:.2f} ({100 * (f / f_ref - 1):+.0f}%)")
        row += [f"{m['buckles']:g}", ", ".join(f"{p:.0f}" for p in r["buckle_positions"]) or "-"]
        row += [f"{m['max_height_um']:.1f}", f"{m['detached_cells']:g}", f"{m['aspect_ratio_max']:.2f}"]
        row += [f"{m['seepage']:g}"]
        common = [i for i in ref["positions"] if i in r["positions"]]
        rms = np.sqrt(np.mean([np.sum((ref["positions"][i] - r["positions"][i]) ** 2) for i in common]))
        if r is ref:
            row.append("(reference)")
        elif r["seed"] != ref["seed"]:
            # another seed grows another layer: the same id is another particle
            row.append(f"n/a (seed {r['seed']})")
        else:
            row.append(f"{rms * 1e6:.2f}")
            if plot:
                safety = f"safety {r['safety']:g}" if r["safety"] else "fixed step"
                points.append((f"x{r['mass_scale']:g}, {safety}", ref["steps"] / r["steps"], rms))
        print("| " + " | ".join(row) + " |")
    if plot:
        from accuracy_table import pareto_plot

        pareto_plot(plot, points, "speed-up over the reference (steps)", "RMS position difference (um)", 1e6)


if __name__ == "__main__":
    main(sys.argv)
