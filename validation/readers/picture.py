#!/usr/bin/env python3
"""Renders a perinet run's last VTK frame with PyVista, off-screen, to a PNG.

    python picture.py RUN_DIR OUT.png [--array NAME] [--size WxH]
                      [--tilt DEG] [--label TEXT]

Reads the newest `frame_NNNN.vtk` (or `.vtp`, `.vtu`) of RUN_DIR with
PyVista and draws its lines (the intact bonds) as tubes coloured by the
point array NAME (default `log10_strain_energy_density`; `damage` also
has a labelled unit), seen from +z (the membrane's plane is xy), with a
title giving the frame's time and a labelled scalar bar. The time comes
from the frame's title line `perinet frame step N t = T ns`, else its
field data TIME, else the newest row of RUN_DIR/energy.csv.

Off-screen: with no DISPLAY, the vtk 9.7.2 wheel renders through EGL (Debian
packages libegl1 and libegl-mesa0, with Mesa's libgl1-mesa-dri); this
script asks for the EGL window directly so that VTK does not first try,
and warn about, an X server. Exits 1 with a message if the frame, its
lines, the array or the time are missing, or if the picture comes out blank.
"""

import argparse
import csv
import os
import pathlib
import re
import sys

if not os.environ.get("DISPLAY"):
    os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")

import numpy as np  # noqa: E402
import pyvista as pv  # noqa: E402

FRAME = re.compile(r"^frame_(\d{4,})\.(vtk|vtp|vtu)$")
TITLE = re.compile(r"^perinet frame step (\d+) t = (\S+) ns\s*$")
LABELS = {
    "log10_strain_energy_density": "log10 strain energy density (GPa)",
    "damage": "damage (broken fraction of bonds)",
}
FLOOR = -29.0  # perinet floors log10_strain_energy_density at 1e-30


def fail(message):
    print(f"picture: {message}", file=sys.stderr)
    sys.exit(1)


def last_frame(run):
    frames = sorted(
        (int(m.group(1)), p)
        for p in run.iterdir()
        if (m := FRAME.match(p.name))
    )
    if not frames:
        fail(f"{run}: no frame_NNNN.vtk (or .vtp, .vtu) in the run directory")
    return frames[-1][1]


def frame_time(frame, mesh, run):
    """(step or None, t in ns, where t came from)."""
    if frame.suffix == ".vtk":
        with open(frame, "rb") as f:
            f.readline()
            title = f.readline().decode("utf-8", "replace").strip()
        if m := TITLE.match(title):
            return int(m.group(1)), float(m.group(2)), "frame title"
    if "TIME" in mesh.field_data:
        return None, float(np.ravel(mesh.field_data["TIME"])[0]), "TIME"
    energy = run / "energy.csv"
    if energy.is_file():
        with open(energy, newline="") as f:
            rows = list(csv.DictReader(f))
        if rows and "time" in rows[-1]:
            return int(rows[-1]["step"]), float(rows[-1]["time"]), "energy.csv"
    fail(f"{frame}: no time in its title line or TIME, and no {energy}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("run", type=pathlib.Path, help="a perinet run directory")
    ap.add_argument("out", type=pathlib.Path, help="the PNG to write")
    ap.add_argument("--array", default="log10_strain_energy_density")
    ap.add_argument("--size", default="1200x800", help="WxH in pixels")
    ap.add_argument("--label", default="paper Test 1",
                    help="what the run is, for the title")
    ap.add_argument("--tilt", type=float, default=0.0,
                    help="degrees the view from +z is tilted about x")
    args = ap.parse_args()
    width, height = (int(v) for v in args.size.lower().split("x"))

    if not args.run.is_dir():
        fail(f"{args.run}: not a directory")
    frame = last_frame(args.run)
    try:
        mesh = pv.read(frame)
    except Exception as e:  # noqa: BLE001 - any reader error is fatal
        fail(f"{frame}: PyVista cannot read it: {e}")
    if mesh.n_points == 0:
        fail(f"{frame}: no points")
    if args.array not in mesh.point_data:
        fail(f"{frame}: no point array {args.array!r} "
             f"(has {', '.join(mesh.point_data.keys()) or 'none'})")
    step, t, source = frame_time(frame, mesh, args.run)

    # The bonds: the frame's lines (legacy/vtp) or line cells (vtu).
    bonds = mesh if isinstance(mesh, pv.PolyData) else mesh.extract_surface()
    if bonds.n_lines == 0:
        fail(f"{frame}: no lines (intact bonds) to draw")
    # Keep only the bonded nodes (drops fragments flung off with no bonds).
    bonds = bonds.clean(point_merging=False, lines_to_points=False,
                        polys_to_lines=False, strips_to_polys=False)
    values = bonds.point_data[args.array]
    if not np.all(np.isfinite(values)):
        fail(f"{frame}: {args.array} has non-finite values")

    # Colour range: the bonded nodes' values from 2% to 99.8%, those below
    # 1e-10 GPa (unstrained: the grips, floored at 1e-30) left out; values
    # outside the range take the end colours.
    live = values[values > -10.0] if args.array.startswith("log10") \
        else values
    if live.size == 0:
        fail(f"{frame}: {args.array} is below 1e-10 at every bonded node")
    lo, hi = np.percentile(live, [2, 99.8])
    if args.array == "damage":
        lo, hi = 0.0, 1.0
    if hi <= lo:
        hi = lo + 1.0

    # Tubes a fifth of the bonds' median length thick.
    pts = bonds.points
    c = bonds.lines.reshape(-1, 3)[:, 1:]
    spacing = float(np.median(np.linalg.norm(pts[c[:, 0]] - pts[c[:, 1]],
                                             axis=1)))
    tubes = bonds.tube(radius=0.2 * spacing, n_sides=8)

    pl = pv.Plotter(off_screen=True, window_size=(width, height))
    pl.set_background("white")
    pl.add_mesh(
        tubes,
        scalars=args.array,
        cmap="inferno",
        clim=(lo, hi),
        smooth_shading=True,
        specular=0.2,
        scalar_bar_args=dict(
            title=LABELS.get(args.array, args.array),
            vertical=False,
            position_x=0.25,
            position_y=0.02,
            width=0.5,
            height=0.11,
            title_font_size=20,
            label_font_size=15,
            n_labels=6,
            fmt="%.1f",
            color="black",
        ),
    )
    # Labels under the bar, its title over it: they do not overlap.
    pl.scalar_bar.SetTextPositionToPrecedeScalarBar()
    when = f"t = {t:.2f} ns" + (f" (step {step})" if step is not None else "")
    pl.add_text(f"perinet, {args.label} at {when}, rendered with PyVista",
                position="upper_edge", font_size=13, color="black")
    view = "view from +z" if args.tilt == 0 else \
        f"view from +z tilted {args.tilt:g} deg about x"
    sub = pl.add_text(f"{bonds.n_lines} intact bonds (tubes) of "
                      f"{frame.name}, coloured by {args.array}; {view}"
                      + ("\nvalues below the bar's range (e.g. the unstrained"
                         " grips) are black" if args.array.startswith("log10")
                         else ""),
                      position=(0.5 * width, 0.875 * height),
                      font_size=10, color="#333333")
    sub.GetTextProperty().SetJustificationToCentered()

    # Look down z (tilted about x by --tilt) at the bonded nodes, 0.5% to
    # 99.5% of them (a few broken fibers' pieces fly far off, out of view); the picture's
    # free area is between the title (top 16%) and the bar (bottom 16%).
    lo_xyz = np.percentile(bonds.points, 0.5, axis=0)
    hi_xyz = np.percentile(bonds.points, 99.5, axis=0)
    centre = (lo_xyz + hi_xyz) / 2
    span_x = hi_xyz[0] - lo_xyz[0]
    theta = np.radians(args.tilt)
    span_y = abs(np.cos(theta)) * (hi_xyz[1] - lo_xyz[1]) \
        + abs(np.sin(theta)) * (hi_xyz[2] - lo_xyz[2])
    free_w, free_h, free_mid = 0.96, 0.68, 0.16 + 0.68 / 2
    scale = 0.5 * max(span_y / free_h, span_x / free_w * height / width)
    up = np.array([0.0, np.cos(theta), np.sin(theta)])
    towards = np.array([0.0, -np.sin(theta), np.cos(theta)])
    focal = centre - up * (free_mid - 0.5) * 2 * scale
    dist = 10 * max(span_x, span_y)
    pl.enable_parallel_projection()
    pl.camera.focal_point = focal
    pl.camera.position = focal + towards * dist
    pl.camera.up = up
    pl.camera.parallel_scale = 1.02 * scale
    pl.camera.clipping_range = (1.0, 2 * dist)

    args.out.parent.mkdir(parents=True, exist_ok=True)
    image = pl.screenshot(str(args.out), return_img=True)
    pl.close()
    if image is None or np.ptp(image) == 0:
        fail(f"{args.out}: the rendering is blank (is off-screen GL working?)")
    print(f"picture: {args.out} ({args.out.stat().st_size} bytes) from "
          f"{frame}, t = {t} ns from the {source}, {args.array} in "
          f"[{lo:.3g}, {hi:.3g}]")


if __name__ == "__main__":
    main()
