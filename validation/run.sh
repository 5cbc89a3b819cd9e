#!/usr/bin/env bash
# Runs every validation case against live LAMMPS and refreshes the report
# under validation/ (REPORT.md, report.json, plots). LAMMPS is $PERINET_LMP
# if set, otherwise the pinned PyPI wheel installed into .venv-lammps/ here
# (ignored by git). Fails if a case fails or a live LAMMPS run does not
# reproduce its committed reference dump (validation/reference/).
set -euo pipefail
cd "$(dirname "$0")/.."
LMP="${PERINET_LMP:-}"
if [ -z "$LMP" ]; then
  if [ ! -x .venv-lammps/bin/lmp ]; then
    echo "== installing LAMMPS (PyPI lammps[mpi]==2025.7.22.4.0) into .venv-lammps"
    python3 -m venv .venv-lammps
    .venv-lammps/bin/pip install --quiet 'lammps[mpi]==2025.7.22.4.0'
  fi
  LMP="$PWD/.venv-lammps/bin/lmp"
fi
cargo build --release --quiet
out=target/validation
rm -rf "$out"
./target/release/perinet validate --out "$out" --lmp "$LMP"
cp "$out"/REPORT.md "$out"/report.json "$out"/plot_*.png validation/
echo "== report: validation/REPORT.md"
