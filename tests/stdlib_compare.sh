#!/usr/bin/env bash
# A study and a run with sensor noise, made by two builds of hyservo with different compilers and
# standard libraries (test.sh: the GCC/libstdc++ release build and the clang/libc++ fuzz build),
# must give the same files byte for byte: the random numbers (Philox and the ziggurat, ours) and
# everything computed from them depend on no standard library's implementation.
#   tests/stdlib_compare.sh BIN_A BIN_B SOURCE_DIR
set -euo pipefail
a="$1"
b="$2"
src="$3"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for bin in "$a" "$b"; do
  side="$work/$(basename "$(dirname "$bin")")-$RANDOM"
  mkdir -p "$side"
  echo "$side" >>"$work/sides"
  "$bin" montecarlo "$src/scenarios/robust-case1.toml" --samples 12 --seed 3 --threads 2 \
    --out "$side/mc" --quiet
  "$bin" run "$src/scenarios/robust-case1.toml" --controller srise,rise,pid --every 50 \
    --out "$side/run" --quiet
  "$bin" run "$src/scenarios/robust-case1.toml" --sample 5 --seed 3 --controller srise \
    --out "$side/replay" --quiet
  # A shard's partial result (written draw by draw and run by run).
  "$bin" montecarlo "$src/scenarios/robust-case1.toml" --samples 12 --seed 3 --shard 2/3 \
    --out "$side/shard" --quiet
done
first=$(sed -n 1p "$work/sides")
second=$(sed -n 2p "$work/sides")
status=0
count=0
while IFS= read -r f; do
  rel="${f#"$first"/}"
  count=$((count + 1))
  if ! cmp -s "$f" "$second/$rel"; then
    echo "FAIL: $rel differs between $a and $b"
    cmp "$f" "$second/$rel" || true
    status=1
  fi
done < <(find "$first" -type f ! -name '.hyservo*.lock' | sort)
[ "$count" -ge 7 ] || { echo "FAIL: only $count files written"; exit 1; }
[ "$status" -eq 0 ] && echo "stdlib_compare: $count files identical byte for byte ($a, $b)"
exit "$status"
