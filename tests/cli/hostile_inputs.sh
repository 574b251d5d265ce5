#!/usr/bin/env bash
# Hostile but realistic input (issue 20's reproducers): each is refused with
# exit status 2 and a message naming the cause, touches nothing it should
# not, hangs on nothing, and a valid file that used to fail is read.
# Usage: hostile_inputs.sh SHEARCELL WORKDIR SOURCE_DIR
set -uo pipefail
bin=$1
work=$2
src=$3
rm -rf "$work"
mkdir -p "$work"
cd "$work" || exit 1
fails=0
# expect STATUS PATTERN COMMAND...: the exit status and a line matching PATTERN in its output
expect() {
  local want=$1 pattern=$2
  shift 2
  local out rc
  out=$(timeout 60 "$@" 2>&1)
  rc=$?
  if [[ $rc -ne $want ]] || ! grep -q -- "$pattern" <<< "$out"; then
    echo "hostile_inputs: FAIL: $* exited $rc (expected $want), output without '$pattern':"
    tail -n 5 <<< "$out"
    fails=$((fails + 1))
  fi
}
# Usage errors exit 2 (not CLI11's 105, 106, 109); --help and --version 0.
expect 2 "not expected" "$bin" run --bogus
expect 2 "subcommand is required" "$bin"
expect 2 "" "$bin" analyze
expect 0 "shearcell " "$bin" --version
# Scenes too large for memory: refused with the estimate, before allocating.
printf '[scene]\nkind = "box"\n[scene.box]\ngrains = 1000000000000\n' > big.toml
expect 2 "needs about .* MB of memory, more than this machine" "$bin" run big.toml --out big
[[ ! -e big ]] || { echo "hostile_inputs: FAIL: a refused run made its directory"; fails=$((fails + 1)); }
expect 2 "needs about .* MB of memory" "$bin" run "$src/configs/demo.toml" --set scene.cell.edge=1e6 --out big2
expect 0 "warning: that is more than this machine" "$bin" info "$src/configs/demo.toml" --set scene.cell.edge=1e6
# info on a config whose dt is far too large describes it, with warnings (exit 0).
expect 0 "warning: dt = " "$bin" info "$src/configs/demo.toml" --set scene.cell.steps_per_cycle=100
# --phases times a cell's shear cycles; a box has bench for that.
expect 2 "--phases times a cell run's shear cycles" "$bin" run "$src/configs/examples/box.toml" --phases --out phases_box
# A packing asked for above what frictionless spheres reach without overlap.
printf '[scene]\nkind = "box"\n[scene.box]\ngrains = 200\nvolume_fraction = 0.7399\n' > jam.toml
expect 2 "random packing jammed with overlaps up to" "$bin" run jam.toml --out jam
# Inputs that are not regular files: refused at once, no hang.
mkfifo fifo.xyz
expect 2 "not a regular file (a FIFO)" "$bin" analyze fifo.xyz --diameter 0.003
printf '[scene]\nkind = "import"\n[scene.import]\nfile = "/dev/zero"\nformat = "xyz"\n' > zero.toml
expect 2 "not a regular file (a device)" "$bin" run zero.toml --out zero
# A symbolic link planted as DIR/run.h5.tmp is not written through.
mkdir -p planted
echo "precious" > target.txt
ln -s "$PWD/target.txt" planted/run.h5.tmp
expect 2 "run.h5.tmp is a symbolic link; refusing to write through it" "$bin" run "$src/configs/demo.toml" --out planted
[[ $(cat target.txt) == precious ]] || { echo "hostile_inputs: FAIL: the link's target was written"; fails=$((fails + 1)); }
[[ -L planted/run.h5.tmp && ! -e planted/run.h5 ]] || { echo "hostile_inputs: FAIL: the link was replaced"; fails=$((fails + 1)); }
# A grain exactly on the upper face of an open axis is a grain (voro++ dropped it).
printf '2\nLattice="0.024 0 0 0 0.048 0 0 0 0.024" pbc="T F T"\nG 0.012 0.048 0.012\nG 0.012 0.02 0.012\n' > face.xyz
expect 0 "2 grains, 2 free" "$bin" analyze face.xyz --diameter 0.003
printf '1\nLattice="0.024 0 0 0 0.048 0 0 0 0.024" pbc="T F T"\nG 0.012 0.048 0.012\n' > face1.xyz
expect 0 "1 grains, 1 free" "$bin" analyze face1.xyz --diameter 0.003
# LAMMPS data: every column parsed and checked; the sphere style's diameter is used.
lammps() {  # ATOM2 VELOCITY2 > FILE
  printf 'LAMMPS data\n\n2 atoms\n1 atom types\n0 0.024 xlo xhi\n0 0.048 ylo yhi\n0 0.024 zlo zhi\n\n'
  printf 'Atoms # sphere\n\n1 1 0.003 1414.7 0.012 0.010 0.012\n%s\n\nVelocities\n\n1 0 0 0 0 0 0\n%s\n' "$1" "$2"
}
lammps "2 1 0.003 1414.7 0.012 0.020 0.012" "2 0 0 0 0 0 0" > ok.data
expect 0 "d = 0.003 m" "$bin" analyze ok.data --periodic xz
lammps "2 1 0.003 1414.7 0.012 0.020 0.012" "2 0 0 0 nan 0 0" > nan.data
expect 2 "nan.data:17: wx is not finite" "$bin" analyze nan.data --periodic xz
lammps "2 1 0.003 1414.7 0.012 0.020 0.012" "2 0 0 0 garbage 0 0" > garbage.data
expect 2 "garbage.data:17: " "$bin" analyze garbage.data --periodic xz
lammps "2 1 0 1414.7 0.012 0.020 0.012" "2 0 0 0 0 0 0" > d0.data
expect 2 "d0.data:12: diameter 0 must be positive" "$bin" analyze d0.data --periodic xz
lammps "2 1 0.003 -9.2e18 0.012 0.020 0.012" "2 0 0 0 0 0 0" > rho.data
expect 2 "rho.data:12: density -9.2e+18 must be positive" "$bin" analyze rho.data --periodic xz
lammps "2 1 0.004 1414.7 0.012 0.020 0.012" "2 0 0 0 0 0 0" > poly.data
expect 2 "poly.data:12: diameter 0.004 differs" "$bin" analyze poly.data --periodic xz
# A guard stop at step 0 finishes run.h5 as "failed" (not a .tmp "interrupted").
printf '2\nLattice="0.024 0 0 0 0.048 0 0 0 0.024" pbc="T F T"\nG 0.012 0.02 0.012\nG 0.012 0.0212 0.012\n' > ov.xyz
printf '[scene]\nkind = "import"\n[scene.import]\nfile = "ov.xyz"\n[guard]\nhard_overlap = 0.5\n' > ov.toml
expect 3 "exceeds the hard bound 0.5 d" "$bin" run ov.toml --out ov
h5dump -a /status ov/run.h5 2>/dev/null | grep -q '"failed: step 0' ||
  { echo "hostile_inputs: FAIL: ov/run.h5 is not marked failed"; fails=$((fails + 1)); }
# Edited checkpoints: a negative step is passed over for the previous one; a
# cycle that does not fit the timeline is refused.
cat > cell.toml <<'TOML'
[scene]
kind = "cell"
[scene.cell]
edge = 5.0
omega = 31.41592653589793
steps_per_cycle = 4560
cycles = 4
checkpoint_every = 1
TOML
"$bin" run cell.toml --halt-after-cycle 2 --out edited > /dev/null 2>&1
cp -r edited edited2
cp -r edited edited3
/usr/bin/python3 -c "
import h5py, sys
with h5py.File('edited/checkpoint.h5', 'r+') as f: f['checkpoint'].attrs['step'] = -5
with h5py.File('edited2/checkpoint.h5', 'r+') as f: f['checkpoint'].attrs['cycle'] = 10**9
with h5py.File('edited3/checkpoint.h5', 'r+') as f:
    f['checkpoint/grains/image'][0, 0] = 2**40
    f['checkpoint/grains/type'][1] = -2**40
"
expect 0 "passed over .*@step = -5 is negative" "$bin" run --resume edited
# An image count or type past an int (the first found names it) is a damaged file, not a wrapped value.
expect 0 "passed over .*grains/image: grain [0-9]* has image 1099511627776, past the range of an int" "$bin" run --resume edited3
expect 2 "checkpoint: cycle 1000000000 does not match phase 3 after 2 of its cycles" "$bin" run --resume edited2
if [[ $fails -ne 0 ]]; then echo "hostile_inputs: $fails failed"; exit 1; fi
echo "hostile_inputs: every case refused with its cause, or read"
