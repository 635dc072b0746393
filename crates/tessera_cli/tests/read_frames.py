"""Reads a Tessera run directory with VTK's own reader (not Tessera's code) and
prints, as JSON, what VTK finds in every frame listed by frames.pvd."""

import json
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import vtk
from vtk.util.numpy_support import vtk_to_numpy

run = Path(sys.argv[1])
frames = []
for ds in ET.parse(run / "frames.pvd").getroot().iter("DataSet"):
    reader = vtk.vtkXMLPolyDataReader()
    reader.SetFileName(str(run / ds.get("file")))
    reader.Update()
    if reader.GetErrorCode() != 0:
        sys.exit(f"VTK could not read {ds.get('file')}")
    poly = reader.GetOutput()
    data = poly.GetPointData()
    arrays = {data.GetArrayName(i): vtk_to_numpy(data.GetArray(i)) for i in range(data.GetNumberOfArrays())}
    points = vtk_to_numpy(poly.GetPoints().GetData()) if poly.GetNumberOfPoints() else []
    frames.append({
        "time": float(ds.get("timestep")),
        "points": int(poly.GetNumberOfPoints()),
        "verts": int(poly.GetNumberOfVerts()),
        "arrays": sorted(arrays),
        "id": [int(i) for i in arrays["id"]],
        "radius_sum": float(arrays["radius"].sum()),
        "x_sum": float(points[:, 0].sum()),
        "y_sum": float(points[:, 1].sum()),
        "speed_max": float((arrays["velocity"] ** 2).sum(axis=1).max() ** 0.5),
    })
print(json.dumps(frames))
