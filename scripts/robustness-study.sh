#!/usr/bin/env bash
# The study of docs/robustness.md: every controller of the scenario (SRISE, RISE, PID and the
# literature's RISE-AW, ARC, ADRC) on Monte Carlo samples of
# scenarios/robust-case1.toml, with the paper's (hand-tuned) gains and with gains tuned by
# `hyservo tune` on other samples (seed 1001) than the ones they are judged on (seed 1).
#   scripts/robustness-study.sh [BIN] [OUT]   (defaults: build/release/hyservo, results/robustness)
# Needs a built hyservo; ./run.sh calls it after building.
set -euo pipefail
cd "$(dirname "$0")/.."
bin="${1:-build/release/hyservo}"
out="${2:-results/robustness}"
samples="${HYSERVO_MC_SAMPLES:-200}"      # judged on: seed 1
tune_samples="${HYSERVO_TUNE_SAMPLES:-16}" # tuned on: seed 1001 (plus the scenario's own plant)
mkdir -p "$out"

echo "== Monte Carlo, paper's gains: $samples samples, seed 1"
"$bin" montecarlo scenarios/robust-case1.toml --samples "$samples" --seed 1 --out "$out/hand" --force

# Tune one controller after the other; each step changes only its own table, so the last file
# holds every tuned gain set. SRISE: first with Lambda (20) required, as Theorem 1 asks
# (recorded; docs/robustness.md), then with lambda_min only reported.
echo "== hyservo tune srise, Lambda (20) required"
"$bin" tune scenarios/robust-case1.toml --controller srise --samples "$tune_samples" --seed 1001 \
  --out "$out/tune-srise-lambda" --force || echo "(no SRISE gains with Lambda positive definite: see tune.json)"
echo "== hyservo tune srise (lambda_min reported), rise, pid"
"$bin" tune scenarios/robust-case1.toml --controller srise --lambda-report-only \
  --samples "$tune_samples" --seed 1001 --out "$out/tune-srise" --force
"$bin" tune "$out/tune-srise/robust-case1-tuned.toml" --controller rise \
  --samples "$tune_samples" --seed 1001 --out "$out/tune-rise" --force
"$bin" tune "$out/tune-rise/robust-case1-tuned.toml" --controller pid \
  --samples "$tune_samples" --seed 1001 --out "$out/tune-pid" --force
# The controllers from the literature (docs/controllers.md), the same way.
previous="$out/tune-pid"
for c in rise_aw arc adrc; do
  echo "== hyservo tune $c"
  "$bin" tune "$previous/robust-case1-tuned.toml" --controller "$c" \
    --samples "$tune_samples" --seed 1001 --out "$out/tune-$c" --force
  previous="$out/tune-$c"
done
cp "$previous/robust-case1-tuned.toml" "$out/robust-case1-tuned.toml"

echo "== Monte Carlo, tuned gains, held-out samples: $samples samples, seed 1"
"$bin" montecarlo "$out/robust-case1-tuned.toml" --samples "$samples" --seed 1 --out "$out/tuned" --force

"$bin" plot "$out/hand" "$out/tuned" --compare "$out/comparison"
