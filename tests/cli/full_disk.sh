#!/usr/bin/env bash
# A disk that fills (simulated with a file-size limit, ulimit -f: writes fail
# with EFBIG as they would with ENOSPC, and no mount is needed) stops each
# writer with exit status 2 and a message naming the file; nothing half
# written is left under a final name, and a good file that --force would have
# replaced is untouched.
# Usage: full_disk.sh SHEARCELL WORKDIR SOURCE_DIR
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
cycles = 2
TOML
"$bin" run cell.toml --out good > good.log
expect_refusal() {  # LOG FILE-NAMED: exit status 2, the file named, the system's reason
  local log=$1 named=$2
  grep -q "$named" "$log" && grep -q "File too large" "$log" ||
    { echo "full_disk: expected an error naming $named with 'File too large':"; cat "$log"; exit 1; }
  if grep -q "Segmentation\|core dumped" "$log"; then echo "full_disk: crashed:"; cat "$log"; exit 1; fi
}
limited() {  # KB COMMAND...: the command under a file-size limit; prints its exit status
  set +e
  (ulimit -f "$1"; shift; "$@") > limited.log 2>&1
  echo $?
  set -e
}
# analyze --out over a good file: refused, the good file stays.
"$bin" analyze good/run.h5 --out a.h5 > /dev/null
cp a.h5 a_before.h5
rc=$(limited 64 "$bin" analyze good/run.h5 --out a.h5 --force)
[[ $rc -eq 2 ]] || { echo "full_disk: analyze exit $rc, not 2"; cat limited.log; exit 1; }
expect_refusal limited.log "a.h5.tmp"
cmp -s a.h5 a_before.h5 || { echo "full_disk: analyze replaced a.h5"; exit 1; }
[[ ! -e a.h5.tmp ]] || { echo "full_disk: analyze left a.h5.tmp"; exit 1; }
# convert over a good export: the same.
"$bin" convert good/run.h5 e.xyz > /dev/null
cp e.xyz e_before.xyz
rc=$(limited 16 "$bin" convert good/run.h5 e.xyz --force)
[[ $rc -eq 2 ]] || { echo "full_disk: convert exit $rc, not 2"; cat limited.log; exit 1; }
expect_refusal limited.log "e.xyz.tmp"
cmp -s e.xyz e_before.xyz || { echo "full_disk: convert replaced e.xyz"; exit 1; }
# A run whose file outgrows the limit: exit 2 naming run.h5.tmp; no run.h5.
rc=$(limited 256 "$bin" run cell.toml --out full)
[[ $rc -eq 2 ]] || { echo "full_disk: run exit $rc, not 2"; cat limited.log; exit 1; }
expect_refusal limited.log "full/run.h5.tmp"
[[ ! -e full/run.h5 ]] || { echo "full_disk: a run.h5 appeared"; exit 1; }
echo "full_disk: analyze, convert and run stop with exit 2 naming the file; nothing replaced"
