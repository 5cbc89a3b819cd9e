#!/usr/bin/env bash
# The side-by-side of perinet and LAMMPS peri/pmb (issue 15, item 5): the
# same scenes exported to LAMMPS, run by LAMMPS on 1 MPI rank, 2 MPI ranks
# and 1 rank with 2 OpenMP threads, and by perinet on 1 and 2 threads, all
# in one sitting; then writes validation/PERF.md with the machine, the
# versions, the loop times, the ratios, the agreement of the answers and
# the exact commands.
#
#   bash validation/perf.sh                # full runs -> validation/PERF.md
#   (cases: the 41³ block, Test 1 and Test 1 with tabulated vdW as peri/pmb
#   expresses them, and the full Test 1 model as a --bonds bpm deck)
#   bash validation/perf.sh --quick        # a smoke version of a few steps
#                                          # -> target/perf-quick/PERF.md
#   options: --report FILE (where PERF.md goes), --work DIR (run dirs)
#
# LAMMPS is $PERINET_LMP, else the pinned wheel (validation/lammps.sh);
# mpirun is the one next to it (the wheel's venv), else the one on PATH.
# perinet is $PERINET_BIN, else target/release/perinet after `cargo build
# --release`. Times: LAMMPS's `Loop time` of its last `run` (the steps,
# without set-up) against perinet's `wall_seconds` of summary.json (the
# step loop from the first step to the final checkpoint, without reading
# the scene and building the model), so loop against loop; both include
# their dump and thermo output. perinet writes what the deck writes, its
# dump at the check steps, and no VTK frame (run.frame_format = "none";
# the deck writes none), plus its energy rows and final checkpoint. The part of an existing report below the
# line `<!-- end of perf.sh output -->` (the hand-written profile) is kept.
#
# Agreement: every LAMMPS dump is compared with perinet's one-thread dump
# by `perinet compare` at the case's check steps and tolerance, and the
# one- and two-thread perinet dumps must be byte-identical; a row that
# fails either is marked failed (and the script exits with 1).
set -euo pipefail
cd "$(dirname "$0")/.."

quick=0
report=
work=
while [[ $# -gt 0 ]]; do
  case $1 in
  --quick) quick=1 ;;
  --report) report=${2:?--report needs a file}; shift ;;
  --work) work=${2:?--work needs a directory}; shift ;;
  *) echo "usage: $0 [--quick] [--report FILE] [--work DIR]" >&2; exit 2 ;;
  esac
  shift
done
if [[ $quick == 1 ]]; then
  report=${report:-target/perf-quick/PERF.md}
  work=${work:-target/perf-quick}
else
  report=${report:-validation/PERF.md}
  work=${work:-target/perf}
fi

LMP="$(bash validation/lammps.sh)"
MPIRUN="$(dirname "$LMP")/mpirun"
[[ -x $MPIRUN ]] || MPIRUN=mpirun
if [[ -n ${PERINET_BIN:-} ]]; then
  BIN=$PERINET_BIN
else
  cargo build --release --quiet
  BIN=target/release/perinet
fi

# Energy is a check in every run, so every case runs at a step at which
# perinet's energy ledger holds (summary.json residual_ratio <= 0.01; the
# case fails otherwise). The bonds' own steps do not: with them the block
# ends at 1.2e-2 (a time-step error: 8.0e-4 at half the step, 4.6 times
# less), Test 1 at 1.4e-2 after 3,346 breaks, Test 1 with van der Waals at
# 4.9 (unstable) and the bpm Test 1 at 3.2e-2. Each case below says its
# step; the cost of a step does not depend on it, except through the pair
# lists' rebuilds and the bonds that break.

# The Test 1 membrane as LAMMPS expresses it (validation/README.md, "The
# shipped membrane in LAMMPS"): decoupled crossovers, no contact, LAMMPS's
# break rule, at half the bonds' fixed step (1.119e-3 ns: 2,010 steps
# reach 2.25 ns, the first bond breaks at step 1,473, 1,395 break, ledger
# 8.4e-4).
T1BASE="--set bonds.crossover=decoupled --set contact.enabled=false --set run.break_rule=lammps --set run.energy_every=670 --set run.adaptive_dt=false"
T1="$T1BASE --set run.dt_ns=1.1192293149400298e-3"

# Test 1 with van der Waals at 3e-4 ns. The bonds' step (2.24e-3 ns) is
# 2.6 times the stable step with the van der Waals pairs at step 0
# (8.53e-4 ns, summary.json stable_dt_pairs; perinet warns of it), and a
# run at it breaks 18,028 of 23,520 bonds with a ledger residual of 4.9
# times the kinetic energy. At 3e-4 ns (half the adaptive step's start,
# 5.97e-4 ns; the adaptive step falls to 2.1e-4 ns later, on the moving
# fragments' displacement) the 2,010 steps keep the ledger to 9.2e-4 and
# break 2,143 bonds, as the adaptive run does over the same 0.6 ns (2,141).
# The runs agree to 9.2e-8 at step 100 and part (chaos) after: 4.0e-6 at
# step 300, 1.4e-2 at 600.
T1V="$T1BASE --set run.dt_ns=3e-4"

# The 41³ block as the hand-written deck runs it, its pulse (10 nm/ns on
# the layers x = 0, 1, 2 nm; the scene ramps from 10 at x = 0 to 0 at x = 3),
# at half the deck's step 5.7839e-4 ns (perinet's --set run.dt_ns also
# sets the deck's `timestep`, make_deck): 2.89195e-4 ns, ledger 2.6e-3 over
# 400 steps.
B41="--set run.dt_ns=2.89195e-4 --set initial_velocity.from_nm=2.5 --set initial_velocity.to_nm=2.6"

# The full Test 1 as bpm/spring bonds at half its validation step 1.39e-3
# ns: 4,020 steps reach 2.79 ns, through fracture (4,047 bonds break),
# ledger 1.2e-3. At 1.39e-3 ns the run breaks 4,282 bonds and ends at
# 3.2e-2 (a time-step error: 25 times less at half the step).
BPM="--set run.dt_ns=6.95e-4"

# name | scene | deck (a folder of lammps_inputs, or `export` / `export-bpm`:
# the scene exported with the sets, peri/pmb or `--bonds bpm`)
# | perinet --set arguments | steps full/quick | check steps full/quick
# (`N`: the last step) | tolerance | what the check steps mean
cases=(
  "block41|scenes/block41.toml|lammps_inputs/block41_speed|$B41|200|10|N|N|1e-9|the last step"
  "test1|scenes/test1_stretch.toml|export|$T1|2010|40|1340|N|1e-9|step 1340, before fracture (the first break is at step 1473; after it the runs part in round-off, validation/README.md)"
  "test1_vdw|scenes/test1_stretch_vdw.toml|export|$T1V|2010|10|100|N|1e-6|step 100 (the tabulated van der Waals run is chaotic: 9.2e-8 at step 100, 4.0e-6 at 300, 1.4e-2 at 600; tolerance that of fibers_vdw_table)"
  "test1_bpm|lammps_inputs/bpm_test1/scene.toml|export-bpm|$BPM|4020|10|100|N|1e-9|step 100 (the full Test 1 model, crossovers and contact, as explicit bpm/spring bonds: the range the bpm_test1 validation case checks at 1e-9)"
)

rm -rf "$work"
mkdir -p "$work" "$(dirname "$report")"
cmds="$work/commands.txt"
results="$work/results.tsv"
: >"$cmds"
: >"$results"
# Logs a command (as run, from the repository root) and runs it.
run() {
  echo "$*" >>"$cmds"
  "$@"
}
# Runs a command in a directory, logging it as `(cd DIR && ...)`.
run_in() {
  local dir=$1
  shift
  echo "(cd $dir && $*)" >>"$cmds"
  (cd "$dir" && "$@")
}

load_before=$(cut -d' ' -f1-3 /proc/loadavg)
started=$(date -u +%Y-%m-%dT%H:%M:%SZ)

# Writes DIR/in.lammps (and its data files) for a case: the deck with the
# last `run` of `steps` steps and its dump at exactly the check steps.
make_deck() {
  local name=$1 scene=$2 deck=$3 sets=$4 steps=$5 checks=$6 dir=$7
  mkdir -p "$dir"
  if [[ $deck == export || $deck == export-bpm ]]; then
    local style=peri
    [[ $deck == export-bpm ]] && style=bpm
    # --force: a re-run replaces its own earlier export of this case
    # shellcheck disable=SC2086
    run "$BIN" export-lammps "$scene" --out "$dir" --bonds "$style" --force $sets >/dev/null
  else
    cp "$deck"/* "$dir"/
  fi
  # The next check step after `step` (equal-style, LAMMPS's `dump_modify
  # every v_name` form): s1 before s1, s2 from s1 to s2, ..., then never.
  local expr="" prev=-1 s
  for s in $checks; do
    expr+="(step>=$prev)*(step<$s)*$s+"
    prev=$s
  done
  expr+="(step>=$prev)*1000000000"
  python3 - "$dir/in.lammps" "$steps" "$expr" "$sets" <<'EOF'
import re, sys
path, steps, expr, sets = sys.argv[1:5]
lines = open(path).read().splitlines()
# perinet's step (the last `--set run.dt_ns=`) is the deck's `timestep`: a
# hand-written deck gets it written in, an exported one has it already.
dts = re.findall(r"run\.dt_ns=(\S+)", sets)
if dts:
    steps_at = [i for i, l in enumerate(lines) if re.match(r"timestep\s", l)]
    assert len(steps_at) == 1, f"{path}: {len(steps_at)} timestep lines"
    lines[steps_at[0]] = f"timestep {dts[-1]}"
runs = [i for i, l in enumerate(lines) if re.match(r"run\s+\d+", l) and l.split()[1] != "0"]
lines[runs[-1]] = f"run {steps}"
dump = [i for i, l in enumerate(lines) if l.startswith("dump ")]
tail = [f'variable perf_next equal "{expr}"', "dump_modify out every v_perf_next"]
if dump:
    # after the dump and its dump_modify lines
    k = dump[0] + 1
    while k < len(lines) and lines[k].startswith("dump_modify"):
        k += 1
    lines[k:k] = tail
else:
    at = runs[-1]
    lines[at:at] = [
        "compute dmg all damage/atom",
        "dump out all custom 1000000000 dump.lammpstrj id type x y z vx vy vz fx fy fz c_dmg",
        "dump_modify out format float %.17g sort id",
    ] + tail
open(path, "w").write("\n".join(lines) + "\n")
EOF
}

# Runs one LAMMPS variant of a case in DIR/VARIANT (data files linked).
lammps_variant() {
  local deckdir=$1 variant=$2
  local dir="$deckdir/../lmp_$variant"
  mkdir -p "$dir"
  cp "$deckdir/in.lammps" "$dir/"
  local f
  for f in "$deckdir"/*; do
    [[ $(basename "$f") == in.lammps ]] || ln -sf "$(realpath "$f")" "$dir/"
  done
  case $variant in
  1) run_in "$dir" env OMP_NUM_THREADS=1 "$LMP" -in in.lammps -log log.lammps >"$dir/stdout" ;;
  mpi2) run_in "$dir" env OMP_NUM_THREADS=1 "$MPIRUN" -np 2 "$LMP" -in in.lammps -log log.lammps >"$dir/stdout" ;;
  omp2) run_in "$dir" env OMP_NUM_THREADS=2 "$LMP" -sf omp -pk omp 2 -in in.lammps -log log.lammps >"$dir/stdout" ;;
  esac
}

# The last `Loop time` of a LAMMPS log, s.
loop_time() {
  grep '^Loop time of' "$1" | tail -1 | awk '{print $4}'
}

status=0
for line in "${cases[@]}"; do
  IFS='|' read -r name scene deck sets nfull nquick cfull cquick tol what <<<"$line"
  if [[ $quick == 1 ]]; then steps=$nquick checks=$cquick; else steps=$nfull checks=$cfull; fi
  checks=${checks//N/$steps}
  base="$work/$name"
  make_deck "$name" "$scene" "$deck" "$sets" "$steps" "$checks" "$base/deck"
  dt=$(awk '$1 == "timestep" {print $2}' "$base/deck/in.lammps")
  # perinet's frames at the check steps before the last (it always writes
  # the last step), as times of the deck's step.
  frames=$(python3 -c "import sys;dt=float(sys.argv[1]);n=int(sys.argv[2]);print(','.join(repr(s*dt) for s in map(int,sys.argv[3:]) if s<n))" "$dt" "$steps" $checks)
  echo "== $name: $steps steps, checked at steps $checks" >&2
  for v in 1 mpi2 omp2; do
    lammps_variant "$base/deck" "$v"
  done
  for t in 1 2; do
    # The dump at the check steps alone, as the deck's (a scene's own
    # dump_every, 10 in bpm_test1, would make perinet write 40 times the
    # frames LAMMPS writes: half of that run's time), and no VTK frame, as
    # the deck writes none (block41's final ASCII frame with its bonds is
    # 69 MB: a tenth of its 2-thread run).
    # shellcheck disable=SC2086
    run "$BIN" run "$scene" --out "$base/per_t$t" --steps "$steps" --threads "$t" --quiet \
      $sets --set "run.frames_ns=[$frames]" --set run.dump_every=0 --set 'run.frame_format="none"'
  done
  # Agreement: each LAMMPS dump against perinet's, perinet's threads alike,
  # at the steps both dump (LAMMPS also dumps step 0); a bpm dump has intact
  # bonds, not damage.
  verdict=ok
  worst=()
  nodamage=()
  [[ $deck == export-bpm ]] && nodamage=(--no-damage)
  for v in 1 mpi2 omp2; do
    if run "$BIN" compare "$base/per_t1" "$base/lmp_$v/dump.lammpstrj" --tolerance "$tol" \
      --allow-partial "${nodamage[@]}" \
      --json "$base/compare_$v.json" >"$base/compare_$v.txt"; then :; else verdict=failed; fi
    worst+=("$(tail -1 "$base/compare_$v.txt")")
  done
  # Energy is a check in every run: perinet's ledger (summary.json) must
  # hold on both thread counts, else the case fails, however well the codes
  # agree (two codes integrating the same unstable step agree too).
  for t in 1 2; do
    if ! python3 -c "import json,math,sys;d=json.load(open(sys.argv[1]));r=d['residual_ratio'];sys.exit(0 if d['energy_conserved'] and math.isfinite(r) else 1)" \
      "$base/per_t$t/summary.json"; then
      echo "== $name: perinet's energy ledger is not conserved on $t thread(s) ($base/per_t$t/summary.json)" >&2
      verdict=failed
    fi
  done
  if run cmp -s "$base/per_t1/dump.lammpstrj" "$base/per_t2/dump.lammpstrj"; then
    same=identical
  else
    same=different
    verdict=failed
  fi
  [[ $verdict == ok ]] || status=1
  printf '%s\t' "$name" "$scene" "$steps" "$checks" "$tol" "$what" "$verdict" "$same" \
    "$(loop_time "$base/lmp_1/log.lammps")" "$(loop_time "$base/lmp_mpi2/log.lammps")" \
    "$(loop_time "$base/lmp_omp2/log.lammps")" >>"$results"
  printf '%s\n' "$base" >>"$results"
done

load_after=$(cut -d' ' -f1-3 /proc/loadavg)
python3 - "$report" "$results" "$cmds" "$quick" "$started" "$load_before" "$load_after" \
  "$LMP" "$(git rev-parse --short HEAD 2>/dev/null || echo unknown)" \
  "$(git status --porcelain --untracked-files=no 2>/dev/null | wc -l)" \
  "$(rustc --version 2>/dev/null || echo unknown)" <<'EOF'
import json, os, platform, re, sys

(report, results, cmds, quick, started, load_before, load_after, lmp, commit, dirty,
 rustc) = sys.argv[1:12]
quick = quick == "1"

def cpu_model():
    for line in open("/proc/cpuinfo"):
        if line.startswith("model name"):
            return line.split(":", 1)[1].strip()
    return platform.processor() or "unknown"

def lammps_version(log):
    first = open(log).readline().strip()
    return first[first.find("(") + 1:first.rfind(")")] if "(" in first else first

def fmt_s(x):
    return f"{x:.3g} s" if x < 10 else f"{x:.1f} s"

rows = [l.rstrip("\n").split("\t") for l in open(results) if l.strip()]
assert all(len(r) == 12 for r in rows), "a results row without its 12 fields"
lines = []
w = lines.append
w("# Performance: perinet against LAMMPS peri/pmb")
w("")
w(f"Written by `bash validation/perf.sh{' --quick' if quick else ''}` (started {started}); "
  "do not edit above the end marker: the next run rewrites it.")
if quick:
    w("")
    w("**Quick smoke version (`--quick`): a few steps per case, set-up dominated; "
      "not a measurement.**")
w("")
w("## Machine and versions")
w("")
w(f"- CPU: {cpu_model()}, {os.cpu_count()} cores (`nproc`)")
w(f"- load average (1, 5, 15 min): {load_before} before, {load_after} after")
w(f"- kernel: {platform.release()}")
w(f"- LAMMPS: {lammps_version(os.path.join(rows[0][11], 'lmp_1', 'log.lammps'))} (`{lmp}`)")
per = json.load(open(os.path.join(rows[0][11], "per_t1", "summary.json")))
w(f"- perinet: {per['perinet_version']}, commit {commit}"
  f"{' with uncommitted changes' if dirty != '0' else ''}, {rustc}")
w("")
w("## Loop times")
w("")
w("LAMMPS: `Loop time` of the last `run`. perinet: `wall_seconds` of `summary.json` "
  "(the step loop, output included, set-up excluded): loop against loop. perinet writes "
  "what the deck writes, its dump at the check steps, and no VTK frame "
  "(`run.frame_format = \"none\"`), plus its energy rows and final checkpoint. "
  "Ratio: LAMMPS time / perinet time; on 2 cores against the faster of LAMMPS's "
  "2 MPI ranks and 2 OpenMP threads.")
w("")
w("| case | nodes | steps | LAMMPS 1 rank | LAMMPS 2 ranks | LAMMPS 2 OpenMP threads "
  "| perinet 1 thread | perinet 2 threads | ratio 1 core | ratio 2 cores | answers |")
w("|---|---|---|---|---|---|---|---|---|---|---|")
table = []
for (name, scene, steps, checks, tol, what, verdict, same, l1, l2, lo, base) in rows:
    s1 = json.load(open(os.path.join(base, "per_t1", "summary.json")))
    s2 = json.load(open(os.path.join(base, "per_t2", "summary.json")))
    l1, l2, lo = float(l1), float(l2), float(lo)
    p1, p2 = s1["wall_seconds"], s2["wall_seconds"]
    r1, r2 = l1 / p1, min(l2, lo) / p2
    table.append(dict(name=name, scene=scene, nodes=s1["nodes"], steps=int(steps),
                      lammps_1=l1, lammps_mpi2=l2, lammps_omp2=lo, perinet_1=p1,
                      perinet_2=p2, ratio_1=r1, ratio_2=r2, answers=verdict))
    w(f"| {name} (`{scene}`) | {s1['nodes']:,} | {steps} | {fmt_s(l1)} | {fmt_s(l2)} | "
      f"{fmt_s(lo)} | {fmt_s(p1)} | {fmt_s(p2)} | {r1:.1f}× | {r2:.1f}× | "
      f"{'agree' if verdict == 'ok' else '**failed**'} |")
w("")
w("## Answers")
w("")
w("Each LAMMPS dump against perinet's one-thread dump (`perinet compare`: "
  "max over nodes of the difference over max over nodes of the field's vector; "
  "damaged nodes must match), perinet's one- and two-thread dumps byte for byte, "
  "and perinet's energy ledger (`summary.json` `residual_ratio`: the largest |ledger "
  "residual| of `energy.csv` over the largest kinetic energy; a case fails above 0.01 "
  "on either thread count).")
w("")
w("| case | compared | tolerance | LAMMPS 1 rank | LAMMPS 2 ranks | LAMMPS 2 OpenMP threads "
  "| perinet 1 = 2 threads | perinet energy ledger |")
w("|---|---|---|---|---|---|---|---|")
for (name, scene, steps, checks, tol, what, verdict, same, l1, l2, lo, base) in rows:
    cells = []
    for v in ("1", "mpi2", "omp2"):
        c = json.load(open(os.path.join(base, f"compare_{v}.json")))
        ok = not c["errors"] and not c["damage_mismatch"] and c["worst"] <= float(tol)
        extra = "" if ok else " **FAIL**" + "".join(
            f"; {e}" for e in c["errors"][:2]) + "".join(
            f"; step {s}: {len(ids)} nodes damaged in one only" for s, ids in c["damage_mismatch"][:2])
        cells.append(f"{c['worst']:.2e} (steps {', '.join(map(str, c['steps']))}){extra}")
    s1 = json.load(open(os.path.join(base, "per_t1", "summary.json")))
    ledger = (f"{s1['residual_ratio']:.2e}, "
              + ("conserved" if s1["energy_conserved"] else "**NOT conserved**")
              + f"; {s1['broken_bonds']:,} bonds broken")
    w(f"| {name} | {what if not quick else 'the last step'} | {tol} | " + " | ".join(cells)
      + f" | {same} | {ledger} |")
w("")
w("## Commands")
w("")
w("As run by the script, from the repository root (`$PERINET_BIN` or "
  "`target/release/perinet`; each LAMMPS run in its own directory holding the deck and "
  "links to its data files). Each deck is the exported or hand-written one with its last "
  "`run` set to the case's steps and its dump made to write the check steps alone "
  "(`variable perf_next` with `dump_modify out every v_perf_next`; "
  "`" + os.path.join(rows[0][11], "deck", "in.lammps") + "` and its siblings).")
w("")
w("```sh")
for c in open(cmds):
    w(c.rstrip("\n"))
w("```")
w("")
w("<!-- end of perf.sh output -->")
kept = ""
if os.path.exists(report):
    old = open(report).read()
    mark = "<!-- end of perf.sh output -->\n"
    if mark in old:
        kept = old.split(mark, 1)[1]
open(report + ".tmp", "w").write("\n".join(lines) + "\n" + kept)
os.replace(report + ".tmp", report)
json.dump(table, open(os.path.join(os.path.dirname(results), "perf.json"), "w"), indent=1)
print(f"== report: {report}")
EOF
exit $status
