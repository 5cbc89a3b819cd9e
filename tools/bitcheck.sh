#!/usr/bin/env bash
# Bit-identity check of a refactoring: short runs of every shipped scene,
# compared byte for byte (energy.csv, dump.lammpstrj, frame VTKs,
# summary.json's neighbor builds) against a baseline made by the same
# script from the unchanged code.
#
#   tools/bitcheck.sh base  [DIR]   # record the baseline (default /tmp/base)
#   tools/bitcheck.sh check [DIR]   # rerun and compare (default /tmp/base)
#
# Uses target/release/perinet (build it first). Besides one run per scene
# (energy rows every 10 steps, a dump frame every 50, a VTK frame mid-run),
# it runs two vdW scenes (adaptive time step) on one thread, to be compared
# with their two-thread runs, and stopped half-way then resumed from the
# checkpoint; then `perinet validate` (every LAMMPS validation case against
# its committed reference), whose perinet files and metric values must be
# byte-identical too.
set -euo pipefail
mode=${1:?base or check}
base=${2:-/tmp/base}
bin=${PERINET_BIN:-target/release/perinet}
case $mode in
base) out=$base ;;
check) out=${base}_check ;;
*) echo "usage: $0 base|check [DIR]" >&2; exit 2 ;;
esac
rm -rf "$out"
mkdir -p "$out"

# scene steps frame_ns (steps: 300 for bond-only scenes; contact/vdW scenes
# run until their lists have been rebuilt at least twice)
scenes=(
  "membrane 300 0.2"
  "composite 300 0.02"
  "block41 300 0.08"
  "test1_stretch 300 0.09"
  "test1_stretch_vdw 300 0.06"
  "test2_shear 300 0.09"
  "test2_shear_vdw 300 0.06"
  "test3_pullout 900 0.02"
  "test3_pullout_vdw 450 0.008"
)
# --accept-untrusted: the bits are compared, not the ledger's verdict
# (block41's 300 steps with a row every 10 reach a residual of 1.08 %).
common=(--quiet --accept-untrusted --set run.energy_every=10 --set run.dump_every=50)
for line in "${scenes[@]}"; do
  read -r s n f <<<"$line"
  "$bin" run "scenes/$s.toml" --out "$out/$s" --steps "$n" "${common[@]}" \
    --set "run.frames_ns=[$f]" --threads 2
done
# One thread (must equal two threads) and a resumed run.
for s in test1_stretch_vdw test2_shear_vdw; do
  "$bin" run "scenes/$s.toml" --out "$out/${s}_t1" --steps 300 "${common[@]}" \
    --set "run.frames_ns=[0.06]" --threads 1
  "$bin" run "scenes/$s.toml" --out "$out/${s}_resumed" --steps 150 "${common[@]}" \
    --set "run.frames_ns=[0.06]" --set run.checkpoint_every=100 --threads 2
  "$bin" run --resume "$out/${s}_resumed" --steps 300 --quiet --accept-untrusted --threads 2
done

# The validation cases (lammps_inputs/, against the committed LAMMPS
# references): perinet's side of every case, and the report's metrics.
"$bin" validate --out "$out/validate" >"$out/validate.log"

# Neighbor builds of each run (summary.json's other fields hold wall times).
for d in "$out"/*/; do
  [[ -e $d/summary.json ]] || continue
  python3 -c "import json,sys;print(json.load(open(sys.argv[1]))['neighbor_builds'])" \
    "$d/summary.json" >"$d/neighbor_builds.txt"
done

status=0
if [[ $mode == check ]]; then
  for d in "$base"/*/; do
    name=$(basename "$d")
    [[ $name == validate ]] && continue
    for f in "$d"/energy.csv "$d"/dump.lammpstrj "$d"/frame_*.vtk "$d"/neighbor_builds.txt "$d"/checkpoint.bin; do
      [[ -e $f ]] || continue
      g="$out/$name/$(basename "$f")"
      if ! cmp -s "$f" "$g"; then
        echo "DIFFER: $name/$(basename "$f")"
        status=1
      fi
    done
  done
  # Validation: every file perinet wrote per case (summary.json holds wall
  # times; the lock file is empty), and each case's metric value.
  nval=0
  while IFS= read -r f; do
    rel=${f#"$base/validate/"}
    nval=$((nval + 1))
    g="$out/validate/$rel"
    case $f in
    */scene.toml)
      # An imported case's scene names its data file by the output path.
      cmp -s <(sed 's#"/[^"]*/validate/#"DIR/validate/#g' "$f") <(sed 's#"/[^"]*/validate/#"DIR/validate/#g' "$g") || { echo "DIFFER: validate/$rel"; status=1; }
      continue ;;
    */checkpoint.bin)
      # The checkpoint holds the scene text, and so that path: compared
      # where the scene names no output path.
      grep -q '/validate/' "${f%/*}/scene.toml" && continue ;;
    esac
    cmp -s "$f" "$g" || { echo "DIFFER: validate/$rel"; status=1; }
  done < <(find "$base/validate" -path '*/perinet/*' -type f ! -name summary.json ! -name .perinet.lock -o -path '*/import/*' -type f)
  [[ $nval -gt 0 ]] || { echo "bitcheck: no validation files in $base/validate"; status=1; }
  python3 - "$base/validate/report.json" "$out/validate/report.json" <<'PY' || status=1
import json, sys
a, b = (json.load(open(p))["cases"] for p in sys.argv[1:])
ka = [(c["name"], c["metric"], repr(c["value"]), c["passed"]) for c in a]
kb = [(c["name"], c["metric"], repr(c["value"]), c["passed"]) for c in b]
if not ka or ka != kb:
    print("DIFFER: validate/report.json:", [x for x in ka if x not in kb][:3] or "no cases")
    sys.exit(1)
print(f"validate: {len(ka)} case metrics identical")
PY
  # One thread equals two threads.
  for s in test1_stretch_vdw test2_shear_vdw; do
    for f in energy.csv dump.lammpstrj; do
      cmp -s "$out/$s/$f" "$out/${s}_t1/$f" || { echo "THREADS DIFFER: $s/$f"; status=1; }
    done
  done
  [[ $status == 0 ]] && echo "bitcheck: all $(ls -d "$base"/*/ | wc -l) runs byte-identical to $base, with $nval validation files"
else
  echo "baseline in $base"
fi
exit $status
