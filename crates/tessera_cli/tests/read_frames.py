"""Reads a Tessera run directory with VTK's own reader (not Tessera's code) and
prints, as JSON, what VTK finds in every frame listed by frames.pvd: the
particles (part 0) and, paired with them by time, the walls (part 1)."""

import json
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import vtk
from vtk.util.numpy_support import vtk_to_numpy


def read(file):
    reader = vtk.vtkXMLPolyDataReader()
    reader.SetFileName(str(run / file))
    reader.Update()
    if reader.GetErrorCode() != 0:
        sys.exit(f"VTK could not read {file}")
    return reader.GetOutput()


def fields(poly):
    data = poly.GetFieldData()
    out = {}
    for i in range(data.GetNumberOfArrays()):
        array = data.GetAbstractArray(i)
        out[array.GetName()] = [array.GetVariantValue(j).ToString() for j in range(array.GetNumberOfTuples())]
    return out


run = Path(sys.argv[1])
frames = []
for ds in ET.parse(run / "frames.pvd").getroot().iter("DataSet"):
    poly = read(ds.get("file"))
    if ds.get("part") == "1":
        cells = poly.GetCellData()
        frames[-1]["walls"] = {
            "file": ds.get("file"),
            "time": float(ds.get("timestep")),
            "fields": fields(poly),
            "lines": int(poly.GetNumberOfLines()),
            "polys": int(poly.GetNumberOfPolys()),
            "wall": [int(i) for i in vtk_to_numpy(cells.GetArray("wall"))],
            "normal": vtk_to_numpy(cells.GetArray("normal")).tolist(),
            "force": vtk_to_numpy(cells.GetArray("force")).tolist(),
            "points": vtk_to_numpy(poly.GetPoints().GetData()).tolist(),
        }
        continue
    data = poly.GetPointData()
    arrays = {data.GetArrayName(i): vtk_to_numpy(data.GetArray(i)) for i in range(data.GetNumberOfArrays())}
    points = vtk_to_numpy(poly.GetPoints().GetData()) if poly.GetNumberOfPoints() else []
    frames.append({
        "time": float(ds.get("timestep")),
        "fields": fields(poly),
        "points": int(poly.GetNumberOfPoints()),
        "verts": int(poly.GetNumberOfVerts()),
        "arrays": sorted(arrays),
        "id": [int(i) for i in arrays["id"]],
        "kind": [int(i) for i in arrays["kind"]],
        "radius_sum": float(arrays["radius"].sum()),
        "x_sum": float(points[:, 0].sum()),
        "y_sum": float(points[:, 1].sum()),
        "y_min": float(points[:, 1].min()),
        "y_max": float(points[:, 1].max()),
        "speed_max": float((arrays["velocity"] ** 2).sum(axis=1).max() ** 0.5),
    })
print(json.dumps(frames))
