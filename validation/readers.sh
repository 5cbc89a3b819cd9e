#!/usr/bin/env bash
# Prints the Python of the third-party readers' checks: $PERINET_READERS_PY
# if set, otherwise the virtual environment .venv-readers/ at the
# repository root (ignored by git), installed on first use with the pinned
# readers perinet's outputs are checked with: vtk, meshio and PyVista (the
# VTK frames and series, validation/readers/check_frames.py), pandas and
# MDAnalysis (energy.csv, units.json, the dump), and ovito when its wheel
# installs on this machine (it is skipped, with a note, when not).
# Used by .ci/run. Measured here (2 cores, PyPI over the network): vtk,
# meshio, PyVista 29 s and 0.8 GB; with pandas, MDAnalysis and ovito
# about 4.5 min and 1.6 GB in all.
set -euo pipefail
cd "$(dirname "$0")/.."
if [ -n "${PERINET_READERS_PY:-}" ]; then
  echo "$PERINET_READERS_PY"
  exit 0
fi
py=.venv-readers/bin/python
if [ ! -x "$py" ] || ! "$py" -c 'import vtk, meshio, pyvista, pandas, MDAnalysis' 2>/dev/null; then
  echo "== installing the readers (vtk, meshio, pyvista, pandas, MDAnalysis) into .venv-readers" >&2
  python3 -m venv .venv-readers
  .venv-readers/bin/pip install --quiet \
    'vtk==9.7.2' 'meshio==5.3.5' 'pyvista==0.49.3' 'pandas==3.1.2' 'MDAnalysis==2.11.0' >&2
  if ! .venv-readers/bin/pip install --quiet 'ovito==3.17.2' >&2; then
    echo "== the ovito wheel does not install here: its checks are skipped" >&2
  fi
fi
echo "$PWD/$py"
