"""Every kind of VTK output the suite writes, opened with VTK's own XML readers (and, under
ParaView's Python, with ParaView's reader too): the serial .vtm (DEM .vtp + FEM .vtu), the
explicit run's .pvd and its frames, and the MPI .vtm that lists each rank's piece.

Usage: python3 vtk_open.py BBM SOURCE_DIR WORK_DIR   (tests/run_vtk_python.sh picks the Python)
Exit 0 when everything opened and matched, 1 on a failure, 77 when no VTK Python is there.
"""
import json
import os
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET

try:
    from vtkmodules.vtkIOXML import (vtkXMLMultiBlockDataReader, vtkXMLPolyDataReader,
                                     vtkXMLUnstructuredGridReader)
except ImportError:
    print("vtk_open: skipped: no VTK Python (python3-vtk9 or ParaView's pvpython)")
    sys.exit(77)

FAILURES = []


def check(cond, what):
    print(("ok   " if cond else "FAIL ") + what)
    if not cond:
        FAILURES.append(what)


def clean_env(extra=None):
    # ParaView's pvpython starts MPI as a singleton and leaves OMPI_*/PMIX_* variables that a
    # child mpirun (or bbm, which looks for them) would take as its own.
    env = {k: v for k, v in os.environ.items()
           if not k.startswith(("OMPI_", "PMIX_", "PMI_"))}
    env.update(extra or {})
    return env


def run(args, env=None):
    p = subprocess.run(args, capture_output=True, text=True, env=env or clean_env())
    if p.returncode != 0:
        print(p.stdout, p.stderr)
    return p.returncode


def array_names(data):
    return {data.GetArrayName(k) for k in range(data.GetNumberOfArrays())}


def read_vtm(path):
    r = vtkXMLMultiBlockDataReader()
    r.SetFileName(path)
    r.Update()
    return r.GetOutputDataObject(0)


def block_names(mb):
    from vtkmodules.vtkCommonDataModel import vtkCompositeDataSet
    return [mb.GetMetaData(k).Get(vtkCompositeDataSet.NAME()) for k in range(mb.GetNumberOfBlocks())]


def values(data, name):
    from vtkmodules.util.numpy_support import vtk_to_numpy
    return vtk_to_numpy(data.GetArray(name))


def check_dem_block(dem, res):
    """The DEM's .vtp of a comparison: a 24-gon per particle (cells after the bonds' lines),
    the window stress the report compares as sigma_*_Pa, eq. (10) beside it, the FEM asked at
    the same windows and centres, and DEM - FEM."""
    import numpy as np
    n, nb = res["dem"]["particles"], res["dem"]["bonds"]
    check(dem.GetNumberOfPoints() == 25 * n, "DEM: a centre and 24 corners per particle")
    check(dem.GetNumberOfPolys() == n and dem.GetNumberOfVerts() == 0,
          "DEM: a polygon cell per particle")
    check(dem.GetNumberOfLines() == nb, "DEM: a line per bond")
    cd = dem.GetCellData()
    want = {"radius_m", "rotation_rad", "velocity_m_s", "sigma_xx_Pa", "sigma_yy_Pa",
            "tau_xy_Pa", "von_mises_Pa", "sigma_xx_eq10_Pa", "sigma_yy_eq10_Pa",
            "tau_xy_eq10_Pa", "von_mises_eq10_Pa", "sigma_xx_particle_Pa", "window_centre",
            "fem_sigma_xx_Pa", "fem_sigma_yy_Pa", "fem_tau_xy_Pa", "dem_minus_fem_sigma_xx_Pa",
            "dem_minus_fem_sigma_yy_Pa", "dem_minus_fem_tau_xy_Pa", "fem_displacement_m",
            "dem_minus_fem_displacement_m"}
    check(want <= array_names(cd), "DEM cell arrays: window stress, eq. (10), FEM, DEM - FEM")
    check({"cell_kind", "normal_force_N", "bond_sigma_max_Pa", "broken"} <= array_names(cd),
          "DEM cell arrays of the bonds carry units")
    check("displacement_m" in array_names(dem.GetPointData()), "DEM point data: displacement_m")
    d = values(dem.GetPointData(), "displacement_m")[:n]
    uy = float(abs(d[:, 1]).max()) * 1e3
    check(uy == res["dem"]["metrics"]["uy_max_mm"],
          "DEM: max |u_y| read back equals results.json uy_max_mm exactly (%r)" % uy)
    # The file holds the stress the report compares: its largest sigma_xx is the DEM's
    # sx_max_mpa (the consistent stress over windows), not eq. (10)'s.
    sx = values(cd, "sigma_xx_Pa")[nb:]
    check(float(np.nanmax(sx)) * 1e-6 == res["dem"]["metrics"]["sx_max_mpa"],
          "DEM: max sigma_xx_Pa is results.json's sx_max_mpa")
    check(float(np.nanmax(values(cd, "sigma_xx_eq10_Pa")[nb:])) * 1e-6 ==
          res["dem"]["metrics"]["sx_max_eq10_mpa"], "DEM: max sigma_xx_eq10_Pa is sx_max_eq10_mpa")
    for c in ("sigma_xx", "sigma_yy", "tau_xy"):
        dem_v, fem_v = values(cd, c + "_Pa")[nb:], values(cd, "fem_" + c + "_Pa")[nb:]
        diff = values(cd, "dem_minus_fem_" + c + "_Pa")[nb:]
        check(np.array_equal(diff, dem_v - fem_v, equal_nan=True),
              "DEM: dem_minus_fem_%s_Pa = %s_Pa - fem_%s_Pa" % (c, c, c))
    fu = values(cd, "fem_displacement_m")[nb:]
    du = values(cd, "dem_minus_fem_displacement_m")[nb:]
    check(np.array_equal(du[:, :2], d[:, :2] - fu[:, :2]),
          "DEM: dem_minus_fem_displacement_m = DEM's at the centres - fem_displacement_m")


def check_supports_block(sup, dem, scene_toml):
    """The supports: a marker per held particle, a load marker per load share; statics: the
    reactions are minus the applied load, which the scene states."""
    import numpy as np
    marker = values(sup.GetCellData(), "marker")
    R = values(sup.GetPointData(), "reaction_N")
    L = values(sup.GetPointData(), "load_N")
    check((marker == 0).sum() > 0 and (marker == 1).sum() > 0,
          "supports: markers of held particles and of loads")
    total = None
    try:
        import tomllib
        with open(scene_toml, "rb") as f:
            t = tomllib.load(f)
        right = t["loads"]["right"]
        total = np.array(right.get("total_force") or
                         [v * t["geometry"]["height"] for v in right["line_load"]])
    except (ImportError, KeyError):
        print("note: the scene's load not read (no tomllib): statics against the load markers")
        total = L.sum(axis=0)[:2]
    scale = float(np.hypot(*total))
    check(np.allclose(L.sum(axis=0)[:2], total, rtol=0, atol=1e-9 * scale),
          "supports: the load markers sum to the scene's load %s N" % total)
    check(np.allclose(R.sum(axis=0)[:2], -total, rtol=0, atol=1e-9 * scale),
          "supports: the reactions sum to minus the applied load (statics)")


def main(bbm, src, work):
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    cases = os.path.join(src, "cases")

    # 1. The serial bundle: DEM particles as discs, bonds as lines, units in names; the
    # supports; the FEM; the DEM's blocks beside the FEM's.
    out = os.path.join(work, "serial")
    check(run([bbm, "run", os.path.join(cases, "cantilever.toml"), "--quiet", "--out", out,
               "--set", "fem.refinements=3",
               # three levels leave some compared values unconverged (exit 1); the file format,
               # not the FEM's convergence, is under test here
               "--set", "compare.allow_unconverged=true"]) == 0, "bbm run cantilever")
    res = json.load(open(os.path.join(out, "results.json")))[0]
    mb = read_vtm(os.path.join(out, "cantilever.vtm"))
    check(mb is not None and mb.GetNumberOfBlocks() == 3, "serial .vtm: three blocks")
    check(block_names(mb) == ["dem", "supports", "fem"],
          "serial .vtm: blocks named dem, supports, fem")
    dem, sup, fem = mb.GetBlock(0), mb.GetBlock(1), mb.GetBlock(2)
    check_dem_block(dem, res)
    check_supports_block(sup, dem, os.path.join(cases, "cantilever.toml"))
    check(fem.GetNumberOfCells() > 0 and {"displacement_m", "sigma_xx_Pa", "tau_xy_Pa"} <=
          array_names(fem.GetPointData()), "FEM block: cells and arrays with units")
    b = fem.GetBounds()
    check(abs(b[1] - 4.0) < 1e-12 and abs(b[3] - 0.5) < 1e-12, "FEM block: the body's rectangle")
    # Side by side: the DEM's blocks 1.2 H above the FEM's, as their FieldData says.
    H = b[3] - b[2]
    for name, blk in (("dem", dem), ("supports", sup)):
        off = blk.GetFieldData().GetArray("offset_m")
        check(off is not None and abs(off.GetComponent(0, 1) - 1.2 * H) < 1e-12 and
              off.GetComponent(0, 0) == 0.0, "%s block: offset_m = (0, 1.2 H, 0)" % name)
    check(dem.GetBounds()[2] > b[3], "DEM block drawn above the FEM's (no overlap)")
    check(dem.GetFieldData().GetAbstractArray("placement") is not None,
          "DEM block: a FieldData string says where it is drawn")
    serial_cells = fem.GetNumberOfCells()

    # 2. Frames of an explicit run: a .pvd from t = 0 to the last step.
    out = os.path.join(work, "frames")
    check(run([bbm, "run", os.path.join(cases, "axial_mesh2.toml"), "--quiet", "--only", "dem",
               "--out", out, "--set", "dem.solver=explicit", "--set", "dem.lambda=0.7",
               "--frame-every", "400"]) == 0, "bbm run explicit with frames")
    res = json.load(open(os.path.join(out, "results.json")))[0]
    steps, dt = res["dem"]["explicit"]["steps"], res["dem"]["explicit"]["dt_s"]
    sets = ET.parse(os.path.join(out, "dem_axial_mesh2.pvd")).getroot().iter("DataSet")
    frames = [(float(e.get("timestep")), e.get("file")) for e in sets]
    check(frames[0][0] == 0.0, ".pvd starts at t = 0")
    check(abs(frames[-1][0] - steps * dt) <= 1e-9 * steps * dt, ".pvd ends at the last step")
    check(all(a[0] < b[0] for a, b in zip(frames, frames[1:])), ".pvd times increase")
    for t, f in frames:
        r = vtkXMLPolyDataReader()
        r.SetFileName(os.path.join(out, f))
        r.Update()
        if r.GetOutput().GetNumberOfPolys() != res["dem"]["particles"]:
            check(False, "frame %s opens" % f)
            break
    else:
        check(True, "every frame opens (%d)" % len(frames))
    try:
        from paraview import simple
        pvd = simple.OpenDataFile(os.path.join(out, "dem_axial_mesh2.pvd"))
        check(len(pvd.TimestepValues) == len(frames), "ParaView opens the .pvd with its times")
        vtm = simple.OpenDataFile(os.path.join(work, "serial", "cantilever.vtm"))
        vtm.UpdatePipeline()
        check(vtm.GetDataInformation().GetNumberOfPoints() > 0, "ParaView opens the serial .vtm")
    except ImportError:
        print("note: not under ParaView's Python: its readers not tried")

    # 3. Under MPI: the .vtm lists each rank's piece in one multi-piece block.
    mpirun = shutil.which("mpirun")
    if not mpirun:
        print("note: no mpirun: the MPI bundle not tried")
    else:
        out = os.path.join(work, "mpi")
        env = clean_env({"OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1"})
        # Under `make test-sanitize`: Open MPI keeps its components' allocations past
        # MPI_Finalize and unloads their libraries, so LeakSanitizer reports leaks it can
        # neither symbolise nor suppress by name (the Makefile says the same for test_mpi).
        # Address and UB checks stay on; only the leak check is off for this child.
        if "ASAN_OPTIONS" in env:
            opts = [o for o in env["ASAN_OPTIONS"].split(":")
                    if o and not o.startswith("detect_leaks=")]
            env["ASAN_OPTIONS"] = ":".join(opts + ["detect_leaks=0"])
        check(run([mpirun, "--oversubscribe", "-np", "2", bbm, "run",
                   os.path.join(cases, "cantilever.toml"), "--quiet", "--only", "fem", "--out",
                   out, "--set", "fem.refinements=3", "--set", "compare.allow_unconverged=true"],
                  env) == 0, "mpirun -np 2 bbm run --only fem")
        mb = read_vtm(os.path.join(out, "cantilever.vtm"))
        check(mb is not None and block_names(mb) == ["fem"], "MPI .vtm: one block, fem")
        pieces = mb.GetBlock(0)
        count = pieces.GetNumberOfPieces() if hasattr(pieces, "GetNumberOfPieces") else 0
        check(count == 2, "MPI .vtm: the fem block holds the 2 rank pieces")
        cells = sum(pieces.GetPiece(k).GetNumberOfCells() for k in range(count))
        check(cells == serial_cells, "MPI pieces: as many cells as the serial field")
        try:
            from paraview import simple
            v = simple.OpenDataFile(os.path.join(out, "cantilever.vtm"))
            v.UpdatePipeline()
            check(v.GetDataInformation().GetNumberOfCells() == serial_cells,
                  "ParaView opens the MPI .vtm (all pieces)")
        except ImportError:
            pass
    print("vtk_open: %d failure(s)" % len(FAILURES))
    return 1 if FAILURES else 0


if __name__ == "__main__":
    if len(sys.argv) != 4:
        sys.exit("usage: vtk_open.py BBM SOURCE_DIR WORK_DIR")
    sys.exit(main(*sys.argv[1:]))
