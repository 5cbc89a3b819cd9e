#!/usr/bin/env bash
# Runs every validation case against live LAMMPS and refreshes the report
# under validation/ (REPORT.md, report.json, plots). LAMMPS is $PERINET_LMP
# if set, otherwise the pinned PyPI wheel (validation/lammps.sh installs it
# into .venv-lammps/ here, ignored by git). Fails if a case fails or a live
# LAMMPS run does not reproduce its committed reference dump
# (validation/reference/). Extra arguments go to `perinet validate`:
# `bash validation/run.sh --update-references` first regenerates the
# exported decks and the committed references, then validates.
set -euo pipefail
cd "$(dirname "$0")/.."
LMP="$(bash validation/lammps.sh)"
cargo build --release --quiet
out=target/validation
rm -rf "$out"
./target/release/perinet validate --out "$out" --lmp "$LMP" "$@"
cp "$out"/REPORT.md "$out"/report.json "$out"/plot_*.png validation/
echo "== report: validation/REPORT.md"
