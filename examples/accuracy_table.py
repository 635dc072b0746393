#!/usr/bin/env python3
"""The speed-accuracy table of a sweep over numerical knobs.

    python3 examples/accuracy_table.py SWEEP_DIR [REFERENCE_RUN] [--plot FILE.svg]

Reads SWEEP_DIR/sweep.csv (from `tessera sweep`) and each run's last frame
(with VTK's reader: `pip install vtk`). The reference is REFERENCE_RUN, or by
default the run that took the most steps. Prints one Markdown row per run:
its knobs, steps, wall time, speed-up over the reference, the relative error of
eq 13's plate force at the end of each `strain_*` phase, and the RMS distance
of the final particle positions from the reference's, by particle id (n/a
for a run with other particles, such as another resolution).
With --plot, also draws the largest plate-force error of each run against its
speed-up (log-log, the Pareto front joined), with matplotlib.
"""
import csv
import json
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import vtk
from vtk.util.numpy_support import vtk_to_numpy


def last_frame(run_dir):
    # part 0 holds the particles, part 1 the walls
    sets = [d for d in ET.parse(run_dir / "frames.pvd").getroot().iter("DataSet") if d.get("part", "0") == "0"]
    reader = vtk.vtkXMLPolyDataReader()
    reader.SetFileName(str(run_dir / sets[-1].get("file")))
    reader.Update()
    poly = reader.GetOutput()
    ids = vtk_to_numpy(poly.GetPointData().GetArray("id"))
    points = vtk_to_numpy(poly.GetPoints().GetData())
    return dict(zip(ids.tolist(), points))


def pareto_plot(
    path,
    points,
    xlabel="speed-up over the reference (wall time)",
    ylabel="largest plate-force error (%)",
    scale=100,
):
    """points: (label, speed-up, error) of every run but the reference; the
    error is drawn times `scale` (100: a fraction drawn in percent)."""
    import matplotlib

    matplotlib.use("svg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    ax.scatter([p[1] for p in points], [scale * p[2] for p in points], color="tab:blue")
    # the front: no other run is both faster and more accurate; its runs are labelled
    front = [p for p in points if not any(q[1] >= p[1] and q[2] < p[2] for q in points if q is not p)]
    front.sort(key=lambda p: p[1])
    ax.plot([f[1] for f in front], [scale * f[2] for f in front], color="tab:orange", label="Pareto front")
    for label, speed, error in front:
        ax.annotate(label, (speed, scale * error), fontsize=7, xytext=(4, -10), textcoords="offset points")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path)


def main():
    args = [a for a in sys.argv[1:]]
    plot = None
    if "--plot" in args:
        i = args.index("--plot")
        plot = args[i + 1]
        del args[i : i + 2]
    sweep = Path(args[0])
    rows = list(csv.DictReader(open(sweep / "sweep.csv")))
    done = [r for r in rows if r["status"] == "done"]
    reference = next((r for r in done if r["run"] == args[1]), None) if len(args) > 1 else None
    reference = reference or max(done, key=lambda r: int(r["steps"]))
    strains = sorted({k.split(".")[0] for k in rows[0] if k.startswith("strain_") and k.endswith("force_eq13_N")})
    knobs = [axis["label"] for axis in json.load(open(sweep / "plan.json"))["axes"]]
    ref_x = last_frame(sweep / "runs" / reference["run"])
    force = lambda r, s: float(r[f"{s}.wall.plate.force_eq13_N"])
    header = knobs + ["steps", "wall time (s)", "speed-up"] + [f"error at {s.split('_')[1]}%" for s in strains] + ["RMS position error (nm)"]
    print("| " + " | ".join(header) + " |")
    print("|" + "---|" * len(header))
    points = []
    for r in rows:
        if r["status"] != "done":
            print("| " + " | ".join([r[k] for k in knobs] + [r["status"]] + [""] * (len(header) - len(knobs) - 1)) + " |")
            continue
        x = last_frame(sweep / "runs" / r["run"])
        # runs of other particle sets (another resolution) share no particles
        same = x.keys() == ref_x.keys()
        rms = np.sqrt(np.mean([np.sum((x[i] - ref_x[i]) ** 2) for i in ref_x])) if same else None
        errors = [abs(force(r, s) / force(reference, s) - 1) for s in strains]
        speed = float(reference["wall_time_s"]) / float(r["wall_time_s"])
        mark = " (reference)" if r is reference else ""
        cells = [r[k] for k in knobs] + [r["steps"] + mark, f"{float(r['wall_time_s']):.1f}", f"{speed:.1f}x"]
        cells += [f"{100 * e:.2f}%" for e in errors] + [f"{rms * 1e9:.1f}" if same else "n/a (other particles)"]
        print("| " + " | ".join(cells) + " |")
        if r is not reference:
            label = ", ".join(r[k].strip("[]").split(",")[0] for k in knobs)
            points.append((label, speed, max(errors)))
    if plot:
        pareto_plot(plot, points)


if __name__ == "__main__":
    main()
