"""Reads a run's ParaView series (fields.pvd, parcels.pvd and their files) with VTK's own XML
readers (Debian's python3-vtk9 and python3-numpy): every file opens, has the TimeValue of its
.pvd entry and one tuple per cell or point in every array. Run by tests/vtk_series.rs where the
module is installed: `python3 tests/vtk_read.py OUT_DIR`."""
import sys, re
from vtkmodules.vtkIOXML import vtkXMLImageDataReader, vtkXMLPolyDataReader
from vtkmodules.util.numpy_support import vtk_to_numpy
out = sys.argv[1]
for pvd in ["fields.pvd", "parcels.pvd"]:
    for t, f in re.findall(r'timestep="([^"]+)".*file="([^"]+)"', open(f"{out}/{pvd}").read()):
        R = vtkXMLImageDataReader if f.endswith(".vti") else vtkXMLPolyDataReader
        r = R(); r.SetFileName(f"{out}/{f}"); r.Update()
        d = r.GetOutput()
        tv = vtk_to_numpy(d.GetFieldData().GetArray("TimeValue"))[0]
        assert abs(tv - float(t)) == 0, (tv, t)
        data = d.GetCellData() if f.endswith(".vti") else d.GetPointData()
        names = [data.GetArrayName(k) for k in range(data.GetNumberOfArrays())]
        n = d.GetNumberOfCells() if f.endswith(".vti") else d.GetNumberOfPoints()
        extra = f"dims {d.GetDimensions()} spacing {d.GetSpacing()}" if f.endswith(".vti") else f"verts {d.GetNumberOfVerts()}"
        print(f, "t", t, "n", n, extra, names)
        for k in range(data.GetNumberOfArrays()):
            assert data.GetArray(k).GetNumberOfTuples() == n
        if f.endswith(".vti"):
            eps = vtk_to_numpy(data.GetArray("solids_fraction"))
            print("   solids_fraction min/max/mean", eps.min(), eps.max(), eps.mean())
        else:
            pts = vtk_to_numpy(d.GetPoints().GetData())
            print("   y min/max", pts[:,1].min(), pts[:,1].max())
