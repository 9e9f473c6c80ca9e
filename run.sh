#!/usr/bin/env bash
# The main job: install what is missing, build, run the paper's Case 1 and Case 2 as printed and
# in the consistent reading (and the consistent Case 1 on the orifice-valve plant), for SRISE and
# RISE (and PID); check the paper's conditions; run the robustness study (Monte Carlo, tuning) and
# the benchmark suite (its scorecard);
# measure every controller's frequency response and margins;
# render the figures and one HTML report. Everything goes to results/; a comparison table goes to
# stdout.
set -euo pipefail
cd "$(dirname "$0")"
source scripts/common.sh

ensure_packages "${HYSERVO_PACKAGES[@]}"
build_preset release

bin=build/release/hyservo
scenarios=(paper-case1 paper-case2 consistent-case1 consistent-case2 consistent-case1-orifice
           saturation-initial-error saturation-low-usat)
status=0
for s in "${scenarios[@]}"; do
  echo "== hyservo run scenarios/$s.toml --out results/$s"
  "$bin" run "scenarios/$s.toml" --out "results/$s" --quiet --force || status=$?
  "$bin" check "scenarios/$s.toml" --json >"results/$s/.check.json.tmp"
  mv "results/$s/.check.json.tmp" "results/$s/check.json"
done
echo "== robustness: Monte Carlo over Omega_theta with sensor noise, tuned gains (docs/robustness.md)"
scripts/robustness-study.sh "$bin" results/robustness || status=$?
echo "== unmodeled dynamics: the spool's bandwidth and Coulomb friction under every controller (docs/unmodeled-dynamics.md)"
scripts/unmodeled-dynamics-study.sh "$bin" results/unmodeled-dynamics || status=$?
echo "== saturation: a sweep of the initial error on the saturation scenarios (docs/saturation.md)"
scripts/saturation-study.sh "$bin" results/saturation || status=$?
echo "== frequency response and margins of every controller on consistent Case 1 (docs/analysis.md)"
"$bin" freqresp scenarios/consistent-case1.toml --out results/freqresp-consistent-case1 --force || status=$?
echo "== the benchmark: every controller through every study alike (docs/benchmark.md)"
"$bin" benchmark benchmarks/hyservo.toml --out results/benchmark --force --quiet || status=$?
echo "== every controller on every scenario and study (results/controllers.md, docs/controllers.md)"
python3 tools/hyservo_compare.py results --markdown results/controllers.md --json results/controllers.json
echo "== hyservo plot; hyservo report"
"$bin" plot "${scenarios[@]/#/results/}" results/freqresp-consistent-case1
"$bin" report results
echo
echo "== comparison (errors in mm; results/<scenario>/summary.json has every number)"
"$bin" table "${scenarios[@]/#/results/}"
echo
cat results/controllers.md
echo
cat results/benchmark/scorecard.md
echo
echo "open results/report.html for the figures and the verdict on each of the paper's claims,"
echo "and results/robustness/comparison.png for the robustness study"
exit "$status"
