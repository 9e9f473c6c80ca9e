// The paper's guarantees as code: the bound (13), c1…c5 of (15), Λ of (20) and Theorem 1's
// condition, the β condition (17) with σ1, σ2 of Assumption 3 estimated along a run, and a
// numerical check of the Lyapunov identity (22). Derivations: docs/theory.md.
#pragma once

#include <array>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "hyservo/bound.hpp"
#include "hyservo/controller.hpp"
#include "hyservo/parameters.hpp"
#include "hyservo/scenario.hpp"
#include "hyservo/srise.hpp"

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

/// (13) against u_sat: holds when ū ≤ u_sat; otherwise the largest γ1 that would satisfy it,
/// u_sat − (sum of suprema), if that is positive.
struct Bound13Check {
  FeedforwardBound bound;
  double u_sat_V = 0.0;
  bool holds = false;
  std::optional<double> largest_gamma1_V;  ///< empty when no γ1 > 0 can satisfy (13)
};
Bound13Check check_bound13(const Scenario& s);

/// Assumption 3 and (17). The total disturbance of (7) is reconstructed at every controller
/// sample of an SRISE run of the scenario (full plant, saturation as in the scenario) as
///   Δ = θ1n ẋ3 − u + θ2n x2 + θ3n x3,
/// with x2, x3 the true velocity and acceleration, u the applied input over the period that
/// starts at the sample, and ẋ3 the true jerk from the plant model, ẋ3 = (A Ṗ_L − B ẋ2 − ḟ)/m
/// (true parameters). Δ̇ and Δ̈ are central differences of that sequence at T_s; σ1 and
/// σ2 are the largest |Δ̇|, |Δ̈| over the samples, leaving out the samples within 2 periods of a
/// disturbance window's ends, where ḟ (and so Δ) jumps and Assumption 3 fails in the strict sense
/// (the jump is reported). β_min = (σ1 + σ2/k3)/γ1.
struct BetaCondition {
  double sigma1_V_per_s = 0.0;
  double sigma2_V_per_s2 = 0.0;
  double beta_min = 0.0;
  double beta = 0.0;
  bool holds = false;
  double largest_jump_V = 0.0;  ///< largest one-sample change of Δ at a window end (0 if none)
  bool run_completed = true;
};
BetaCondition check_beta_condition(const Scenario& s);

/// (22) checked numerically: on the design model (the linear plant with the nominal parameters,
/// so Δ = δ of (5)), no saturation, the scenario's SRISE gains, trajectory and disturbance,
/// V1 = ½(z1² + z2² + z3² + θ1n r² + tanh² z_f) must satisfy
///   dV1/dt = −zᵀΛz + r (Δ̇ − γ1 β sign z3).
/// The run starts from a position error (1 mm by default) so that every error mode is excited.
/// At every sample the right limit of each signal is used (r needs the jerk, which jumps with the
/// held input); the residual of period k is (V_{k+1} − V_k)/T_s − ½(RHS_k + RHS_{k+1}). Reported
/// per period T_s as rms(residual)/rms(RHS). It must shrink as T_s shrinks (it is O(T_s ω_h), so
/// T_s well below 1/ω_h is needed) when the coefficients are right, and stall at a floor when one
/// is wrong. Periods where (22) does not apply are left out: where the projection of tanh z_f or
/// tanh v is active (v = ±∞: outside the paper's analysis), and those holding a disturbance
/// window's end (Δ jumps). When more than half of the periods are left out the check is not
/// applicable (`applicable` = false) and says nothing.
struct IdentityCheck {
  std::vector<double> periods_s;
  std::vector<double> relative_residual;
  std::vector<double> used_fraction;  ///< share of the periods the residual was taken over
  double initial_position_error_m = 0.0;
  bool converges = false;   ///< each halving of T_s cut the residual by at least 1.5×
  bool applicable = false;  ///< at least half of the periods were usable at every T_s
};
IdentityCheck check_lyapunov_identity(const Scenario& s, Coefficients which = Coefficients::derived,
                                      double horizon_s = 12.0,
                                      const std::vector<double>& periods_s = {1e-4, 5e-5, 2.5e-5},
                                      double initial_position_error_m = 1e-3);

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
GainSearch search_positive_definite_lambda(const Scenario& s, int points_per_decade = 6);
/// The same search for given θn, base gains (k1, k2, k3, β kept) and γ1 candidates.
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

/// Everything `hyservo check` reports.
struct TheoryReport {
  std::string scenario;
  Theta theta_nominal;
  double hydraulic_natural_frequency_rad_per_s = 0;
  DesignModelModes modes;
  Bound13Check bound13;
  std::optional<LyapunovCoefficients> coefficients;  ///< when the scenario has SRISE
  std::optional<LambdaAnalysis> lambda;
  std::optional<BetaCondition> beta;
  std::optional<IdentityCheck> identity;
  std::optional<LambdaBounds> bounds;     ///< the analytic verdict on Λ (when SRISE is there)
  std::optional<GainSearch> search;       ///< the numerical cross-check of `bounds`
  bool theorem1_conditions_hold = false;  ///< Λ PD and (17)
};
TheoryReport check_theory(const Scenario& s, bool with_identity = true);

/// The report as `hyservo check` prints it (one numbered line per check).
std::string theory_text(const TheoryReport& report);

}  // namespace hyservo
