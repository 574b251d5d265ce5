#!/usr/bin/env bash
# A cell run sent SIGTERM (a batch system's end of job) stops at a step
# boundary with exit status 143, its run.h5.tmp marked "interrupted by
# SIGTERM; resume with: shearcell run --resume DIR"; that command, with no
# config and no --set (the checkpoint holds the resolved config), finishes it
# with the same files as an uninterrupted run (tests/cli/same_run_files.py),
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
"$bin" run cell.toml "${set_cycles[@]}" --out term > term.log 2>&1 &
pid=$!
for _ in $(seq 1 3000); do
  [[ -e term/checkpoint.prev.h5 ]] && break
  sleep 0.01
done
sleep "0.$(printf %02d $((RANDOM % 30)))"
kill -TERM "$pid"
set +e
wait "$pid"
rc=$?
set -e
[[ $rc -eq 143 ]] || { echo "term_resume: exit status $rc after SIGTERM, not 143"; cat term.log; exit 1; }
[[ ! -e term/run.h5 ]]
h5dump -a /status term/run.h5.tmp | grep -q "interrupted by SIGTERM; resume with: shearcell run --resume term"
grep -q "continue from the last checkpoint with: shearcell run --resume term" term.log
"$bin" run --resume term > resume.log
/usr/bin/python3 "$src/tests/cli/same_run_files.py" whole/run.h5 term/run.h5
# DIR/run.log holds both parts, each under its own start line, with the
# message printed to stderr at the signal and the last line of the resumed part.
[[ $(grep -c '^==== shearcell .* run ' term/run.log) -eq 2 ]] || { echo "term_resume: run.log:"; cat term/run.log; exit 1; }
grep -q '^==== shearcell .* run --resume term: ' term/run.log
grep -q "continue from the last checkpoint with: shearcell run --resume term" term/run.log
[[ $(tail -n 1 term/run.log) == "output: term/run.h5" ]] || { echo "term_resume: run.log ends: $(tail -n 1 term/run.log)"; exit 1; }
# What the terminal got is in the log too, in the same order.
diff whole/run.log whole.log > /dev/null || { echo "term_resume: whole/run.log differs from stdout"; exit 1; }
echo "term_resume: identical after $(grep '^resume: cycle' resume.log)"
