"""Read a `cushion run` output folder's ParaView frames with VTK's own XML reader.

Usage: python vtk_check.py OUT_DIR. Fails (exit 1) unless every frame listed in frames.pvd
reads without error and holds every particle of summary.json with the four point arrays.
"""
import json
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import vtk

out = Path(sys.argv[1])
summary = json.loads((out / "summary.json").read_text())
count = summary["particles_total"]
datasets = ET.parse(out / "frames.pvd").getroot().find("Collection").findall("DataSet")
assert datasets, "frames.pvd lists no frame"
for d in datasets:
    reader = vtk.vtkXMLPolyDataReader()
    reader.SetFileName(str(out / d.get("file")))
    reader.Update()
    assert reader.GetErrorCode() == 0, f"{d.get('file')}: VTK error {reader.GetErrorCode()}"
    data = reader.GetOutput()
    assert data.GetNumberOfPoints() == count, (d.get("file"), data.GetNumberOfPoints(), count)
    assert data.GetNumberOfVerts() == count
    names = {data.GetPointData().GetArrayName(i) for i in range(data.GetPointData().GetNumberOfArrays())}
    assert {"pressure", "velocity", "phase", "free_surface"} <= names, names
    t = data.GetFieldData().GetArray("TimeValue").GetValue(0)
    assert abs(t - float(d.get("timestep"))) < 1e-9, (t, d.get("timestep"))
print(f"VTK {vtk.vtkVersion.GetVTKVersion()} read {len(datasets)} frames of {count} particles")
