#!/usr/bin/env bash
# The proof set: the files a change that must not change results is checked on. Writes, with the
# hyservo binary BIN, into OUT: every shipped scenario run with all its controllers (CSV and
# summary.json), a Monte Carlo replay, a 200-sample study, a batch and a tuning run of
# robust-case1 and of its quantisation-only variant. Compare two sets with `diff -r` or
#   scripts/proof-set.sh BIN_BEFORE before && scripts/proof-set.sh BIN_AFTER after &&
#   scripts/proof-set.sh --compare before after
# The tuning run's clock readings (tune.json's wall_s, tune.txt's time) and the lock files are left
# out of the comparison.
#   scripts/proof-set.sh BIN OUT [SOURCE_DIR]
set -euo pipefail

if [ "${1:-}" = "--compare" ]; then
  a="$2" b="$3" status=0 count=0
  while IFS= read -r f; do
    rel="${f#"$a"/}"
    count=$((count + 1))
    if [ "$(basename "$rel")" = tune.json ] || [ "$(basename "$rel")" = tune.txt ]; then
      clock='s/"wall_s": [^,]*//; s/ evaluations in [0-9.]* s / evaluations in (clock) s /'
      cmp -s <(sed "$clock" "$f") <(sed "$clock" "$b/$rel") || {
        echo "differs: $rel"
        status=1
      }
    elif ! cmp -s "$f" "$b/$rel"; then
      echo "differs: $rel"
      status=1
    fi
  done < <(find "$a" -type f ! -name '.hyservo*' | sort)
  extra=$(cd "$b" && find . -type f ! -name '.hyservo*' | wc -l)
  [ "$extra" -eq "$count" ] || { echo "file count: $count in $a, $extra in $b"; status=1; }
  [ "$status" -eq 0 ] && echo "proof set: $count files identical ($a, $b)"
  exit "$status"
fi

bin="$(realpath "$1")"
mkdir -p "$2"
out="$(realpath "$2")"
cd "${3:-$(dirname "$0")/..}"  # scenario paths relative to it: the study files quote them
quiet=(--quiet)
for s in scenarios/*.toml; do
  name=$(basename "$s" .toml)
  "$bin" run "$s" --out "$out/run/$name" "${quiet[@]}" || echo "run $name: exit $?" >"$out/run/$name.exit"
done
# robust-case1 as shipped, and with an encoder and no noise (the quantising sensor path).
mkdir -p build/proof
sed -e 's/^velocity_noise_m_per_s = .*/velocity_noise_m_per_s = 0.0/' \
  -e 's/^acceleration_noise_m_per_s2 = .*/acceleration_noise_m_per_s2 = 0.0/' \
  scenarios/robust-case1.toml >build/proof/robust-case1-quantised.toml
variant() { # NAME SCENARIO: the study's commands on SCENARIO
  local v="$1" robust="$2"
  "$bin" run "$robust" --sample 7 --seed 1 --out "$out/$v/replay" "${quiet[@]}"
  "$bin" montecarlo "$robust" --samples 200 --seed 1 --threads 2 --out "$out/$v/mc" "${quiet[@]}"
  "$bin" batch "$robust" --grid plant.mass_kg=20,30,40 --grid controllers.srise.k1=25,50 \
    --threads 2 --out "$out/$v/batch.csv" "${quiet[@]}"
  "$bin" tune "$robust" --controller pid --samples 8 --seed 1 --max-evals 20 \
    --out "$out/$v/tune" "${quiet[@]}" >/dev/null
}
variant robust scenarios/robust-case1.toml
variant quantised build/proof/robust-case1-quantised.toml
echo "proof set: $(find "$out" -type f ! -name '.hyservo*' | wc -l) files in $out"
