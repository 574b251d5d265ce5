#!/usr/bin/env bash
# `validate --reanalyze` rebuilds a study's section from its runs file alone:
# on the quick report of validation.quick (DIR), every study's section and JSON
# results must come out as they were (all but the stamp line with the date), and
# a study without a runs file in the directory, or with another study's, must
# be refused (exit 2).
#   tests/cli/reanalyze.sh SHEARCELL DIR KNOWN_FAILURES
set -euo pipefail
bin=$1 dir=$2 known=$3
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
studies="timestep stiffness hardsphere energy overlap quasistatic containment extreme"
for s in $studies; do
  test -s "$dir/$s.runs.json"
  grep -v '^_quick mode, ' "$dir/$s.md" > "$tmp/$s.before.md"
  cp "$dir/$s.json" "$tmp/$s.before.json"
done
cp -r "$dir" "$tmp/copy"
# shellcheck disable=SC2086
"$bin" validate --reanalyze --known-failures "$known" --out "$tmp/copy" $studies > "$tmp/log"
for s in $studies; do
  grep -v '^_quick mode, ' "$tmp/copy/$s.md" | diff "$tmp/$s.before.md" -
  diff "$tmp/$s.before.json" "$tmp/copy/$s.json"
done
# Refused (exit 2) with a message holding $1: energy's runs file missing, then another study's under its name.
refused() {
  set +e
  "$bin" validate --reanalyze --out "$tmp/copy" energy > "$tmp/refused" 2>&1
  local rc=$?
  set -e
  test "$rc" -eq 2
  grep -q "$1" "$tmp/refused"
}
rm "$tmp/copy/energy.runs.json"
refused "energy.runs.json"
cp "$tmp/copy/overlap.runs.json" "$tmp/copy/energy.runs.json"
refused "energy.runs.json: it holds the runs of study 'overlap'"
echo "reanalyze: every study's section and results repeat from its runs file"
