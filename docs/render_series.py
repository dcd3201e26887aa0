"""Render one output of a run's ParaView series with VTK, the library ParaView reads and draws
with: the solids fraction of vtk/fields_N.vti beside the parcels of vtk/parcels_N.vtp.

Needs Debian's python3-vtk9 and, without a display, xvfb:
    xvfb-run -a python3 docs/render_series.py OUT_DIR 000015 picture.png
"""
import sys
from vtkmodules.vtkIOXML import vtkXMLImageDataReader, vtkXMLPolyDataReader
from vtkmodules.vtkRenderingCore import (vtkRenderer, vtkRenderWindow, vtkDataSetMapper,
    vtkActor, vtkWindowToImageFilter, vtkPolyDataMapper, vtkTextActor)
from vtkmodules.vtkRenderingAnnotation import vtkScalarBarActor
from vtkmodules.vtkIOImage import vtkPNGWriter
from vtkmodules.vtkCommonCore import vtkLookupTable
import vtkmodules.vtkRenderingOpenGL2, vtkmodules.vtkRenderingFreeType  # noqa: F401 (backends)

out, n, png = sys.argv[1], sys.argv[2], sys.argv[3]
fields = vtkXMLImageDataReader(); fields.SetFileName(f"{out}/vtk/fields_{n}.vti"); fields.Update()
parcels = vtkXMLPolyDataReader(); parcels.SetFileName(f"{out}/vtk/parcels_{n}.vtp"); parcels.Update()
img = fields.GetOutput()
img.GetCellData().SetActiveScalars("solids_fraction")
lut = vtkLookupTable(); lut.SetHueRange(0.667, 0.0); lut.SetTableRange(0, 0.6); lut.Build()
cells = vtkDataSetMapper(); cells.SetInputData(img); cells.SetScalarModeToUseCellData()
cells.SetScalarRange(0, 0.6); cells.SetLookupTable(lut)
field_actor = vtkActor(); field_actor.SetMapper(cells)
points = vtkPolyDataMapper(); points.SetInputData(parcels.GetOutput()); points.ScalarVisibilityOff()
parcel_actor = vtkActor(); parcel_actor.SetMapper(points)
parcel_actor.GetProperty().SetPointSize(1.5); parcel_actor.GetProperty().SetColor(0.1, 0.1, 0.1)
time = img.GetFieldData().GetArray("TimeValue").GetValue(0)
window = vtkRenderWindow(); window.SetOffScreenRendering(1); window.SetSize(1000, 700)
x0, x1, y0, y1, _, _ = img.GetBounds()
for k, (actor, title) in enumerate([(field_actor, "solids fraction (fields.pvd)"),
                                    (parcel_actor, "parcels (parcels.pvd)")]):
    r = vtkRenderer(); r.SetViewport(k * 0.5, 0, (k + 1) * 0.5, 1); r.SetBackground(1, 1, 1)
    r.AddActor(actor)
    if k == 0:
        bar = vtkScalarBarActor(); bar.SetLookupTable(lut); bar.SetNumberOfLabels(4)
        bar.SetWidth(0.12); bar.SetHeight(0.35); bar.SetPosition(0.78, 0.58)
        bar.GetLabelTextProperty().SetColor(0, 0, 0); r.AddActor2D(bar)
    text = vtkTextActor(); text.SetInput(f"{title}, t = {time:.2f} s")
    text.GetTextProperty().SetColor(0, 0, 0); text.GetTextProperty().SetFontSize(16)
    text.SetPosition(10, 672); r.AddActor2D(text)
    # The same view of the whole column in both panels (the parcels fill only the bed).
    r.ResetCamera(img.GetBounds())
    camera = r.GetActiveCamera(); camera.ParallelProjectionOn()
    camera.SetParallelScale(0.55 * (y1 - y0))
    window.AddRenderer(r)
window.Render()
grab = vtkWindowToImageFilter(); grab.SetInput(window); grab.Update()
writer = vtkPNGWriter(); writer.SetFileName(png); writer.SetInputConnection(grab.GetOutputPort())
writer.Write()
print("wrote", png)
