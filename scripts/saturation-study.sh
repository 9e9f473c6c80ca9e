#!/usr/bin/env bash
# The saturation study of docs/saturation.md: a sweep of the initial position error (hyservo
# batch) on the two shipped saturation scenarios, with the valve limit as shipped and lifted to
# 1000 V, so that each controller's demand over u_sat is measured, not assumed; then the sweep's
# figure. (./run.sh runs the two scenarios themselves with the others, into results/<scenario>.)
#   scripts/saturation-study.sh [BIN] [OUT]   (defaults: build/release/hyservo, results/saturation)
set -euo pipefail
cd "$(dirname "$0")/.."
bin="${1:-build/release/hyservo}"
out="${2:-results/saturation}"
mkdir -p "$out"
errors="simulation.initial.position_m=0:0.01:11"  # 0, 1, ..., 10 mm
for s in saturation-initial-error saturation-low-usat; do
  echo "== sweep of the initial error on $s: as shipped, and with u_sat lifted (the demand)"
  rm -f "$out/sweep-$s.csv" "$out/demand-$s.csv"
  "$bin" batch "scenarios/$s.toml" --grid "$errors" --grid simulation.horizon_s=5 \
    --out "$out/sweep-$s.csv"
  "$bin" batch "scenarios/$s.toml" --grid "$errors" --grid simulation.horizon_s=5 \
    --grid simulation.u_sat_V=1000 --out "$out/demand-$s.csv"
done
# RISE's integral, with the limit as shipped and lifted: its windup (docs/saturation.md).
rm -rf "$out/windup"
for s in saturation-initial-error saturation-low-usat; do
  for e in 1 5 10; do
    for lim in shipped free; do
      set_lim=()
      [ "$lim" = free ] && set_lim=(--set simulation.u_sat_V=1000)
      "$bin" run "scenarios/$s.toml" --controller rise,rise_aw --quiet --every 5 \
        --set simulation.horizon_s=5 --set "simulation.initial.position_m=$(awk "BEGIN{print $e/1000}")" \
        "${set_lim[@]}" --out "$out/windup/$s-${e}mm-$lim"
    done
  done
done
/usr/bin/python3 scripts/saturation-figures.py "$out" "$(dirname "$out")"
/usr/bin/python3 scripts/saturation-windup.py "$out"
