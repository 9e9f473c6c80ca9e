#!/usr/bin/env bash
# Every test: install what is missing, build, run the suite (optimised build), then the same
# suite under the address and undefined-behaviour sanitizers, the static checks
# (scripts/lint.sh: clang-format, cppcheck, clang-tidy), then fuzz for half a minute each (libFuzzer,
# clang, from the corpora in tests/fuzz/) the scenario parser, the run of an accepted one, the
# reading of a shard's partial result, the Python module's scenario calls and the FMU's call
# sequence, and compare a study's files from a clang/libc++ build with the GCC/libstdc++ one's.
#   ./test.sh            all three
#   ./test.sh --fast     the optimised build only
set -euo pipefail
cd "$(dirname "$0")"
source scripts/common.sh

# "== [T s] step": the seconds since the start, so a CI log shows where its time goes.
step() { echo "== [${SECONDS} s] $*"; }

fast=0
if [ "${1:-}" = "--fast" ]; then fast=1; fi
ensure_packages "${HYSERVO_PACKAGES[@]}" "${HYSERVO_TEST_PACKAGES[@]}"
presets=(release)
if [ "$fast" -eq 0 ]; then
  presets+=(sanitize)
  ensure_packages "${HYSERVO_FUZZ_PACKAGES[@]}"
fi

for p in "${presets[@]}"; do
  step "build: preset $p"
  build_preset "$p"
  step "test: preset $p"
  ctest --preset "$p" -j "$(nproc)"
done

if [ "$fast" -eq 0 ]; then
  step "static checks: clang-format, cppcheck, clang-tidy"
  scripts/lint.sh
fi

if [ "$fast" -eq 0 ]; then
  step "build: preset fuzz (clang, libFuzzer)"
  build_preset fuzz
  mkdir -p build/fuzz/artifacts
  # fuzz_scenario: the parser and validator; fuzz_run: an accepted scenario run for a bounded
  # number of substeps (a hang past -timeout or memory past -rss_limit_mb is a finding);
  # fuzz_partial: a shard's partial result read whole, while parsed and streamed: the same outcome;
  # fuzz_python_entry: the scenario calls the Python module makes (text, overrides, a key);
  # fuzz_fmu: the FMU's FMI functions in fuzzed order with fuzzed values (bytes, no dictionary).
  for target in fuzz_scenario fuzz_run fuzz_partial fuzz_python_entry fuzz_fmu; do
    corpus=tests/fuzz/corpus dict=(-dict=tests/fuzz/scenario.dict)
    if [ "$target" = fuzz_partial ]; then corpus=tests/fuzz/partials dict=(-dict=tests/fuzz/partial.dict); fi
    if [ "$target" = fuzz_python_entry ]; then corpus=tests/fuzz/python-entry; fi
    if [ "$target" = fuzz_fmu ]; then corpus=tests/fuzz/fmu-calls dict=(); fi
    step "$target on every input a campaign ever stopped on (tests/fuzz/regressions)"
    build/fuzz/$target -timeout=10 -rss_limit_mb=2048 tests/fuzz/regressions/* 2>&1 | tail -n 2
    step "fuzz $target for ${HYSERVO_FUZZ_SECONDS:-30} s"
    work=$(mktemp -d)
    cp "$corpus"/* "$work/"
    # Any crash, sanitizer report or hang fails the run; the input is left as crash-*/timeout-*
    # in build/fuzz/artifacts/ and belongs in tests/fuzz/regressions/ once fixed.
    build/fuzz/$target "$work" "${dict[@]}" \
      -max_total_time="${HYSERVO_FUZZ_SECONDS:-30}" -timeout=10 -rss_limit_mb=2048 \
      -artifact_prefix=build/fuzz/artifacts/ -print_final_stats=1 2>&1 | tail -n 12
    rm -rf "$work"
    echo "$target: no crash"
  done
  # The CLI built by clang with LLVM's libc++ and the release build's (GCC, libstdc++) must write
  # the same study, run and replay byte for byte; on a processor that runs x86-64-v3 code (AVX2,
  # FMA; glibc's loader tells) the clang build is also built for it (HYSERVO_ARCH=x86-64-v3), so
  # that the same comparison covers that option.
  arch=()
  if /lib64/ld-linux-x86-64.so.2 --help 2>/dev/null | grep 'x86-64-v3 (supported' >/dev/null; then
    arch=(-DHYSERVO_ARCH=x86-64-v3)
  fi
  step "build: preset libcxx (clang, libc++; library and CLI) ${arch[*]:-}"
  build_preset libcxx "${arch[@]}"
  step "the same files from clang/libc++ and GCC/libstdc++"
  bash tests/stdlib_compare.sh build/release/hyservo build/libcxx/hyservo .
fi
step "all tests passed"
