#!/usr/bin/env bash
# src/contact/wide_pass.cpp and wide_pass512.cpp are compiled with -mavx and
# -mavx512f. Any inline function of a shared header that they emit (a weak
# symbol) could be picked by the linker for every caller, and a CPU without
# AVX would then stop on an illegal instruction. So the objects may define
# only evaluate_wide<Law>, evaluate_wide8<Law> and their instantiation tables
# (contact/wide_pass.hpp).
#   wide_pass_symbols.sh LIBRARY OBJECT...   (OBJECT: wide_pass, wide_pass512, as built)
set -euo pipefail
lib=$1
shift
for obj in "$@"; do
  defined=$(nm -C --defined-only "$lib" | awk -v o="$obj.cpp.o:" '$0 == o {on = 1; next} /^$/ {next} /\.o:$/ {on = 0} on')
  [[ -n $defined ]] || { echo "wide_pass_symbols: no $obj.cpp.o in $lib"; exit 1; }
  echo "$defined"
  # Local symbols (lower-case types: the register type's operators in a Debug
  # build) cannot be linked to from elsewhere; global, weak and unique ones can.
  stray=$(echo "$defined" | awk '$2 ~ /^[A-Zu]$/' |
          grep -vE ' (shearcell::evaluate_wide8?<|shearcell::InstantiateWide8?<)' || true)
  if [[ -n $stray ]]; then
    echo "wide_pass_symbols: the $obj object defines symbols other code could link to:"
    echo "$stray"
    exit 1
  fi
done
echo "wide_pass_symbols: only evaluate_wide, evaluate_wide8 and their tables"
