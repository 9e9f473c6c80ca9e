#!/usr/bin/env bash
# The README's GNU parallel recipe (section "Large studies"), run as written there but scaled down
# (4 shards of a 12-sample study instead of 50 of 100000): the merge must equal one run of the
# same study, byte for byte.
#   parallel_recipe.sh PATH/TO/hyservo SOURCE_DIR      (exit 77: skipped, no GNU parallel)
set -euo pipefail
bin=$(realpath "$1")
src=$(realpath "$2")
if ! command -v parallel >/dev/null; then
  echo "SKIP: GNU parallel is not installed (Debian: parallel)"
  exit 77
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
mkdir bin .parallel
ln -s "$bin" bin/hyservo
ln -s "$src/scenarios" scenarios
touch .parallel/will-cite # the citation notice is for people, not for a test
export PATH="$work/bin:$PATH" PARALLEL_HOME="$work/.parallel"

# The recipe: the indented lines after "GNU parallel on one or more machines".
sed -n '/^GNU parallel on one or more machines/,/^## /p' "$src/README.md" | sed -n 's/^    //p' \
  >recipe.sh
grep -q "^parallel " recipe.sh || { echo "FAIL: no GNU parallel recipe found in README.md"; exit 1; }
sed -i -e 's/--samples 100000/--samples 12/' -e 's/50/4/g' recipe.sh
echo "== the README's recipe, scaled:"
cat recipe.sh
bash -euo pipefail recipe.sh
test "$(ls mc/partial-*-of-4.json | wc -l)" -eq 4 || { echo "FAIL: not 4 partials"; exit 1; }

hyservo montecarlo scenarios/robust-case1.toml --samples 12 --seed 1 --threads 2 --out one --quiet
for f in montecarlo.json samples.csv; do
  cmp "mc-merged/$f" "one/$f" || { echo "FAIL: merged $f differs from one run's"; exit 1; }
done
echo "GNU parallel recipe: 4 shards merged = one run, byte for byte (montecarlo.json, samples.csv)"
