#!/usr/bin/env bash
# Every test: install what is missing, build, run the suite (optimised build), then the same
# suite under the address and undefined-behaviour sanitizers.
#   ./test.sh            both builds
#   ./test.sh --fast     the optimised build only
set -euo pipefail
cd "$(dirname "$0")"
source scripts/common.sh

ensure_packages "${HYSERVO_PACKAGES[@]}"

presets=(release sanitize)
if [ "${1:-}" = "--fast" ]; then presets=(release); fi

for p in "${presets[@]}"; do
  echo "== build and test: preset $p"
  build_preset "$p"
  ctest --preset "$p" -j "$(nproc)"
done
