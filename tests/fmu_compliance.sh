#!/usr/bin/env bash
# The exported FMUs (a controller's and the plant's) through the FMU Compliance Checker
# (../shared/tools/fmucheck, the Modelica Association's fmuCheck, built by this test): its
# structural and semantic checks and a fixed-step co-simulation of 1 s at T_s, with 0 errors and
# no warning but the checker's own about a fixed communication step. Exit 77 (skipped) where
# ../shared is not beside the source tree.
# Usage: fmu_compliance.sh HYSERVO_BIN SOURCE_DIR WORK_DIR
set -euo pipefail
bin=$1
src=$(cd "$2" && pwd)
work=$3
build="$src/../shared/tools/fmucheck/build.sh"
if [ ! -x "$build" ]; then
  echo "skipped: the FMU Compliance Checker is not beside the sources ($build)"
  exit 77
fi
rm -rf "$work"
mkdir -p "$work"
fail() { echo "FAIL: $*" >&2; exit 1; }
exe=$("$build" 2>"$work/build.log" | tail -1) || { cat "$work/build.log"; fail "building fmuCheck"; }
[ -x "$exe" ] || fail "fmuCheck not built: $exe"

"$bin" export-fmu --controller srise --out "$work/fmu" > /dev/null || fail "export-fmu srise"
"$bin" export-fmu --plant --out "$work/fmu" > /dev/null || fail "export-fmu --plant"
for fmu in "$work"/fmu/*.fmu; do
  name=$(basename "$fmu" .fmu)
  "$exe" -h 2e-4 -s 1 -e "$work/$name.log" -o "$work/$name.csv" "$fmu" ||
    { tail -20 "$work/$name.log"; fail "$name: fmuCheck exited $?"; }
  grep -q "^	0 Error(s)" "$work/$name.log" || { tail -20 "$work/$name.log"; fail "$name: errors"; }
  grep -q "^	0 warning(s) and error(s)" "$work/$name.log" || fail "$name: the FMU logged warnings"
  others=$(grep "\[WARNING\]" "$work/$name.log" | grep -v "variable communication step" || true)
  [ -z "$others" ] || fail "$name: warnings: $others"
  grep -q "Simulation finished successfully at time 1.000" "$work/$name.log" ||
    fail "$name: the simulation did not reach 1 s"
  rows=$(($(wc -l < "$work/$name.csv") - 1))
  [ "$rows" -ge 500 ] || fail "$name: $rows output rows (the checker writes about 500)"
  echo "$name: 0 errors, $rows rows"
done
echo "fmu_compliance: passed"
