#!/usr/bin/env bash
# The main job: install what is missing, build, run the paper's Case 1 and Case 2 as printed and
# in the consistent reading (and the consistent Case 1 on the orifice-valve plant), for SRISE and
# RISE (and PID); check the paper's conditions; measure every controller's frequency response and
# margins; run the benchmark suite (every controller through the robustness study with tuned
# gains, the saturation and unmodeled-dynamics sweeps: its scorecard) and draw its studies'
# figures; render the figures and one HTML report. Everything goes to results/; a comparison table
# goes to stdout.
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
echo "== frequency response and margins of every controller on consistent Case 1 (docs/analysis.md)"
"$bin" freqresp scenarios/consistent-case1.toml --out results/freqresp-consistent-case1 --force || status=$?
echo "== the benchmark: every controller through every study alike (docs/benchmark.md): the"
echo "   robustness study (tuned gains), the saturation and unmodeled-dynamics sweeps, the margins"
"$bin" benchmark benchmarks/hyservo.toml --out results/benchmark --force --quiet || status=$?
echo "== the studies' figures and tables from the benchmark's steps (scripts/benchmark-figures.sh)"
scripts/benchmark-figures.sh "$bin" results/benchmark results || status=$?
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
