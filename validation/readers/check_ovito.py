#!/usr/bin/env python3
"""Reads a perinet run directory with OVITO (the `ovito` Python module).

    python validation/readers/check_ovito.py RUN_DIR

Loads RUN_DIR/network.data (atom_style bond), then RUN_DIR/dump.lammpstrj
as its trajectory (OVITO's Load trajectory modifier), and checks against
the files' own text (parsed here without OVITO) and summary.json:

- the data file: as many particles as summary.json's `nodes`, as many
  bonds as its `bonds`, the identifiers, molecule ids and types the file
  lists, and the bonds' topology;
- the trajectory: as many frames as the dump has `ITEM: TIMESTEP`, each
  frame's `Timestep` the dump's step, the bonds kept on every frame, the
  identifiers of every frame, and the last frame's positions;
- the time: when the dump has `ITEM: TIME`, OVITO's `Time` of every frame
  must be that value, the times must not decrease, the last one must be
  summary.json's `time_ns` (in the dump's units, units.json
  `lammps_units`), and a frame whose step has an energy.csv row (or an
  entry in frames.vtk.series) must have its time. Without `ITEM: TIME`
  the time check is reported as not run.

Exits 1 on the first failed check (naming it), 0 when all passed.
"""

import csv
import json
import os
import sys

# ns per time unit of each LAMMPS system (LAMMPS manual, `units`).
NS_PER_TIME_UNIT = {"si": 1e9, "cgs": 1e9, "micro": 1e3, "nano": 1.0, "metal": 1e-3, "real": 1e-6}


def fail(msg):
    print(f"check_ovito: FAILED: {msg}")
    sys.exit(1)


def ok(msg):
    print(f"check_ovito: ok: {msg}")


def close(a, b, rel=1e-12):
    return abs(a - b) <= rel * max(abs(a), abs(b), 1e-300)


def parse_data(path):
    """The atoms (id, mol, type) and bonds (type, a, b) of a bond data file."""
    atoms, bonds, section = [], [], None
    with open(path) as f:
        next(f)
        for line in f:
            s = line.split("#")[0].strip()
            if not s:
                continue
            w = s.split()
            if len(w) == 1 and w[0][0].isupper():
                section = w[0]
                continue
            if section == "Atoms":
                atoms.append((int(w[0]), int(w[1]), int(w[2])))
            elif section == "Bonds":
                bonds.append((int(w[1]), int(w[2]), int(w[3])))
    return atoms, bonds


def parse_dump(path):
    """Per frame: step, time (or None), and the last frame's rows by id."""
    frames, last_rows, time = [], {}, None
    with open(path) as f:
        lines = iter(f)
        for line in lines:
            item = line.strip()
            if item == "ITEM: TIME":
                time = float(next(lines))
            elif item == "ITEM: TIMESTEP":
                frames.append({"step": int(next(lines)), "time": time})
                time = None
            elif item == "ITEM: NUMBER OF ATOMS":
                frames[-1]["atoms"] = int(next(lines))
            elif item.startswith("ITEM: ATOMS"):
                cols = item.split()[2:]
                last_rows = {}
                for _ in range(frames[-1]["atoms"]):
                    r = dict(zip(cols, next(lines).split()))
                    last_rows[int(r["id"])] = r
    return frames, last_rows


def known_times(run):
    """Times (ns) by step from energy.csv and, if present, frames.vtk.series."""
    times = {}
    with open(os.path.join(run, "energy.csv")) as f:
        for row in csv.DictReader(f):
            times[int(row["step"])] = float(row["time"])
    series = os.path.join(run, "frames.vtk.series")
    if os.path.isfile(series):
        for e in json.load(open(series))["files"]:
            if "step" in e:
                times[int(e["step"])] = float(e["time"])
    return times


def check_data(run, summary):
    from ovito.io import import_file

    pipeline = import_file(os.path.join(run, "network.data"), atom_style="bond")
    data = pipeline.compute()
    atoms, bonds = parse_data(os.path.join(run, "network.data"))
    p = data.particles
    if p.count != summary["nodes"] or p.count != len(atoms):
        fail(f"network.data: OVITO reads {p.count} particles, summary.json has {summary['nodes']} nodes, the file {len(atoms)}")
    if p.bonds is None or p.bonds.count != summary["bonds"] or p.bonds.count != len(bonds):
        got = None if p.bonds is None else p.bonds.count
        fail(f"network.data: OVITO reads {got} bonds, summary.json has {summary['bonds']}, the file {len(bonds)}")
    ids = [int(x) for x in p.identifiers]
    if ids != [a[0] for a in atoms]:
        fail("network.data: OVITO's particle identifiers are not the file's")
    mol = [int(x) for x in p["Molecule Identifier"]]
    if mol != [a[1] for a in atoms]:
        fail("network.data: OVITO's molecule identifiers are not the file's molecule ids")
    if [int(x) for x in p.particle_types] != [a[2] for a in atoms]:
        fail("network.data: OVITO's particle types are not the file's atom types")
    index = {i: k for k, i in enumerate(ids)}
    want = sorted((index[a], index[b]) for _, a, b in bonds)
    got = sorted(tuple(sorted(map(int, t))) for t in p.bonds.topology)
    if got != want:
        fail("network.data: OVITO's bond topology is not the file's Bonds section")
    if [int(x) for x in p.bonds.bond_types] != [t for t, _, _ in bonds]:
        fail("network.data: OVITO's bond types are not the file's")
    ok(f"network.data: {p.count} particles, {p.bonds.count} bonds, {len(set(mol))} molecules (fiber + 1), types and topology as the file")
    return pipeline


def check_trajectory(run, pipeline, summary):
    from ovito.modifiers import LoadTrajectoryModifier

    dump = os.path.join(run, "dump.lammpstrj")
    frames, last_rows = parse_dump(dump)
    mod = LoadTrajectoryModifier()
    mod.source.load(dump)
    pipeline.modifiers.append(mod)
    n = mod.source.num_frames
    if n != len(frames) or n == 0:
        fail(f"dump.lammpstrj: OVITO finds {n} frames, the dump has {len(frames)} ITEM: TIMESTEP")
    times = []
    for k, fr in enumerate(frames):
        data = pipeline.compute(k)
        if data.attributes.get("Timestep") != fr["step"]:
            fail(f"dump frame {k}: OVITO's Timestep {data.attributes.get('Timestep')}, the dump's {fr['step']}")
        if data.particles.bonds is None or data.particles.bonds.count != summary["bonds"]:
            fail(f"dump frame {k}: the bonds of network.data are not kept on the trajectory")
        if sorted(int(x) for x in data.particles.identifiers) != list(range(1, summary["nodes"] + 1)):
            fail(f"dump frame {k}: the identifiers are not 1..{summary['nodes']}")
        times.append(data.attributes.get("Time"))
    ids = list(data.particles.identifiers)
    pos = data.particles.positions
    for i in (ids[0], ids[len(ids) // 2], ids[-1]):
        k = ids.index(i)
        want = [float(last_rows[int(i)][c]) for c in ("x", "y", "z")]
        if any(not close(float(pos[k][j]), want[j]) for j in range(3)):
            fail(f"dump last frame: OVITO's position of atom {i} {list(pos[k])}, the dump's {want}")
    ok(f"dump.lammpstrj: {n} frames, steps {frames[0]['step']}..{frames[-1]['step']}, bonds kept, positions as the dump")
    return frames, times


def check_times(run, frames, times, summary, units):
    if all(fr["time"] is None for fr in frames):
        print("check_ovito: not run: the time check (dump.lammpstrj has no ITEM: TIME)")
        return
    ns = NS_PER_TIME_UNIT[units.get("lammps_units", "nano")]
    known = known_times(run)
    compared = 0
    for k, (fr, t) in enumerate(zip(frames, times)):
        if fr["time"] is None or t is None:
            fail(f"dump frame {k} (step {fr['step']}): ITEM: TIME {fr['time']}, OVITO's Time {t}: every frame must have one")
        if not close(t, fr["time"]):
            fail(f"dump frame {k}: OVITO's Time {t}, the dump's ITEM: TIME {fr['time']}")
        if k > 0 and t < times[k - 1]:
            fail(f"dump frame {k}: time {t} before the frame before's {times[k - 1]}")
        if fr["step"] in known:
            compared += 1
            if not close(t * ns, known[fr["step"]], 1e-9):
                fail(f"dump frame {k} (step {fr['step']}): time {t * ns} ns, energy.csv/series {known[fr['step']]} ns")
    if not close(times[-1] * ns, summary["time_ns"], 1e-9) or frames[-1]["step"] != summary["steps"]:
        fail(f"dump last frame: step {frames[-1]['step']} time {times[-1] * ns} ns, summary.json: step {summary['steps']} time {summary['time_ns']} ns")
    ok(f"time: every frame's Time is its ITEM: TIME, non-decreasing, {compared} frames at the energy.csv/series times, the last at summary.json's time_ns")


def main():
    if len(sys.argv) != 2:
        print(__doc__)
        sys.exit(2)
    run = sys.argv[1]
    import ovito

    print(f"check_ovito: OVITO {ovito.version_string}, run {run}")
    summary = json.load(open(os.path.join(run, "summary.json")))
    units = json.load(open(os.path.join(run, "units.json")))
    pipeline = check_data(run, summary)
    frames, times = check_trajectory(run, pipeline, summary)
    check_times(run, frames, times, summary, units)


if __name__ == "__main__":
    main()
