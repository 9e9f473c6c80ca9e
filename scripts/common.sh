# Shared by run.sh and test.sh: install what is missing (Debian packages), configure, build.
# Sourced, not run.

HYSERVO_PACKAGES=(
  cmake g++ make pkg-config
  libtomlplusplus-dev libcli11-dev nlohmann-json3-dev libeigen3-dev libnlopt-dev libnlopt-cxx-dev
  libgtest-dev libgmock-dev libbenchmark-dev libmatio-dev libzip-dev
  python3 python3-matplotlib python3-scipy
  python3-dev python3-numpy pybind11-dev
)
# The tests' own tools: a headless browser renders the report (tests/test_report.py); pytest runs
# the Python module's tests, nbconvert and ipykernel execute the example notebook; dpkg-dev's
# dpkg-shlibdeps lists the Debian package's libraries (tests/package/deb_test.sh); man-db's man
# renders the generated man page (tests/cli_test.sh); venv, pip, setuptools and wheel make the pip
# install (tests/package/pip_test.sh); python3-distributed runs the Dask study
# (python/tests/test_cluster.py) and pandas the DataFrame conversions.
HYSERVO_TEST_PACKAGES=(chromium python3-pytest python3-nbconvert python3-ipykernel parallel slurm-wlm munge
  dpkg-dev man-db python3-venv python3-pip python3-setuptools python3-wheel python3-distributed
  python3-pandas)
# The fuzzing and static-check steps of test.sh (libFuzzer comes with clang's runtime; the fuzz
# build uses LLVM's libc++, compared with the GCC build's output).
HYSERVO_FUZZ_PACKAGES=(clang libclang-rt-14-dev libc++-dev libc++abi-dev clang-tidy clang-format cppcheck)

ensure_packages() {
  local missing=()
  local p
  for p in "$@"; do
    if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
      missing+=("$p")
    fi
  done
  if [ ${#missing[@]} -gt 0 ]; then
    echo "== installing missing Debian packages: ${missing[*]}"
    local sudo=""
    if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
    $sudo apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
  fi
}

# build_preset PRESET [CMAKE_ARGS...]: configure with the CMake preset of that name (and any
# further cache settings, such as -DHYSERVO_ARCH=...), then build it.
build_preset() {
  local preset="$1"
  shift
  cmake --preset "$preset" "$@" >/dev/null
  cmake --build --preset "$preset" -j "$(nproc)"
}
