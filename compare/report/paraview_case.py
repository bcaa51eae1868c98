"""Picture of one case: the DEM particles above the FEM field, both deformed, one sigma_xx
colour scale in MPa.

Usage (headless, either Python that has VTK):
    xvfb-run -a pvbatch compare/report/paraview_case.py build/verify/fixed_beam.vtm out.png
    xvfb-run -a /usr/bin/python3 compare/report/paraview_case.py build/verify/fixed_beam.vtm out.png
    (Debian's python3 with python3-vtk9; a python3 earlier on PATH, pyenv or conda, has no vtkmodules)
The script uses VTK's own modules (vtkmodules), which ParaView's pvbatch/pvpython and Debian's
python3-vtk9 both provide; on bookworm the two cannot be installed together (README, "ParaView"),
so the suite draws its pictures with whichever is there.

The .vtm written by `bbm run` / `bbm verify` holds the block "dem" (.vtp: each particle a
polygon of its disc with cell data, bonds as lines), the block "supports" (.vtp: a vertex per
held particle with reaction_N, per load share with load_N, a line per bearing plate) and the
block "fem" (.vtu, or under MPI one piece per rank), fields in SI units (names end in _m, _Pa).
The DEM's blocks are written kDemOffsetHeights body heights above the FEM (FieldData offset_m);
the script takes that offset back out and lays the two out itself. The DEM is coloured by the
stress the report compares (sigma_xx_Pa: the consistent stress over each particle's window),
the FEM by its own field; both are warped by displacement_m with one scale, stated in the
picture; the FEM is drawn below the DEM. Loads (blue) and the DEM's reactions (red) are arrows
ending at their points, each set scaled to its largest, stated in the picture; the held particles
are black triangles and the bearing plates thick grey lines. The colour scale is set by the
DEM's window stresses (the FEM's corner and load-introduction values are singular and would wash
everything out); when the FEM's range goes beyond it, the picture says so. Exit 1 when nothing was drawn.
"""
import sys

import numpy as np

import vtkmodules.vtkInteractionStyle  # noqa: F401  (registers the rendering factories)
import vtkmodules.vtkRenderingFreeType  # noqa: F401
import vtkmodules.vtkRenderingOpenGL2  # noqa: F401
from vtkmodules.util.numpy_support import numpy_to_vtk, vtk_to_numpy
from vtkmodules.vtkCommonDataModel import vtkCompositeDataSet, vtkMultiPieceDataSet, vtkPolyData
from vtkmodules.vtkCommonTransforms import vtkTransform
from vtkmodules.vtkFiltersCore import vtkAppendFilter, vtkGlyph3D
from vtkmodules.vtkFiltersGeneral import vtkTransformFilter, vtkWarpVector
from vtkmodules.vtkFiltersGeometry import vtkGeometryFilter
from vtkmodules.vtkFiltersSources import vtkArrowSource, vtkRegularPolygonSource
from vtkmodules.vtkIOImage import vtkPNGWriter
from vtkmodules.vtkIOXML import vtkXMLMultiBlockDataReader
from vtkmodules.vtkRenderingAnnotation import vtkScalarBarActor
from vtkmodules.vtkRenderingCore import (vtkActor, vtkColorTransferFunction, vtkPolyDataMapper,
                                         vtkRenderer, vtkRenderWindow, vtkTextActor,
                                         vtkWindowToImageFilter)

WIDTH, HEIGHT = 1600, 900
BACKGROUND = (1.0, 1.0, 1.0)


def blocks(vtm):
    r = vtkXMLMultiBlockDataReader()
    r.SetFileName(vtm)
    r.Update()
    mb = r.GetOutputDataObject(0)
    out = {}
    if mb is None:
        return out
    for k in range(mb.GetNumberOfBlocks()):
        name = mb.GetMetaData(k).Get(vtkCompositeDataSet.NAME())
        b = mb.GetBlock(k)
        if isinstance(b, vtkMultiPieceDataSet):  # the FEM under MPI: one piece per rank
            app = vtkAppendFilter()
            for q in range(b.GetNumberOfPieces()):
                if b.GetPiece(q) is not None:
                    app.AddInputData(b.GetPiece(q))
            app.Update()
            b = app.GetOutput()
        if b is not None and b.GetNumberOfPoints() > 0:
            out[name] = b
    return out


def with_mpa(data, cells=False, name="sigma_xx_Pa"):
    attrs = data.GetCellData() if cells else data.GetPointData()
    arr = attrs.GetArray(name)
    if arr is None:
        raise SystemExit("paraview_case: no %s array in the %s block" % (name, data.GetClassName()))
    v = vtk_to_numpy(arr) * 1e-6
    a = numpy_to_vtk(v.copy(), deep=1)
    a.SetName("sigma_xx_MPa")
    attrs.AddArray(a)
    attrs.SetActiveScalars("sigma_xx_MPa")
    return float(v.min()), float(v.max())


def unshifted(data):
    """The block moved back by its FieldData offset_m (the .vtm's side-by-side placement)."""
    off = data.GetFieldData().GetArray("offset_m")
    if off is None:
        return data
    t = vtkTransform()
    t.Translate(*[-off.GetComponent(0, c) for c in range(3)])
    return transformed(data, t)


def transformed(data, t):
    tf = vtkTransformFilter()
    tf.SetInputData(data)
    tf.SetTransform(t)
    tf.Update()
    return tf.GetOutput()


def discs(dem):
    """The particles' polygons alone, with their cell arrays (the bonds' lines come first in
    the .vtp's cells: cell nb + k is particle k)."""
    nb = dem.GetNumberOfLines()
    out = vtkPolyData()
    out.SetPoints(dem.GetPoints())
    out.SetPolys(dem.GetPolys())
    out.GetPointData().ShallowCopy(dem.GetPointData())
    cd = dem.GetCellData()
    for k in range(cd.GetNumberOfArrays()):
        a = cd.GetArray(k)
        if a is None:
            continue
        v = vtk_to_numpy(a)[nb:]
        c = numpy_to_vtk(v.copy(), deep=1)
        c.SetName(a.GetName())
        out.GetCellData().AddArray(c)
    return out


def arrows(ren, sup, name, length, color, dy=0.0):
    """Arrows of the vectors `name` ending at their points, the largest `length` long; returns
    the largest vector's magnitude [N]."""
    pts = vtk_to_numpy(sup.GetPoints().GetData())
    v = vtk_to_numpy(sup.GetPointData().GetArray(name))
    mag = (v ** 2).sum(axis=1) ** 0.5
    big = float(mag.max()) if len(mag) else 0.0
    if big <= 0:
        return 0.0
    src = vtkArrowSource()
    src.SetTipLength(0.3)
    src.SetTipRadius(0.12)
    src.SetShaftRadius(0.04)
    for q in range(len(mag)):
        if mag[q] <= 1e-9 * big:
            continue
        t = vtkTransform()
        t.Translate(pts[q][0], pts[q][1] + dy, 0.0)
        t.RotateZ(float(np.degrees(np.arctan2(v[q][1], v[q][0]))))
        t.Scale(length * mag[q] / big, length * mag[q] / big, 1.0)
        t.Translate(-1.0, 0.0, 0.0)  # the tip at the point
        t.Update()
        tf = vtkTransformFilter()
        tf.SetInputConnection(src.GetOutputPort())
        tf.SetTransform(t)
        mp = vtkPolyDataMapper()
        mp.SetInputConnection(tf.GetOutputPort())
        mp.ScalarVisibilityOff()
        a = vtkActor()
        a.SetMapper(mp)
        a.GetProperty().SetColor(*color)
        ren.AddActor(a)
    return big


def supports(ren, sup, size, dy=0.0):
    """The held particles as black triangles and the bearing plates as thick grey lines."""
    kind = vtk_to_numpy(sup.GetCellData().GetArray("marker"))
    pts = vtk_to_numpy(sup.GetPoints().GetData())
    held = vtk_to_numpy(sup.GetPointData().GetArray("particle"))
    load = vtk_to_numpy(sup.GetPointData().GetArray("load_N"))
    tri = vtkRegularPolygonSource()
    tri.SetNumberOfSides(3)
    tri.SetRadius(size)
    for q in range(len(pts)):
        if held[q] < 0 or abs(load[q]).sum() > 0:
            continue
        t = vtkTransform()
        t.Translate(pts[q][0], pts[q][1] + dy, 0.01)
        t.RotateZ(90.0)
        tf = vtkTransformFilter()
        tf.SetInputConnection(tri.GetOutputPort())
        tf.SetTransform(t)
        mp = vtkPolyDataMapper()
        mp.SetInputConnection(tf.GetOutputPort())
        mp.ScalarVisibilityOff()
        a = vtkActor()
        a.SetMapper(mp)
        a.GetProperty().SetColor(0.0, 0.0, 0.0)
        ren.AddActor(a)
    if sup.GetNumberOfLines() > 0 and (kind == 2).any():
        lines = vtkPolyData()
        lines.SetPoints(sup.GetPoints())
        lines.SetLines(sup.GetLines())
        t = vtkTransform()
        t.Translate(0.0, dy, 0.02)
        mp = vtkPolyDataMapper()
        mp.SetInputData(transformed(lines, t))
        mp.ScalarVisibilityOff()
        a = vtkActor()
        a.SetMapper(mp)
        a.GetProperty().SetColor(0.35, 0.35, 0.35)
        a.GetProperty().SetLineWidth(6)
        ren.AddActor(a)


def warped(data, scale):
    data.GetPointData().SetActiveVectors("displacement_m")
    w = vtkWarpVector()
    w.SetInputData(data)
    w.SetScaleFactor(scale)
    w.Update()
    return w.GetOutput()


def text(ren, s, x, y, size=22, bold=False, color=(0, 0, 0)):
    t = vtkTextActor()
    t.SetInput(s)
    t.GetTextProperty().SetFontSize(size)
    t.GetTextProperty().SetBold(bold)
    t.GetTextProperty().SetColor(*color)
    t.SetDisplayPosition(int(x), int(y))
    ren.AddActor2D(t)


def main(vtm, png):
    b = blocks(vtm)
    for k in ("dem", "supports"):
        if k in b:
            b[k] = unshifted(b[k])
    if "dem" not in b and "fem" not in b:
        print("paraview_case: %s: no dem or fem block with points: nothing to draw" % vtm)
        return 1
    ref = b.get("fem") or b["dem"]
    x0, x1, y0, y1, _, _ = ref.GetBounds()
    W, H = x1 - x0, y1 - y0
    # One deformation scale for both: the largest displacement drawn as a tenth of the depth.
    umax = 0.0
    for d in (b[k] for k in ("dem", "fem") if k in b):
        u = vtk_to_numpy(d.GetPointData().GetArray("displacement_m"))
        umax = max(umax, float(abs(u).max()))
    scale = 0.1 * H / umax if umax > 0 else 1.0
    scale = float("%.2g" % scale)

    ren = vtkRenderer()
    ren.SetBackground(*BACKGROUND)
    lut = vtkColorTransferFunction()  # cool to warm, symmetric about zero
    lo_dem = hi_dem = 0.0
    if "dem" in b:
        b["dem"] = discs(b["dem"])
        lo_dem, hi_dem = with_mpa(b["dem"], cells=True)
    lo_fem = hi_fem = 0.0
    if "fem" in b:
        lo_fem, hi_fem = with_mpa(b["fem"])
    m = max(abs(lo_dem), abs(hi_dem)) if "dem" in b else max(abs(lo_fem), abs(hi_fem))
    m = m or 1.0
    lut.SetColorSpaceToDiverging()
    lut.AddRGBPoint(-m, 0.23, 0.30, 0.75)
    lut.AddRGBPoint(0.0, 0.865, 0.865, 0.865)
    lut.AddRGBPoint(m, 0.71, 0.016, 0.15)
    lut.ClampingOn()

    # Room between the two for the load arrows (0.3 H) above each body and the reactions below
    # the DEM's.
    gap = 0.9 * H
    if "dem" in b:
        mp = vtkPolyDataMapper()
        mp.SetInputData(warped(b["dem"], scale))
        mp.SetLookupTable(lut)
        mp.SetScalarModeToUseCellFieldData()
        mp.SelectColorArray("sigma_xx_MPa")
        mp.UseLookupTableScalarRangeOn()
        a = vtkActor()
        a.SetMapper(mp)
        ren.AddActor(a)
    forces = ""
    if "supports" in b:
        sup = b["supports"]
        for dy in ([0.0] if "dem" in b else []) + ([-(H + gap)] if "fem" in b else []):
            supports(ren, sup, 0.04 * H, dy)
            q = arrows(ren, sup, "load_N", 0.3 * H, (0.1, 0.3, 0.9), dy)
        r = arrows(ren, sup, "reaction_N", 0.3 * H, (0.85, 0.1, 0.1)) if "dem" in b else 0.0
        forces = "arrows: loads (blue, largest %.3g N), DEM reactions (red, largest %.3g N)" % (q, r)
    if "fem" in b:
        fem = warped(b["fem"], scale)
        t = vtkTransform()
        t.Translate(0.0, -(H + gap), 0.0)
        tf = vtkTransformFilter()
        tf.SetInputData(fem)
        tf.SetTransform(t)
        geo = vtkGeometryFilter()
        geo.SetInputConnection(tf.GetOutputPort())
        geo.Update()
        mp = vtkPolyDataMapper()
        mp.SetInputData(geo.GetOutput())
        mp.SetLookupTable(lut)
        mp.SetScalarModeToUsePointFieldData()
        mp.SelectColorArray("sigma_xx_MPa")
        mp.UseLookupTableScalarRangeOn()
        a = vtkActor()
        a.SetMapper(mp)
        ren.AddActor(a)

    bar = vtkScalarBarActor()
    bar.SetLookupTable(lut)
    bar.SetTitle("sigma_xx [MPa]")
    bar.SetNumberOfLabels(5)
    bar.SetLabelFormat("%.2f")
    bar.UnconstrainedFontSizeOn()
    for p in (bar.GetTitleTextProperty(), bar.GetLabelTextProperty()):
        p.SetColor(0, 0, 0)
        p.SetFontSize(20)
    bar.SetPosition(0.90, 0.15)
    bar.SetWidth(0.08)
    bar.SetHeight(0.7)
    ren.AddActor2D(bar)

    win = vtkRenderWindow()
    win.SetOffScreenRendering(1)
    win.SetSize(WIDTH, HEIGHT)
    win.AddRenderer(ren)
    cam = ren.GetActiveCamera()
    cam.ParallelProjectionOn()
    # From the FEM's bottom to the DEM's label above its load arrows (0.32 H and a line).
    top, bottom = y1 + 0.5 * H, y0 - (H + gap) - 0.3 * H  # and the notes below
    cx, cy = 0.5 * (x0 + x1) + 0.06 * W, 0.5 * (top + bottom)
    cam.SetFocalPoint(cx, cy, 0.0)
    cam.SetPosition(cx, cy, 10.0 * max(W, H))
    cam.SetViewUp(0.0, 1.0, 0.0)
    total_h = top - bottom
    # Fit the width into 74 % of the window (the scale bar takes the right) and the height.
    cam.SetParallelScale(max(0.5 * total_h * 1.2, 0.5 * W / 0.74 * HEIGHT / WIDTH))
    ren.ResetCameraClippingRange()
    win.Render()

    # Labels in display coordinates, from where the bodies landed.
    def display_y(y):
        ren.SetWorldPoint(cx, y, 0.0, 1.0)
        ren.WorldToDisplay()
        return ren.GetDisplayPoint()[1]

    def display_x(x):
        ren.SetWorldPoint(x, cy, 0.0, 1.0)
        ren.WorldToDisplay()
        return ren.GetDisplayPoint()[0]

    name = vtm.rsplit("/", 1)[-1].rsplit(".", 1)[0]
    text(ren, "%s: sigma_xx [MPa], deformation x %g" % (name, scale), 20, HEIGHT - 40, 26, True)
    left = display_x(x0)
    if "dem" in b:
        text(ren, "DEM-BBM: particles coloured by the stress the report compares (consistent "
             "stress over each particle's window)", left, display_y(y1 + 0.32 * H) + 8)
    if "fem" in b:
        text(ren, "FEM reference: plane elasticity, finest level of its convergence study", left,
             display_y(y1 + 0.32 * H - (H + gap)) + 8)
    if forces:
        text(ren, forces, 20, 50, 20)
    if "fem" in b and (lo_fem < -m * (1 + 1e-9) or hi_fem > m * (1 + 1e-9)):
        text(ren, "FEM range [%.2f, %.2f] MPa goes beyond the scale, which the DEM's +-%.2f MPa "
             "sets: the FEM's colours are clipped there" % (lo_fem, hi_fem, m), 20, 20, 20,
             False, (0.6, 0.0, 0.0))
    win.Render()

    grab = vtkWindowToImageFilter()
    grab.SetInput(win)
    grab.ReadFrontBufferOff()
    grab.Update()
    img = grab.GetOutput()
    px = vtk_to_numpy(img.GetPointData().GetScalars()).astype(float)
    bg = [255 * c for c in BACKGROUND]
    drawn = (abs(px[:, :3] - bg).sum(axis=1) > 30).mean()
    w = vtkPNGWriter()
    w.SetFileName(png)
    w.SetInputData(img)
    w.Write()
    if drawn < 0.02:
        print("paraview_case: %s: the picture is blank (%.1f %% drawn): nothing rendered"
              % (png, 100 * drawn))
        return 1
    print("paraview_case: %s (deformation x %g, %.0f %% of the pixels drawn)"
          % (png, scale, 100 * drawn))
    return 0


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit("usage: [xvfb-run -a] pvbatch|python3 paraview_case.py CASE.vtm OUT.png")
    sys.exit(main(sys.argv[1], sys.argv[2]))
