#!/usr/bin/env bash
# The studies' figures and tables, drawn from the steps of a finished benchmark folder
# (benchmarks/hyservo.toml; docs/benchmark.md):
#   BENCH/steps/robust-{shipped,tuned}/figures/  each study's distributions (hyservo plot)
#   RESULTS/robustness/comparison.{png,svg}      shipped against tuned gains (docs/robustness.md)
#   RESULTS/saturation/sweep.{png,svg,pdf,md}, windup.md          (docs/saturation.md)
#   RESULTS/unmodeled-dynamics/{spool,coulomb,area_ratio}_sweep.*  (docs/unmodeled-dynamics.md)
#   scripts/benchmark-figures.sh [BIN] [BENCH] [RESULTS]
#     (defaults: build/release/hyservo, results/benchmark, results)
set -euo pipefail
cd "$(dirname "$0")/.."
bin="${1:-build/release/hyservo}"
bench="${2:-results/benchmark}"
results="${3:-results}"
steps="$bench/steps"
mkdir -p "$results/robustness"
"$bin" plot "$steps/robust-shipped" "$steps/robust-tuned" --compare "$results/robustness/comparison"
/usr/bin/python3 scripts/saturation-figures.py "$bench" "$results/saturation"
/usr/bin/python3 scripts/saturation-windup.py "$bench" "$results/saturation"
/usr/bin/python3 scripts/unmodeled-dynamics-figures.py "$bench" "$results/unmodeled-dynamics"
