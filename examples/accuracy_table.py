#!/usr/bin/env python3
"""The speed-accuracy table of a sweep over numerical knobs.

    python3 examples/accuracy_table.py SWEEP_DIR [REFERENCE_RUN]

Reads SWEEP_DIR/sweep.csv (from `tessera sweep`) and each run's last frame
(with VTK's reader: `pip install vtk`). The reference is REFERENCE_RUN, or by
default the run that took the most steps. Prints one Markdown row per run:
its knobs, steps, wall time, speed-up over the reference, the relative error of
eq 13's plate force at the end of each `strain_*` phase, and the RMS distance
of the final particle positions from the reference's, by particle id.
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
    sets = list(ET.parse(run_dir / "frames.pvd").getroot().iter("DataSet"))
    reader = vtk.vtkXMLPolyDataReader()
    reader.SetFileName(str(run_dir / sets[-1].get("file")))
    reader.Update()
    poly = reader.GetOutput()
    ids = vtk_to_numpy(poly.GetPointData().GetArray("id"))
    points = vtk_to_numpy(poly.GetPoints().GetData())
    return dict(zip(ids.tolist(), points))


def main():
    sweep = Path(sys.argv[1])
    rows = list(csv.DictReader(open(sweep / "sweep.csv")))
    done = [r for r in rows if r["status"] == "done"]
    reference = next((r for r in done if r["run"] == sys.argv[2]), None) if len(sys.argv) > 2 else None
    reference = reference or max(done, key=lambda r: int(r["steps"]))
    strains = sorted({k.split(".")[0] for k in rows[0] if k.startswith("strain_") and k.endswith("force_eq13_N")})
    knobs = [axis["label"] for axis in json.load(open(sweep / "plan.json"))["axes"]]
    ref_x = last_frame(sweep / "runs" / reference["run"])
    force = lambda r, s: float(r[f"{s}.wall.plate.force_eq13_N"])
    header = knobs + ["steps", "wall time (s)", "speed-up"] + [f"error at {s.split('_')[1]}%" for s in strains] + ["RMS position error (nm)"]
    print("| " + " | ".join(header) + " |")
    print("|" + "---|" * len(header))
    for r in rows:
        if r["status"] != "done":
            print("| " + " | ".join([r[k] for k in knobs] + [r["status"]] + [""] * (len(header) - len(knobs) - 1)) + " |")
            continue
        x = last_frame(sweep / "runs" / r["run"])
        rms = np.sqrt(np.mean([np.sum((x[i] - ref_x[i]) ** 2) for i in ref_x]))
        errors = [abs(force(r, s) / force(reference, s) - 1) for s in strains]
        speed = float(reference["wall_time_s"]) / float(r["wall_time_s"])
        mark = " (reference)" if r is reference else ""
        cells = [r[k] for k in knobs] + [r["steps"] + mark, f"{float(r['wall_time_s']):.1f}", f"{speed:.1f}x"]
        cells += [f"{100 * e:.2f}%" for e in errors] + [f"{rms * 1e9:.1f}"]
        print("| " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
