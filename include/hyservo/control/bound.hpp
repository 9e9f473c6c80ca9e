// The input bound (13) and the valve sizing that makes it hold (docs/consistent-benchmark.md).
#pragma once

#include "hyservo/core/parameters.hpp"
#include "hyservo/core/trajectory.hpp"

namespace hyservo {

/// (13): |u| ≤ θ1n sup|x⃛1d| + θ2n sup|ẋ1d| + θ3n sup|ẍ1d| + γ1 = ū, the suprema taken over the
/// horizon, sampled at `sample_period_s` (the controller's period: the samples the controller
/// evaluates u_a at). `max_abs_feedforward_V` is sup |u_a| itself, which is ≤ the sum of suprema.
struct FeedforwardBound {
  double jerk_term_V = 0.0;          ///< θ1n sup|x⃛1d|
  double velocity_term_V = 0.0;      ///< θ2n sup|ẋ1d|
  double acceleration_term_V = 0.0;  ///< θ3n sup|ẍ1d|
  double sum_of_suprema_V = 0.0;     ///< the three terms added
  double max_abs_feedforward_V = 0.0;
  double gamma1_V = 0.0;
  double u_bar_V = 0.0;  ///< sum_of_suprema_V + γ1
};

/// The suprema are taken over the samples k·T_s, k = 0 … horizon/T_s. A stop request
/// (interrupt.hpp) ends a long scan early with the suprema of the samples so far (the caller's
/// runs are then interrupted too and their results not used).
FeedforwardBound feedforward_bound(const Theta& nominal, const Trajectory& trajectory,
                                   double horizon_s, double sample_period_s, double gamma1_V);

/// The flow gain k_g for which (13) holds with equality, ū = u_sat, for the given trajectory:
/// every θi is proportional to 1/k_g, so k_g = k_g,p · S(p) / (u_sat − γ1), where S(p) is the sum
/// of suprema of (13) computed with p. Throws std::invalid_argument if u_sat ≤ γ1 (then no k_g
/// can make (13) hold) or the trajectory is at rest throughout.
double flow_gain_for_bound(const PlantParameters& p, const Trajectory& trajectory, double horizon_s,
                           double sample_period_s, double u_sat_V, double gamma1_V);

}  // namespace hyservo
