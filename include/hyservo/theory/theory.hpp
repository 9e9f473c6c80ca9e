// The paper's guarantees as code: the bound (13), c1…c5 of (15), Λ of (20) and Theorem 1's
// condition, the β condition (17) with σ1, σ2 of Assumption 3 estimated along a run, and a
// numerical check of the Lyapunov identity (22). Derivations: docs/theory.md.
#pragma once

#include <array>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "hyservo/control/bound.hpp"
#include "hyservo/control/controller.hpp"
#include "hyservo/control/srise.hpp"
#include "hyservo/control/srise_design.hpp"
#include "hyservo/core/parameters.hpp"
#include "hyservo/scenario/scenario.hpp"
#include "hyservo/theory/loop.hpp"

namespace hyservo {

/// The SRISE gains of a scenario as run (scaled), if it defines [controllers.srise].
std::optional<SriseGains> srise_gains(const Scenario& s);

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

/// search_positive_definite_lambda (srise_design.hpp) for the scenario's θn, k1, k2, k3 and β,
/// with 8 values of γ1 in (0, u_sat − S] when (13) can hold, else the scenario's γ1.
GainSearch search_positive_definite_lambda(const Scenario& s, int points_per_decade = 6);

/// Everything `hyservo check` reports.
/// A controller's loop linearised about rest (theory/loop.hpp), as a design aid beside the
/// paper's conditions: the margins of the closed form from 0.1 Hz to 0.45 / T_s.
struct LoopCheck {
  std::string controller;
  LoopMargins margins;
  double spectral_radius = 0.0;  ///< of the closed loop: < 1 is stable
  std::string left_out;          ///< what the linearisation leaves out
};
/// The loops of the scenario's controllers that offer a linearisation, in its order.
std::vector<LoopCheck> check_loops(const Scenario& s);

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
  std::vector<LoopCheck> loops;
};
TheoryReport check_theory(const Scenario& s, bool with_identity = true);

/// The report as `hyservo check` prints it (one numbered line per check).
std::string theory_text(const TheoryReport& report);

}  // namespace hyservo
