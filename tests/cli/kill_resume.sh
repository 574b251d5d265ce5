#!/usr/bin/env bash
# A cell run killed with SIGKILL at an arbitrary moment (here: as soon as its
# second checkpoint exists, plus a random fraction of a second) and resumed with --resume
# (the path given to --exclude-path is relative to the compared group)
# gives the same run file as an uninterrupted run: h5diff finds no difference in
# the time series (but the wall-clock throughput) or the frames.
# Usage: kill_resume.sh SHEARCELL WORKDIR
set -euo pipefail
bin=$1
work=$2
rm -rf "$work"
mkdir -p "$work"
cat > "$work/cell.toml" <<'TOML'
[scene]
kind = "cell"
[scene.cell]
edge = 5.0
seed = 2
omega = 31.41592653589793
steps_per_cycle = 4560
amplitude = 0.1
cycles = 12
checkpoint_every = 1
frame_every = 3
TOML

"$bin" run "$work/cell.toml" --out "$work/whole" > "$work/whole.log"

"$bin" run "$work/cell.toml" --out "$work/killed" > "$work/killed.log" 2>&1 &
pid=$!
for _ in $(seq 1 3000); do
  [[ -e "$work/killed/checkpoint.prev.h5" ]] && break
  kill -0 "$pid" 2>/dev/null || break
  sleep 0.01
done
# ... and then a random 0-0.4 s more (about two cycles), so the kill can land
# mid-cycle, mid-row or mid-checkpoint.
sleep "0.$(printf %02d $((RANDOM % 40)))"
kill -9 "$pid" 2>/dev/null || { echo "kill_resume: the run ended before it could be killed"; exit 1; }
wait "$pid" 2>/dev/null || true
[[ ! -e "$work/killed/run.h5" ]] || { echo "kill_resume: run.h5 exists after the kill"; exit 1; }

"$bin" run "$work/cell.toml" --resume "$work/killed" > "$work/resume.log"
grep -q "^resume: cycle" "$work/resume.log"
h5diff --exclude-path /grain_steps_per_s "$work/whole/run.h5" "$work/killed/run.h5" /timeseries /timeseries
h5diff "$work/whole/run.h5" "$work/killed/run.h5" /frames /frames
echo "kill_resume: identical after $(grep '^resume: cycle' "$work/resume.log")"
