#!/usr/bin/env python3
"""Reads perinet runs' VTK frames with third-party readers and checks them.

    python check_frames.py RUN_DIR [RUN_DIR ...]

Each RUN_DIR is a `perinet run` directory with VTK frames in any
`run.frame_format` (ascii, binary: `frame_NNNN.vtk`; vtp; vtu). For each:

- the series file `frames.EXT.series` (ParaView's file-series JSON, time in
  ns) lists every frame file of the directory, in order, from
  frame_0000 at step 0 and time 0, steps and times increasing;
- `vtk` reads every frame (vtkPolyDataReader, vtkXMLPolyDataReader or
  vtkXMLUnstructuredGridReader): its field data TIME is the series' time,
  it has the same nodes as the first frame, its lines are node pairs i < j
  in range and no more than the first frame's (bonds only break), and its
  point data are the seven arrays perinet writes, one value (or vector) a
  node, finite, damage in [0, 1], log10_strain_energy_density the log10 of
  strain_energy_density floored at 1e-30, and positions minus
  displacement the same reference positions in every frame;
- PyVista (if it imports) reads the same points, lines, TIME and arrays;
- meshio reads the `.vtu` frames: the same points, line cells, TIME and
  arrays (meshio 5.3 reads no XML PolyData and no legacy POLYDATA).

Runs of one scene in several formats must hold the same values, frame by
frame, bit for bit. Exits 1 on the first check that fails, naming the file.
"""

import json
import pathlib
import re
import sys

import numpy as np
import vtk
from vtk.util.numpy_support import vtk_to_numpy

ARRAYS = {
    "displacement": 3,
    "velocity": 3,
    "damage": 1,
    "strain_energy_density": 1,
    "log10_strain_energy_density": 1,
    "fiber": 1,
    "material": 1,
}
FRAME = re.compile(r"^frame_(\d{4,})\.(vtk|vtp|vtu)$")


def fail(path, message):
    print(f"check_frames: {path}: {message}", file=sys.stderr)
    sys.exit(1)


def check(ok, path, message):
    if not ok:
        fail(path, message)


def read_series(run):
    """The series file of `run` and its frames: [(name, time, step)]."""
    found = sorted(run.glob("frames.*.series"))
    check(len(found) == 1, run, f"expected one frames.EXT.series, found {[p.name for p in found]}")
    path = found[0]
    s = json.loads(path.read_text())
    check(s.get("file-series-version") == "1.0", path, "file-series-version is not 1.0")
    files = s.get("files")
    check(isinstance(files, list) and files, path, "no files listed")
    ext = path.name.split(".")[1]
    listed = [(f["name"], float(f["time"]), int(f["step"])) for f in files]
    want = [f"frame_{k:04d}.{ext}" for k in range(len(listed))]
    check([n for n, _, _ in listed] == want, path, f"names {[n for n, _, _ in listed]} are not {want}")
    on_disk = sorted(p.name for p in run.iterdir() if FRAME.match(p.name))
    check(on_disk == want, path, f"the directory holds {on_disk}, the series lists {want}")
    check(listed[0][1:] == (0.0, 0), path, f"the first frame is {listed[0]}, not step 0 at t = 0")
    for a, b in zip(listed, listed[1:]):
        check(b[1] > a[1] and b[2] > a[2], path, f"{b} does not follow {a}")
    return path, ext, listed


def vtk_read(path):
    """A frame read by vtk: (points, lines, TIME, {name: array})."""
    if path.suffix == ".vtk":
        r = vtk.vtkPolyDataReader()
        r.ReadAllScalarsOn()
        r.ReadAllVectorsOn()
    elif path.suffix == ".vtp":
        r = vtk.vtkXMLPolyDataReader()
    else:
        r = vtk.vtkXMLUnstructuredGridReader()
    r.SetFileName(str(path))
    r.Update()
    out = r.GetOutput()
    check(out is not None and out.GetNumberOfPoints() > 0, path, "vtk reads no points")
    points = vtk_to_numpy(out.GetPoints().GetData())
    if path.suffix == ".vtu":
        cells = out.GetCells()
        types = np.asarray(out.GetCellTypes())
        check(np.all(types == vtk.VTK_LINE), path, "cells that are not VTK_LINE")
    else:
        cells = out.GetLines()
    conn = vtk_to_numpy(cells.GetConnectivityArray())
    offsets = vtk_to_numpy(cells.GetOffsetsArray())
    check(np.array_equal(offsets, 2 * np.arange(len(offsets))), path, "a line that is not two nodes")
    lines = conn.reshape(-1, 2)
    t = out.GetFieldData().GetArray("TIME")
    check(t is not None and t.GetNumberOfTuples() == 1, path, "no field data TIME of one value")
    pd = out.GetPointData()
    arrays = {}
    for name in ARRAYS:
        a = pd.GetArray(name)
        check(a is not None, path, f"vtk finds no point data `{name}`")
        arrays[name] = vtk_to_numpy(a)
    return points, lines, t.GetValue(0), arrays


def check_frame(path, time, frame, first):
    """The checks of one frame read by vtk against the series and frame 0."""
    points, lines, t, arrays = frame
    check(t == time, path, f"TIME {t!r} is not the series' {time!r}")
    n = len(points)
    if first is not None:
        check(n == len(first[0]), path, f"{n} nodes, frame 0 has {len(first[0])}")
        check(len(lines) <= len(first[1]), path, f"{len(lines)} lines, more than frame 0's {len(first[1])}")
    check(np.all(np.isfinite(points)), path, "a point that is not finite")
    check(np.all((lines[:, 0] < lines[:, 1]) & (lines[:, 0] >= 0) & (lines[:, 1] < n)), path,
          "a line that is not i < j in range")
    for name, comps in ARRAYS.items():
        a = arrays[name]
        shape = (n, comps) if comps > 1 else (n,)
        check(a.shape == shape, path, f"`{name}` of shape {a.shape}, not {shape}")
        check(np.all(np.isfinite(a)), path, f"`{name}` holds a value that is not finite")
    d = arrays["damage"]
    check(np.all((d >= 0) & (d <= 1)), path, "damage outside [0, 1]")
    sed = arrays["strain_energy_density"]
    log = np.log10(np.maximum(sed, 1e-30))
    check(np.allclose(arrays["log10_strain_energy_density"], log, rtol=0, atol=1e-12), path,
          "log10_strain_energy_density is not log10(strain_energy_density)")
    if first is not None:
        ref, ref0 = points - arrays["displacement"], first[0] - first[3]["displacement"]
        scale = max(1.0, float(np.abs(ref0).max()))
        check(np.abs(ref - ref0).max() <= 1e-9 * scale, path, "points − displacement moved from frame 0's")


def check_pyvista(path, frame):
    """PyVista reads the frame as vtk does."""
    try:
        import pyvista
    except ImportError:
        return False
    m = pyvista.read(str(path))
    points, lines, t, arrays = frame
    check(np.array_equal(np.asarray(m.points), points), path, "PyVista's points differ")
    check(m.n_cells == len(lines), path, f"PyVista reads {m.n_cells} cells, vtk {len(lines)} lines")
    check(float(m.field_data["TIME"][0]) == t, path, "PyVista's TIME differs")
    for name in ARRAYS:
        check(np.array_equal(np.asarray(m.point_data[name]), arrays[name]), path,
              f"PyVista's `{name}` differs")
    return True


def check_meshio(path, frame):
    """meshio reads a .vtu frame as vtk does."""
    import meshio

    m = meshio.read(str(path))
    points, lines, t, arrays = frame
    check(np.array_equal(m.points, points), path, "meshio's points differ")
    check(np.array_equal(m.cells_dict["line"], lines), path, "meshio's line cells differ")
    check(float(m.field_data["TIME"][0]) == t, path, "meshio's TIME differs")
    for name in ARRAYS:
        check(np.array_equal(m.point_data[name], arrays[name]), path, f"meshio's `{name}` differs")


def check_run(run):
    """Every check of one run directory; returns what was read."""
    series, ext, listed = read_series(run)
    frames, readers = [], {"vtk"}
    for name, time, step in listed:
        path = run / name
        frame = vtk_read(path)
        check_frame(path, time, frame, frames[0] if frames else None)
        if check_pyvista(path, frame):
            readers.add("pyvista")
        if ext == "vtu":
            check_meshio(path, frame)
            readers.add("meshio")
        frames.append(frame)
    first = frames[0]
    print(
        f"ok: {run}: {len(frames)} frames at t = {[t for _, t, _ in listed]} ns "
        f"(steps {[s for _, _, s in listed]}), {len(first[0])} nodes, "
        f"{len(first[1])} lines at t = 0, {len(frames[-1][1])} at the end; "
        f"{series.name} read by {', '.join(sorted(readers))}"
    )
    return listed, frames


def main(argv):
    if len(argv) < 2:
        print(__doc__, file=sys.stderr)
        return 2
    runs = [(pathlib.Path(a), check_run(pathlib.Path(a))) for a in argv[1:]]
    (run0, (listed0, frames0)) = runs[0]
    for run, (listed, frames) in runs[1:]:
        same_times = [(t, s) for _, t, s in listed] == [(t, s) for _, t, s in listed0]
        check(same_times, run, f"its frames' steps and times are not those of {run0}")
        for k, (a, b) in enumerate(zip(frames0, frames)):
            same = (np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1]) and a[2] == b[2]
                    and all(np.array_equal(a[3][n], b[3][n]) for n in ARRAYS))
            check(same, run, f"frame {k} differs from {run0}'s")
    if len(runs) > 1:
        print(f"ok: the {len(runs)} runs hold the same frames bit for bit")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
