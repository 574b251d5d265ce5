#!/usr/bin/env bash
# shearcell ensemble (notes/ensembles.md): a 2 x 2 ensemble of L = 5 d cells,
# 2 cycles each, run serially, with --jobs 2 and under mpirun -n 3; every
# member's run.h5 and checkpoint.h5 are the same to the bit in the three (but
# the creation time, the thread count and the measured throughput:
# same_run_files.py), and config.toml and run.xdmf byte for byte. Then an MPI
# ensemble is killed part-way (SIGTERM to mpirun) and resumed, and so is a
# --jobs ensemble: the same files again. A member
# stopped by a guard is marked failed, the others run, and the exit status is
# 3; a grid key that is not a config key exits 2 naming it. Last, the figures
# are drawn from the serial ensemble.
# Usage: ensemble.sh SHEARCELL WORKDIR SOURCE_DIR
set -euo pipefail
bin=$1
work=$2
src=$3
py=/usr/bin/python3
rm -rf "$work"
mkdir -p "$work"
cd "$work"
mpi=(mpirun --oversubscribe)
[[ $(id -u) -eq 0 ]] && mpi+=(--allow-run-as-root)

cat > base.toml <<'TOML'
[scene]
kind = "cell"
[scene.cell]
edge = 5.0
omega = 31.41592653589793
steps_per_cycle = 4560
frame_every = 1
checkpoint_every = 1
TOML
cat > tiny.toml <<'TOML'
[ensemble]
base = "base.toml"
[set]
scene.cell.cycles = 2
[grid]
scene.cell.amplitude = [0.05, 0.1]
scene.cell.seed = [1, 2]
TOML
members=(A0.05_s1 A0.05_s2 A0.1_s1 A0.1_s2)

same() {  # same DIR_A DIR_B
  for m in "${members[@]}"; do
    $py "$src/tests/cli/same_run_files.py" "$1/$m/run.h5" "$2/$m/run.h5"
    $py "$src/tests/cli/same_run_files.py" "$1/$m/checkpoint.h5" "$2/$m/checkpoint.h5"
    cmp "$1/$m/config.toml" "$2/$m/config.toml"
    cmp "$1/$m/run.xdmf" "$2/$m/run.xdmf"
  done
  grep -c 'status = "done"' "$2/manifest.toml" | grep -qx 4
}

"$bin" ensemble tiny.toml --out serial > serial.log
"$bin" ensemble tiny.toml --out jobs --jobs 2 > jobs.log
"${mpi[@]}" -n 3 "$bin" ensemble tiny.toml --out mpi > mpi.log
same serial jobs
same serial mpi
echo "ensemble: serial, --jobs 2 and mpirun -n 3 gave the same member files"

# Refuses to run over an ensemble, and a resume of a finished one runs nothing.
if "$bin" ensemble tiny.toml --out serial > again.log 2>&1; then echo "ran over an ensemble"; exit 1; fi
grep -q "holds an ensemble already" again.log
"$bin" ensemble tiny.toml --out serial --resume > noop.log
grep -q "0 to run, 4 ended before" noop.log

# Killed part-way under MPI, then resumed.
# Long enough that a member with two checkpoints is still in its shear
# cycles after the random wait below (12 cycles were not, once the cell ran
# at 0.05 s a cycle).
sed 's/cycles = 2/cycles = 30/' tiny.toml > longer.toml
# True once some member has two checkpoints and is still running.
mid_run() {
  for d in "$1"/*/; do [[ -e $d/checkpoint.prev.h5 && ! -e $d/run.h5 ]] && return 0; done
  return 1
}
"$bin" ensemble longer.toml --out whole > whole.log
"${mpi[@]}" -n 3 "$bin" ensemble longer.toml --out killed > killed.log 2>&1 &
pid=$!
for _ in $(seq 1 3000); do
  mid_run killed && break
  sleep 0.01
done
sleep "0.$(printf %02d $((RANDOM % 30)))"
kill -TERM "$pid"
wait "$pid" 2>/dev/null || true
# mpirun passes SIGTERM on to its ranks and waits for them; where pgrep is
# there, also wait until none is left.
if command -v pgrep >/dev/null; then
  for _ in $(seq 1 500); do pgrep -f "ensemble longer.toml --out killed" >/dev/null || break; sleep 0.01; done
fi
done_before=$(grep -c 'status = "done"' killed/manifest.toml || true)
[[ $done_before -lt 4 ]] || { echo "ensemble: the MPI run ended before it could be killed"; exit 1; }
"${mpi[@]}" -n 3 "$bin" ensemble longer.toml --out killed --resume > resumed.log
grep -q "resuming" resumed.log
same whole killed
echo "ensemble: killed with $done_before members done, resumed to the same files"

# SIGTERM to a --jobs ensemble: the workers stop at a step boundary, the
# command exits 143 naming the resume, and the resume gives the same files.
"$bin" ensemble longer.toml --out jterm --jobs 2 > jterm.log 2>&1 &
pid=$!
for _ in $(seq 1 3000); do
  mid_run jterm && break
  sleep 0.01
done
kill -TERM "$pid"
set +e
wait "$pid"
rc=$?
set -e
[[ $rc -eq 143 ]] || { echo "ensemble: --jobs exit status $rc after SIGTERM, not 143"; cat jterm.log; exit 1; }
grep -q "interrupted by SIGTERM; started members resume" jterm.log
"$bin" ensemble longer.toml --out jterm --jobs 2 --resume > jterm_resumed.log
same whole jterm
echo "ensemble: --jobs stopped by SIGTERM, resumed to the same files"

# A member stopped by a guard fails alone; the exit status says so.
cat > guard.toml <<'TOML'
[ensemble]
base = "base.toml"
[set]
scene.cell.cycles = 1
[grid]
guard.hard_overlap = [0.2, 0.001]
TOML
set +e
"$bin" ensemble guard.toml --out guard > guard.log 2>&1
rc=$?
set -e
[[ $rc -eq 3 ]] || { echo "ensemble: a failed member gave exit status $rc, not 3"; cat guard.log; exit 1; }
grep -q 'hard_overlap0.2 done' guard.log
grep -q 'failed: hard_overlap0.001: step .*past the hard bound' guard.log

# A grid key that is not a config key.
printf '[ensemble]\nbase = "base.toml"\n[grid]\nscene.cell.amplitud = [0.1]\n' > typo.toml
set +e
"$bin" ensemble typo.toml --out typo > typo.log 2>&1
rc=$?
set -e
[[ $rc -eq 2 ]] && grep -q "scene.cell.amplitud" typo.log && [[ ! -e typo ]]

# The figures.
$py "$src/scripts/ensemble_figures.py" serial --cycles 1 2 > figures.log
for f in phi_cycles pdf_phi_local pdf_q6 crystalline_phi; do test -s "serial/figures/$f.png"; done
test -s serial/figures/onset.md
echo "ensemble: all checks passed"
