#!/usr/bin/env bash
# A cell run sent SIGTERM (a batch system's end of job) during a shear cycle
# finishes the cycle, writes a checkpoint there and exits 143, its run.h5.tmp
# marked "interrupted by SIGTERM during cycle N, ...; resume with: shearcell
# run --resume DIR"; that command, with no config and no --set (the checkpoint
# holds the resolved config), starts at cycle N and finishes it with the same
# files as an uninterrupted run (tests/cli/same_run_files.py). A second
# SIGTERM stops it at once; it then resumes from the last scheduled
# checkpoint, also exactly,
# and DIR/run.log holds what both parts printed.
# Usage: term_resume.sh SHEARCELL WORKDIR SOURCE_DIR
set -euo pipefail
bin=$1
work=$2
src=$3
rm -rf "$work"
mkdir -p "$work"
cd "$work"
cat > cell.toml <<'TOML'
[scene]
kind = "cell"
[scene.cell]
edge = 5.0
omega = 31.41592653589793
steps_per_cycle = 4560
amplitude = 0.1
checkpoint_every = 2
frame_every = 3
TOML
set_cycles=(--set scene.cell.cycles=12 --set scene.cell.seed=3)
"$bin" run cell.toml "${set_cycles[@]}" --out whole > whole.log
# Sends SIGTERM to a run into DIR ($1) once it has two checkpoints, then
# (with $2 = 2) again as soon as the run says it is finishing its cycle; checks
# the exit status 143 and the status it leaves. The run's --set flags follow.
term_run() {
  local dir=$1 times=$2
  shift 2
  "$bin" run cell.toml "$@" --out "$dir" > "$dir.log" 2>&1 &
  local pid=$!
  for _ in $(seq 1 3000); do
    [[ -e $dir/checkpoint.prev.h5 ]] && break
    sleep 0.01
  done
  sleep "0.$(printf %02d $((RANDOM % 30)))"
  kill -TERM "$pid"
  if [[ $times -eq 2 ]]; then
    for _ in $(seq 1 3000); do
      grep -q "SIGTERM: finishing cycle" "$dir.log" && break
      sleep 0.002
    done
    kill -TERM "$pid"
  fi
  set +e
  wait "$pid"
  local rc=$?
  set -e
  [[ $rc -eq 143 ]] || { echo "term_resume: exit status $rc after SIGTERM, not 143"; cat "$dir.log"; exit 1; }
  [[ ! -e $dir/run.h5 ]]
  h5dump -a /status "$dir/run.h5.tmp" | grep -q "interrupted by SIGTERM.*; resume with: shearcell run --resume $dir"
  grep -q "continue from the last checkpoint with: shearcell run --resume $dir" "$dir.log"
}
# One SIGTERM in a shear cycle: the cycle finishes, and its end is the
# checkpoint the resume starts from.
term_run term 1 "${set_cycles[@]}"
stopped=$(sed -n 's/.*interrupted by SIGTERM during cycle \([0-9]*\), stopped at its end with a checkpoint.*/\1/p' term.log)
[[ -n $stopped ]] || { echo "term_resume: no 'during cycle N, stopped at its end' in:"; cat term.log; exit 1; }
grep -q "SIGTERM: finishing cycle $stopped" term.log
"$bin" run --resume term > resume.log
grep -q "^resume: cycle $stopped," resume.log || { echo "term_resume: stopped at cycle $stopped, but: $(grep '^resume' resume.log)"; exit 1; }
/usr/bin/python3 "$src/tests/cli/same_run_files.py" whole/run.h5 term/run.h5
# Two: it stops at once (mid-cycle) and resumes from the last scheduled
# checkpoint. Cycles of 0.6 s or so here (the first signal comes up to 0.3 s
# into one), so the second signal comes in time.
slow=(--set scene.cell.cycles=5 --set scene.cell.steps_per_cycle=45600 --set scene.cell.seed=3)
"$bin" run cell.toml "${slow[@]}" --out whole2 > whole2.log
# Writing a checkpoint does not perturb the run: other checkpoint times, the same bits.
"$bin" run cell.toml "${slow[@]}" --set scene.cell.checkpoint_every=3 --out every3 > every3.log
/usr/bin/python3 "$src/tests/cli/same_run_files.py" whole2/run.h5 every3/run.h5 --skip /config
term_run term2 2 "${slow[@]}"
grep -q "interrupted by SIGTERM; continue from the last checkpoint" term2.log ||
  { echo "term_resume: the second SIGTERM did not stop the run at once:"; cat term2.log; exit 1; }
"$bin" run --resume term2 > resume2.log
/usr/bin/python3 "$src/tests/cli/same_run_files.py" whole2/run.h5 term2/run.h5
# DIR/run.log holds both parts, each under its own start line, with the
# message printed to stderr at the signal and the last line of the resumed part.
[[ $(grep -c '^==== shearcell .* run ' term/run.log) -eq 2 ]] || { echo "term_resume: run.log:"; cat term/run.log; exit 1; }
grep -q '^==== shearcell .* run --resume term: ' term/run.log
grep -q "continue from the last checkpoint with: shearcell run --resume term" term/run.log
[[ $(tail -n 1 term/run.log) == "output: term/run.h5" ]] || { echo "term_resume: run.log ends: $(tail -n 1 term/run.log)"; exit 1; }
# What the terminal got is in the log too, in the same order.
diff whole/run.log whole.log > /dev/null || { echo "term_resume: whole/run.log differs from stdout"; exit 1; }
echo "term_resume: identical after resume: cycle $stopped (one SIGTERM: the cycle finished) and $(grep '^resume: cycle' resume2.log | sed 's/^resume: //') (two: at once)"
