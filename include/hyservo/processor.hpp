// Code compiled twice and chosen at run time: the lanes engine (simulate_together, hence a Monte
// Carlo study) and the controllers' lanes (Controller::lanes) are compiled once for the x86-64
// baseline and once more with AVX2, FMA, BMI1 and BMI2 enabled, and the second is run where the
// processor has them (bench/README.md: a study run 5-6 % faster). Both give the same numbers bit
// for bit: no multiply-add is fused (-ffp-contract=off holds for every function), and GCC and
// Clang do not reorder floating-point arithmetic without -ffast-math, so wider registers and the
// VEX encoding change only how fast the same IEEE operations run. Only a function marked
// HYSERVO_AVX2_CODE, and what the compiler inlines into it, is compiled for AVX2; an inline
// function it calls but does not inline stays the baseline's, so no baseline caller can end up in
// AVX2 code (as it could if whole files were built with -march and their inline functions merged).
#pragma once

namespace hyservo {

/// Whether the lanes run their AVX2 code: the processor has AVX2, FMA, BMI1 and BMI2, the
/// environment variable HYSERVO_AVX2 is not 0 when first asked, and set_lanes_use_avx2(false) has
/// not been called since. Always false off x86-64 or with a compiler other than GCC or Clang.
bool lanes_use_avx2() noexcept;

/// Turns the AVX2 code of the lanes off, or back on where the processor has it: the results are
/// the same bit for bit either way (for tests and comparisons). Takes effect for lanes made and
/// groups run after the call.
void set_lanes_use_avx2(bool on) noexcept;

}  // namespace hyservo

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
/// Compiles the function it marks (and what is inlined into it) with AVX2, FMA, BMI1 and BMI2.
/// Only instruction sets, not -march: GCC inlines a baseline function into it only when the
/// processor model and tuning are the same.
#define HYSERVO_AVX2_CODE __attribute__((target("avx2,fma,bmi,bmi2")))
#define HYSERVO_HAS_AVX2_CODE 1
#else
#define HYSERVO_AVX2_CODE
#define HYSERVO_HAS_AVX2_CODE 0
#endif
