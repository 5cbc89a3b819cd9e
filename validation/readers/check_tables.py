#!/usr/bin/env python3
"""Reads a perinet run directory's tables with pandas and its dump with
MDAnalysis.

    python validation/readers/check_tables.py RUN_DIR

- pandas: energy.csv is read with pandas; every column must have a unit
  in units.json (and units.json no column energy.csv lacks), every value
  a finite number, `step` increasing and `time` (ns) increasing; every
  field of summary.json must have an entry in units.json and no entry be
  extra; the last row's step and time are summary.json's `steps` and
  `time_ns` when the run completed.
- MDAnalysis: dump.lammpstrj is read as a LAMMPSDUMP trajectory: as many
  frames as the dump has `ITEM: TIMESTEP`, the same steps, as many atoms
  as summary.json's `nodes`. MDAnalysis gives each frame the time step ·
  dt (it reads no time from the dump): with dt = summary.json's `dt`, the
  times are checked against energy.csv's at the steps it has when the run's
  time step is fixed (`dt_min` = `dt_max`); under the adaptive step the
  largest error of step · dt is reported, not checked. A dump holding
  `ITEM: TIME` (LAMMPS `dump_modify time yes`) is one MDAnalysis 2.11
  cannot read (its reader takes the line after a frame's first for the
  step): that is reported as a failure; a scene with `run.dump_time =
  false` writes its dump without the item, for MDAnalysis.

Exits 1 on the first failed check (naming it), 0 when all passed.
"""

import json
import math
import os
import sys
import warnings


def fail(msg):
    print(f"check_tables: FAILED: {msg}")
    sys.exit(1)


def ok(msg):
    print(f"check_tables: ok: {msg}")


def close(a, b, rel):
    return abs(a - b) <= rel * max(abs(a), abs(b), 1e-300)


def check_energy(run, units, summary):
    import pandas as pd

    e = pd.read_csv(os.path.join(run, "energy.csv"))
    table = units.get("energy.csv")
    if not isinstance(table, dict):
        fail("units.json has no energy.csv object")
    missing = [c for c in e.columns if not isinstance(table.get(c), str)]
    extra = [c for c in table if c not in e.columns]
    if missing or extra:
        fail(f"energy.csv columns without a unit: {missing}; units.json entries energy.csv lacks: {extra}")
    if len(e) == 0 or not all(pd.api.types.is_numeric_dtype(e[c]) for c in e.columns):
        fail("energy.csv: no rows, or a column that is not numeric")
    if not e.map(lambda x: math.isfinite(x)).all().all():
        fail("energy.csv: a value is not finite")
    if not (e["step"].diff().dropna() > 0).all() or not (e["time"].diff().dropna() > 0).all():
        fail("energy.csv: step or time does not increase")
    if table["time"] != "ns" or table["kinetic"] != "aJ":
        fail(f"units.json: time in {table['time']}, kinetic in {table['kinetic']} (want ns, aJ)")
    if summary["status"] == "completed":
        last = e.iloc[-1]
        if int(last["step"]) != summary["steps"] or last["time"] != summary["time_ns"]:
            fail(f"energy.csv's last row step {last['step']} time {last['time']}, summary.json {summary['steps']} {summary['time_ns']}")
    by_unit = {}
    for c in e.columns:
        by_unit.setdefault(table[c], []).append(c)
    ok(f"energy.csv (pandas): {len(e)} rows, {len(e.columns)} columns, each with a unit: " + "; ".join(f"{u}: {len(cs)}" for u, cs in by_unit.items()))
    return e


def check_summary(units, summary):
    table = units.get("summary.json")
    if not isinstance(table, dict):
        fail("units.json has no summary.json object")
    missing = [k for k in summary if k not in table]
    extra = [k for k in table if k not in summary]
    if missing or extra:
        fail(f"summary.json fields without an entry: {missing}; units.json entries summary.json lacks: {extra}")
    ok(f"summary.json: {len(summary)} fields, each with an entry in units.json")


def dump_steps(path):
    steps, has_time = [], False
    with open(path) as f:
        lines = iter(f)
        for line in lines:
            s = line.strip()
            if s == "ITEM: TIMESTEP":
                steps.append(int(next(lines)))
            elif s == "ITEM: TIME":
                has_time = True
    return steps, has_time


def check_mdanalysis(run, summary, energy):
    import MDAnalysis as mda

    dump = os.path.join(run, "dump.lammpstrj")
    steps, has_time = dump_steps(dump)
    if not steps:
        fail("dump.lammpstrj has no frame")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            u = mda.Universe(dump, format="LAMMPSDUMP", dt=summary["dt"])
    except Exception as exc:  # MDAnalysis raises several types
        why = " (the dump has ITEM: TIME, which MDAnalysis's DumpReader does not read: run the scene with --set run.dump_time=false)" if has_time else ""
        fail(f"MDAnalysis {mda.__version__} cannot read dump.lammpstrj{why}: {type(exc).__name__}: {exc}")
    got = [(int(ts.data["step"]), float(ts.time)) for ts in u.trajectory]
    if [s for s, _ in got] != steps or u.atoms.n_atoms != summary["nodes"]:
        fail(f"MDAnalysis reads steps {[s for s, _ in got]} of {u.atoms.n_atoms} atoms, the dump has {steps} of {summary['nodes']}")
    known = dict(zip(energy["step"].astype(int), energy["time"]))
    pairs = [(t, known[s]) for s, t in got if s in known]
    fixed = summary["dt_min"] == summary["dt_max"]
    worst = max((abs(t - want) for t, want in pairs), default=0.0)
    if fixed:
        if not pairs:
            fail("MDAnalysis: no dump step has an energy.csv row to compare the time with")
        bad = [(t, want) for t, want in pairs if not close(t, want, 1e-9)]
        if bad:
            fail(f"MDAnalysis time step·dt differs from energy.csv's: {bad[:3]}")
        ok(f"dump.lammpstrj (MDAnalysis {mda.__version__}): {len(got)} frames, steps as the dump, time = step·dt at {len(pairs)} energy.csv rows (fixed dt)")
    else:
        ok(f"dump.lammpstrj (MDAnalysis {mda.__version__}): {len(got)} frames, steps as the dump; time not checked: the run's dt is adaptive, and MDAnalysis's step·dt is off by up to {worst:.3e} ns at {len(pairs)} energy.csv rows")


def main():
    if len(sys.argv) != 2:
        print(__doc__)
        sys.exit(2)
    run = sys.argv[1]
    units = json.load(open(os.path.join(run, "units.json")))
    summary = json.load(open(os.path.join(run, "summary.json")))
    energy = check_energy(run, units, summary)
    check_summary(units, summary)
    if os.path.isfile(os.path.join(run, "dump.lammpstrj")):
        check_mdanalysis(run, summary, energy)
    else:
        print("check_tables: not run: MDAnalysis (the run wrote no dump.lammpstrj)")


if __name__ == "__main__":
    main()
