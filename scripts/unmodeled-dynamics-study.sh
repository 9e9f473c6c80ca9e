#!/usr/bin/env bash
# The study of docs/unmodeled-dynamics.md: every controller of consistent Case 1 on a true plant
# with what the design model (5) leaves out, the controllers keeping (5):
#   1. scenarios/unmodeled-valve-case1.toml as shipped (a 100 Hz, zeta = 0.7 spool);
#   2. a sweep of the spool's bandwidth, 10 to 500 Hz (hyservo batch);
#   3. a sweep of Coulomb friction, 0 to 800 N (no Stribeck part: one axis), on the
#      100 Hz spool, friction regularised at v_eps = 1 mm/s (docs/plants.md);
#   4. scenarios/single-rod-case1.toml (a single-rod cylinder, A_B = A_A/2, with Coulomb/Stribeck
#      friction and end stops) and a sweep of its rod-side area, alpha = A_B/A_A from 0.3 to 1;
# then the figures.
#   scripts/unmodeled-dynamics-study.sh [BIN] [OUT]   (defaults: build/release/hyservo,
#                                                      results/unmodeled-dynamics)
set -euo pipefail
cd "$(dirname "$0")/.."
bin="${1:-build/release/hyservo}"
out="${2:-results/unmodeled-dynamics}"
mkdir -p "$out"
scenario=scenarios/unmodeled-valve-case1.toml

echo "== hyservo run $scenario"
"$bin" run "$scenario" --out "$out/unmodeled-valve-case1" --every 10 --quiet --force
echo "== spool bandwidth sweep"
"$bin" batch "$scenario" --quiet --force --out "$out/spool-sweep.csv" \
  --grid plant.spool.bandwidth_hz=10,15,20,25,30,40,50,60,70,85,100,125,140,150,160,175,200,300,500
echo "== Coulomb friction sweep (100 Hz spool)"
"$bin" batch "$scenario" --quiet --force --out "$out/coulomb-sweep.csv" \
  --grid plant.friction.coulomb_N=0,50,100,200,400,800 \
  --grid plant.friction.regularization_velocity_m_per_s=1e-3
echo "== hyservo run scenarios/single-rod-case1.toml"
# Exit 1 means some runs failed (a chamber pressure left (P_r, P_s)): results, kept and reported.
"$bin" run scenarios/single-rod-case1.toml --out "$out/single-rod-case1" --every 10 --quiet --force ||
  [ $? -eq 1 ]
echo "== area ratio sweep (single-rod cylinder)"
"$bin" batch scenarios/single-rod-case1.toml --quiet --force --out "$out/area-ratio-sweep.csv" \
  --grid plant.rod_side_area_m2=2.7e-4,4.5e-4,6.3e-4,8.1e-4,9e-4 || [ $? -eq 1 ]
/usr/bin/python3 scripts/unmodeled-dynamics-figures.py "$out"
