#!/usr/bin/env bash
# The main job: install what is missing, build, run the paper's Case 1 and Case 2 as printed and
# in the consistent reading, for SRISE and RISE; results under results/, a table on stdout.
set -euo pipefail
cd "$(dirname "$0")"
source scripts/common.sh

ensure_packages "${HYSERVO_PACKAGES[@]}"
build_preset release

bin=build/release/hyservo
scenarios=(paper-case1 paper-case2 consistent-case1 consistent-case2 consistent-case1-orifice)
status=0
for s in "${scenarios[@]}"; do
  echo "== hyservo run scenarios/$s.toml --out results/$s"
  "$bin" run "scenarios/$s.toml" --out "results/$s" --quiet || status=$?
done
echo
echo "== comparison (errors in mm; results/<scenario>/summary.json has every number)"
"$bin" table "${scenarios[@]/#/results/}"
exit "$status"
