#!/usr/bin/env bash
# src/contact/wide_pass.cpp is compiled with -mavx. Any inline function of a
# shared header that it emits (a weak symbol) could be picked by the linker for
# every caller, and a CPU without AVX would then stop on an illegal
# instruction. So the object may define only evaluate_wide<Law> and its
# instantiation table (contact/wide_pass.hpp).
#   wide_pass_symbols.sh LIBRARY
set -euo pipefail
lib=$1
defined=$(nm -C --defined-only "$lib" | awk '/^wide_pass\.cpp\.o:$/ {on = 1; next} /^$/ {next} /\.o:$/ {on = 0} on')
[[ -n $defined ]] || { echo "wide_pass_symbols: no wide_pass.cpp.o in $lib"; exit 1; }
echo "$defined"
# Local symbols (lower-case types: the AVX type's operators in a Debug build)
# cannot be linked to from elsewhere; global, weak and unique ones can.
stray=$(echo "$defined" | awk '$2 ~ /^[A-Zu]$/' | grep -vE ' (shearcell::evaluate_wide<|shearcell::InstantiateWide<)' || true)
if [[ -n $stray ]]; then
  echo "wide_pass_symbols: the AVX object defines symbols other code could link to:"
  echo "$stray"
  exit 1
fi
echo "wide_pass_symbols: only evaluate_wide and its table"
