// SRISE's design conditions on the design model (7), from θn and the gains alone: c1…c5 of (15),
// Λ of (20) with Theorem 1's condition (Λ positive definite), the analytic bounds on γ1 kr1 and a
// grid search for gains that make Λ positive definite. Derivations: docs/theory.md. The checks
// that need a scenario (the bound (13) against u_sat, the β condition (17), the identity (22))
// are theory.hpp's.
#pragma once

#include <array>
#include <limits>
#include <vector>

#include "hyservo/control/srise.hpp"
#include "hyservo/core/parameters.hpp"

namespace hyservo {

/// Which c1…c5 to use: the ones derived in docs/theory.md, or the paper's (15) as printed.
/// They differ in c2 only: the paper prints [θ1n(k1+k2+k3+kr2) + θ3n + k3] γ1 kr1 where the
/// derivation gives [θ1n(k1+k2+k3+kr2) − θ3n − k3] γ1 kr1 (tests/test_theory.cpp shows the printed
/// one fails the identity (22) and the derived one passes).
enum class Coefficients { derived, printed };

/// c1…c5 of (15), with θ = θn (the design model (7)):
///   c1 = θ1(k1+k2+k3) − (θ1 − 1) γ1 kr1 − θ3
///   c2 = [θ1(k1+k2+k3+kr2) − θ3 − k3] γ1 kr1 − θ1(k1k3+k2k3+k3²+k1k2+k1²+k2²) − θ2 + θ3(k1+k2+k3)
///   c3 = θ1(k1k2²+k1²k2+k2³+k1³) + θ2(k1+k2) − θ3(k1²+k1k2+k2²)
///   c4 = θ3 k1³ − θ1 k1⁴ − θ2 k1²
///   c5 = θ1(k1k2+k1²+k2²+k1kr2+k2kr2+kr2²) + θ2 − θ3(k1+k2+kr2)
struct LyapunovCoefficients {
  double c1 = 0, c2 = 0, c3 = 0, c4 = 0, c5 = 0;
};
LyapunovCoefficients coefficients_15(const Theta& nominal, const SriseGains& g,
                                     Coefficients which = Coefficients::derived) noexcept;

/// Λ of (20), symmetric (the misprints in docs/paper-reproduction.md: Λ(4,2) = Λ(2,4) = +1/2), for
/// z = [z1, z2, z3, tanh z_f, r]:
///   [ k1    −1/2   0          0          −c4/2     ]
///   [ −1/2  k2     −1/2       1/2        −c3/2     ]
///   [ 0     −1/2   k3         γ1kr1/2    −(c2+1)/2 ]
///   [ 0     1/2    γ1kr1/2    kr2        −c5/2     ]
///   [ −c4/2 −c3/2  −(c2+1)/2  −c5/2      γ1kr1 − c1 ]
/// Theorem 1 asks for Λ positive definite.
struct LambdaAnalysis {
  std::array<std::array<double, 5>, 5> matrix{};
  std::array<double, 5> eigenvalues{};  ///< ascending
  double lambda_min = 0.0;
  bool positive_definite = false;
};
LambdaAnalysis lambda_20(const LyapunovCoefficients& c, const SriseGains& g);
LambdaAnalysis lambda_20(const Theta& nominal, const SriseGains& g,
                         Coefficients which = Coefficients::derived);

/// For the scenario's k1, k2, k3: a grid search over kr1 ∈ [1e-8, 1e14], kr2 ∈ [1e-3, 1e12]
/// (log-spaced, 6 points a decade) and γ1 (8 values in (0, u_sat − S] when (13) can hold, else
/// the scenario's γ1) for the largest λ_min(Λ).
struct GainSearch {
  bool found = false;  ///< some point of the grid makes Λ positive definite
  double kr1 = 0, kr2 = 0, gamma1 = 0;
  double lambda_min = 0;  ///< the best λ_min over the grid (negative when none is PD)
  double kr1_min = 0, kr1_max = 0, kr2_min = 0, kr2_max = 0;  ///< the searched ranges
  int points = 0;
};
/// The grid search for given θn, base gains (k1, k2, k3, β kept) and γ1 candidates
/// (theory.hpp has the one over a scenario's).
GainSearch search_positive_definite_lambda(const Theta& nominal, const SriseGains& base,
                                           const std::vector<double>& gamma1_candidates,
                                           int points_per_decade = 6);

/// The analytic verdict on Λ of (20) (docs/theory.md §4). γ1 and kr1 enter Λ and c1…c5 only as
/// g = γ1 kr1. With Σk = k1 + k2 + k3, b = θ1n(k1 + k2) − θ3n, a = θ1n(k1k2 + k1² + k2²) + θ2n −
/// θ3n(k1 + k2), three 2×2 principal minors must be positive:
///   (1,5): g > g_lower = c4²/(4 k1 θ1n) + Σk − θ3n/θ1n
///   (3,4) and (4,5), when a ≥ 0: g < g_upper = max(θ3n/θ1n, √(8 k3 max(0, −b)/θ1n),
///                                                 (512 q² k3³/θ1n)^(1/5)),  q = 1 (b ≥ 0), 2 (b <
///                                                 0).
/// Both are necessary conditions: g_lower ≥ g_upper proves that no γ1, kr1, kr2 > 0 makes Λ
/// positive definite for these k1, k2, k3; g_lower < g_upper proves nothing either way.
struct LambdaBounds {
  double g_lower = 0;                                        ///< from the (1,5) minor
  double g_upper = std::numeric_limits<double>::infinity();  ///< from (3,4) and (4,5); ∞ if a < 0
  double a = 0, b = 0;
  int q = 1;
  bool upper_applies = false;         ///< a ≥ 0, so g_upper is a proven cap
  bool no_positive_definite = false;  ///< upper_applies and g_lower ≥ g_upper
};
LambdaBounds lambda_20_bounds(const Theta& nominal, double k1, double k2, double k3) noexcept;

}  // namespace hyservo
