"""Render one case's DEM particles (coloured by sigma_xx) beside its FEM field.

Usage (headless):  xvfb-run -a pvbatch compare/paraview_case.py build/verify/fixed_beam.vtm out.png
The .vtm written by `bbm verify` / `bbm run --out` holds block 0 = DEM (.vtp: particles as
points with a `radius` array, bonds as lines) and block 1 = FEM (.vtu/.pvtu), in the same
coordinates. The DEM is drawn as disc glyphs scaled by radius; the FEM is shifted down by
1.3 body heights so the two sit one above the other with one shared colour scale.
"""
import sys

from paraview.simple import (  # noqa: F401  (pvbatch provides paraview.simple)
    ColorBy, ExtractBlock, GetActiveViewOrCreate, GetColorTransferFunction, Glyph,
    OpenDataFile, Render, ResetCamera, SaveScreenshot, Show, Transform)


def main(vtm, png):
    data = OpenDataFile(vtm)
    data.UpdatePipeline()
    dem = ExtractBlock(Input=data)
    dem.Selectors = ["/Root/dem"]
    fem = ExtractBlock(Input=data)
    fem.Selectors = ["/Root/fem"]
    fem.UpdatePipeline()
    bounds = fem.GetDataInformation().GetBounds()
    height = bounds[3] - bounds[2]

    view = GetActiveViewOrCreate("RenderView")
    view.ViewSize = [1600, 900]
    view.OrientationAxesVisibility = 0

    discs = Glyph(Input=dem, GlyphType="2D Glyph")
    discs.GlyphType.GlyphType = "Circle"
    discs.GlyphType.Filled = 1
    discs.ScaleArray = ["POINTS", "radius"]
    discs.ScaleFactor = 2.0
    discs.GlyphMode = "All Points"
    d = Show(discs, view)
    ColorBy(d, ("POINTS", "sigma_xx"))

    moved = Transform(Input=fem)
    moved.Transform.Translate = [0.0, -1.3 * height, 0.0]
    f = Show(moved, view)
    ColorBy(f, ("POINTS", "sigma_xx"))

    lut = GetColorTransferFunction("sigma_xx")
    lut.ApplyPreset("Cool to Warm", True)
    # One scale for both, set by the DEM particles: the FEM's corner values are singular and
    # would wash everything else out.
    lo, hi = dem.PointData["sigma_xx"].GetRange()
    m = max(abs(lo), abs(hi))
    lut.RescaleTransferFunction(-m, m)
    d.SetScalarBarVisibility(view, True)
    view.InteractionMode = "2D"
    Render(view)  # the pipeline must have run before the camera can frame it
    view.ResetCamera(False)
    view.CameraPosition = [0.5 * (bounds[0] + bounds[1]), 0.5 * (bounds[2] + bounds[3]) - 0.65 * height, 10.0]
    view.CameraFocalPoint = [0.5 * (bounds[0] + bounds[1]), 0.5 * (bounds[2] + bounds[3]) - 0.65 * height, 0.0]
    view.CameraViewUp = [0.0, 1.0, 0.0]
    view.CameraParallelProjection = 1
    view.CameraParallelScale = 0.6 * max(bounds[1] - bounds[0], 2.5 * height) * 9.0 / 16.0
    Render(view)
    SaveScreenshot(png, view, ImageResolution=[1600, 900])
    print(f"paraview: {png}")


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit("usage: pvbatch paraview_case.py CASE.vtm OUT.png")
    main(sys.argv[1], sys.argv[2])
