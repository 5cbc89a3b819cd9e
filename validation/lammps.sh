#!/usr/bin/env bash
# Prints the LAMMPS executable of the validation and of the live tests:
# $PERINET_LMP if set, otherwise the pinned PyPI wheel in .venv-lammps/ at
# the repository root (ignored by git), installed on first use. Used by
# validation/run.sh and .ci/run (which exports it as PERINET_LMP before
# `cargo test --release`, so that tests/lammps_live.rs runs LAMMPS).
set -euo pipefail
cd "$(dirname "$0")/.."
if [ -n "${PERINET_LMP:-}" ]; then
  echo "$PERINET_LMP"
  exit 0
fi
if [ ! -x .venv-lammps/bin/lmp ]; then
  echo "== installing LAMMPS (PyPI lammps[mpi]==2025.7.22.4.0) into .venv-lammps" >&2
  python3 -m venv .venv-lammps
  .venv-lammps/bin/pip install --quiet 'lammps[mpi]==2025.7.22.4.0' >&2
fi
echo "$PWD/.venv-lammps/bin/lmp"
