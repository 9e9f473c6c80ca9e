#!/usr/bin/env bash
# Static checks: clang-format (the repository's .clang-format), cppcheck and clang-tidy
# (.clang-tidy). Needs build/release/compile_commands.json (./test.sh makes it). Exits non-zero
# on any finding; the checks disabled on purpose are listed, with why, in .clang-tidy.
set -euo pipefail
cd "$(dirname "$0")/.."
status=0
sources=$(git ls-files '*.cpp' '*.hpp')

echo "== clang-format"
for f in $sources; do
  clang-format --dry-run --Werror "$f" 2>/dev/null || { echo "needs clang-format: $f"; status=1; }
done

echo "== cppcheck"
cppcheck --enable=warning,performance,portability --std=c++20 -I include --library=googletest \
  --suppress=missingIncludeSystem --inline-suppr --quiet --error-exitcode=1 \
  src apps python/src tests bench || status=1

echo "== clang-tidy (src, apps, python/src)"
# The presets build every target but the tests as a unity build, whose compile_commands.json lists
# batches, not files: build/release/tidy/ gets one with each file's own command (its batch's).
python3 scripts/unity-compile-commands.py build/release build/release/tidy
# One file per clang-tidy process, on every core (the slowest step of ./test.sh otherwise). A file
# clang-tidy cannot compile is reported by its error line, as a finding.
out=$(find src apps python/src -name '*.cpp' | sort |
  xargs -P "$(nproc)" -I{} sh -c 'clang-tidy -p build/release/tidy --quiet "$1" 2>/dev/null || true' sh {})
if echo "$out" | grep -qE "(warning|error):"; then
  echo "$out" | grep -E "(warning|error):"
  status=1
fi
[ "$status" -eq 0 ] && echo "lint: clean"
exit "$status"
