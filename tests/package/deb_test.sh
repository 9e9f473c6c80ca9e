#!/usr/bin/env bash
# The Debian package: built by CPack from this build folder, unpacked into a clean root with
# dpkg -x (no dpkg -i: the test runs unprivileged in the build tree), and used from there: the
# CLI runs and finds its library inside the root, the system python3 imports the module from the
# root and runs it, and a find_package(hyservo) consumer builds and runs against the root.
# The control file declares the shared libraries (dpkg-shlibdeps) and the development packages.
# Usage: deb_test.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build=$(cd "$1" && pwd)
src=$(cd "$2" && pwd)
work="$build/tests/deb_test"
rm -rf "$work"
mkdir -p "$work"
fail() { echo "FAIL: $*" >&2; exit 1; }

(cd "$build" && cpack -G DEB -B "$work/out" > "$work/cpack.log" 2>&1) || { cat "$work/cpack.log"; fail "cpack"; }
deb=$(ls "$work"/out/hyservo_*_amd64.deb)
depends=$(dpkg-deb -f "$deb" Depends)
for d in libmatio11 libzip4 libnlopt0 libstdc++6 python3-numpy nlohmann-json3-dev; do
  grep -q "$d" <<< "$depends" || fail "Depends lacks $d: $depends"
done
contents=$(dpkg-deb -c "$deb")
grep -q "./usr/bin/hyservo$" <<< "$contents" || fail "no /usr/bin/hyservo"
grep -q "./usr/lib/cmake/hyservo/hyservoConfig.cmake$" <<< "$contents" || fail "no CMake package"

root="$work/root"
dpkg -x "$deb" "$root"
"$root/usr/bin/hyservo" --version | grep -q "^hyservo [0-9]" || fail "hyservo --version"
loads=$(ldd "$root/usr/bin/hyservo" | grep libhyservo)
# Both libraries, libhyservo and libhyservo_core, and each from inside.
[ "$(grep -c "=> $root/usr/" <<< "$loads")" -eq 2 ] && [ "$(wc -l <<< "$loads")" -eq 2 ] ||
  fail "the packaged hyservo loads another library: $loads"
"$root/usr/bin/hyservo" run "$root/usr/share/hyservo/scenarios/consistent-case1.toml" \
  --controller srise --no-series --out "$work/run" --quiet || fail "the packaged hyservo run"

pydir=$(cd "$root/usr/lib" && ls -d python3*/dist-packages | head -1)
PYTHONPATH="$root/usr/lib/$pydir" /usr/bin/python3 -c "
import sys, hyservo
assert hyservo.__file__.startswith(sys.argv[1]), hyservo.__file__
r = hyservo.simulate(hyservo.default_scenario({'simulation.horizon_s': 1.0}), 'srise')
assert r.completed
" "$root" || fail "import hyservo from the package"

cmake -S "$src/tests/package" -B "$work/consumer" -DCMAKE_PREFIX_PATH="$root/usr" \
  -DCMAKE_BUILD_TYPE=Release > "$work/consumer.log" 2>&1 || { cat "$work/consumer.log"; fail "configure the consumer"; }
cmake --build "$work/consumer" >> "$work/consumer.log" 2>&1 || { cat "$work/consumer.log"; fail "build the consumer"; }
grep -q "$root/usr/lib/cmake/hyservo" "$work/consumer/CMakeCache.txt" || fail "the consumer found another hyservo"
"$work/consumer/consumer" > /dev/null || fail "the consumer"
echo "deb package: $(basename "$deb"), $(stat -c %s "$deb") bytes: built, unpacked, CLI, Python module and find_package consumer work"
