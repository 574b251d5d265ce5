#!/usr/bin/env bash
# `validate --reanalyze` rebuilds a staged study's section from its runs file
# alone: on the quick report of validation.quick (DIR), the sections of the
# staged studies and their JSON results must come out as they were (all but the
# stamp line with the date), and a study in one piece must be refused (exit 2).
#   tests/cli/reanalyze.sh SHEARCELL DIR KNOWN_FAILURES
set -euo pipefail
bin=$1 dir=$2 known=$3
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
for s in timestep stiffness hardsphere quasistatic containment; do
  test -s "$dir/$s.runs.json"
  grep -v '^_quick mode, ' "$dir/$s.md" > "$tmp/$s.before.md"
  cp "$dir/$s.json" "$tmp/$s.before.json"
done
cp -r "$dir" "$tmp/copy"
"$bin" validate --reanalyze --known-failures "$known" --out "$tmp/copy" timestep stiffness hardsphere quasistatic containment > "$tmp/log"
for s in timestep stiffness hardsphere quasistatic containment; do
  grep -v '^_quick mode, ' "$tmp/copy/$s.md" | diff "$tmp/$s.before.md" -
  diff "$tmp/$s.before.json" "$tmp/copy/$s.json"
done
set +e
"$bin" validate --reanalyze --out "$tmp/copy" energy > /dev/null 2>&1
rc=$?
set -e
test "$rc" -eq 2
echo "reanalyze: the staged studies' sections and results repeat from their runs files"
