#!/usr/bin/env bash
# The pip build (pyproject.toml, setup.py): in a fresh virtual environment (with the system's site
# packages, where Debian's numpy is), `pip install --no-build-isolation .` builds and installs the
# package; the venv's `hyservo` command and `import hyservo` then work from the venv alone, a
# simulation from Python equals the command-line tool's summary bit for bit, the shipped scenarios
# are found by name, and `pip uninstall` leaves nothing behind. Then CMake's message for an
# interpreter without numpy. The CMake build tree is SOURCE_DIR/build/pip (reused by later runs).
# Usage: pip_test.sh WORK_DIR SOURCE_DIR
set -euo pipefail
work=$1
src=$(cd "$2" && pwd)
rm -rf "$work"
mkdir -p "$work"
fail() { echo "FAIL: $*" >&2; exit 1; }

venv="$work/venv"
/usr/bin/python3 -m venv --system-site-packages "$venv"
export CMAKE_BUILD_PARALLEL_LEVEL=${CMAKE_BUILD_PARALLEL_LEVEL:-2}
(cd "$work" && "$venv/bin/pip" install --no-build-isolation --no-index "$src" > "$work/pip.log" 2>&1) ||
  { tail -40 "$work/pip.log"; fail "pip install"; }
site=$("$venv/bin/python" -c "import sysconfig; print(sysconfig.get_path('platlib'))")
[ -f "$site/hyservo-"*.dist-info/RECORD ] || fail "no dist-info in $site"

# The venv's command, not another one on PATH; its library the one inside the package.
[ -x "$venv/bin/hyservo" ] || fail "no hyservo command in the venv"
"$venv/bin/hyservo" --version | grep -q "^hyservo [0-9]" || fail "hyservo --version"
loads=$(ldd "$site/hyservo/bin/hyservo" | grep libhyservo)
# Both libraries, libhyservo and libhyservo_core, and each from inside.
[ "$(grep -c "=> $site/hyservo/" <<< "$loads")" -eq 2 ] && [ "$(wc -l <<< "$loads")" -eq 2 ] ||
  fail "the installed tool loads another library: $loads"
(cd "$work" && env -u HYSERVO_BIN "$venv/bin/hyservo" run --controller srise --no-series \
  --out "$work/run" --quiet) || fail "hyservo run from the venv"

cd "$work"
env -u PYTHONPATH -u HYSERVO_BIN -u HYSERVO_DATA_DIR "$venv/bin/python" - "$site" "$work/run" <<'PY' || fail "the module from the venv"
import json, sys
import hyservo
site, run = sys.argv[1], sys.argv[2]
assert hyservo.__file__.startswith(site), hyservo.__file__
r = hyservo.simulate(hyservo.default_scenario(), "srise")
cli = json.load(open(run + "/summary.json"))["controllers"]["srise"]
assert r.summary == cli, "simulate() differs from hyservo run's summary.json"
names = hyservo.shipped_scenarios()
assert "robust-case1" in names and "consistent-case1" in names, names
s = hyservo.load_scenario("robust-case1")
assert s.source.startswith(site) and s.name == "robust-case1", s.source
print("pip: simulate equals the CLI's summary; %d shipped scenarios" % len(names))
PY

"$venv/bin/pip" uninstall -y hyservo > "$work/uninstall.log" 2>&1 || fail "pip uninstall"
left=$(find "$site" "$venv/bin" -iname '*hyservo*' | head -5)
[ -z "$left" ] || fail "pip uninstall left: $left"

# CMake on an interpreter without numpy (a venv without the system's packages): it says so, with
# the fix, and HYSERVO_REQUIRE_PYTHON makes that an error.
/usr/bin/python3 -m venv --without-pip "$work/bare"
if cmake -S "$src" -B "$work/bare-build" -DHYSERVO_BUILD_TESTS=OFF -DHYSERVO_BUILD_BENCHMARKS=OFF \
  -DHYSERVO_REQUIRE_PYTHON=ON -DPython3_EXECUTABLE="$work/bare/bin/python" > "$work/bare.log" 2>&1; then
  fail "CMake accepted an interpreter without numpy"
fi
tr -s ' \n' '  ' < "$work/bare.log" | grep -q "cannot import numpy (apt-get install python3-numpy" ||
  { cat "$work/bare.log"; fail "CMake's message for a missing numpy"; }
echo "pip_test: passed"
