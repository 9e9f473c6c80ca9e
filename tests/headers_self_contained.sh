#!/usr/bin/env bash
# Every public header compiles alone: a file that includes only it, syntax-checked by the
# compiler the library is built with, in C++20 (c_api.h also as C). A header that relies on
# another being included before it fails here.
#   tests/headers_self_contained.sh CXX CC SOURCE_DIR GENERATED_INCLUDE_DIR
set -euo pipefail
# CC may be empty (a build that enabled no C compiler): then the system's cc.
cxx="$1" cc="${2:-cc}" src="$3" generated="$4"
status=0 count=0
cd "$src/include"
while IFS= read -r h; do
  count=$((count + 1))
  lang=(-x c++ -std=c++20)
  compiler="$cxx"
  if [ "${h##*.}" = h ]; then lang=(-x c -std=c11) compiler="$cc"; fi
  if ! echo "#include \"$h\"" | "$compiler" "${lang[@]}" -fsyntax-only -Wall -Wextra \
    -I "$src/include" -I "$generated" - 2>"${TMPDIR:-/tmp}/header-check.$$"; then
    echo "FAIL: $h does not compile alone:"
    head -n 5 "${TMPDIR:-/tmp}/header-check.$$"
    status=1
  fi
done < <(find hyservo -name '*.hpp' -o -name '*.h' | sort)
rm -f "${TMPDIR:-/tmp}/header-check.$$"
[ "$count" -ge 40 ] || { echo "FAIL: only $count headers found"; exit 1; }
[ "$status" -eq 0 ] && echo "headers_self_contained: $count headers compile alone"
exit "$status"
