#include "hyservo/control/bound.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "hyservo/control/controller.hpp"
#include "hyservo/core/interrupt.hpp"

namespace hyservo {

FeedforwardBound feedforward_bound(const Theta& n, const Trajectory& trajectory, double horizon_s,
                                   double sample_period_s, double gamma1_V) {
  if (!(sample_period_s > 0.0 && horizon_s > 0.0)) {
    throw std::invalid_argument("feedforward_bound: horizon_s and sample_period_s must be > 0");
  }
  double sup_j = 0.0, sup_v = 0.0, sup_a = 0.0, sup_ua = 0.0;
  const long samples = std::lround(horizon_s / sample_period_s);
  for (long k = 0; k <= samples; ++k) {
    if (k % (kStopCheckPeriods * 64) == 0 && k > 0 && stop_requested()) break;  // long horizons
    const ReferenceSample r = evaluate(trajectory, static_cast<double>(k) * sample_period_s);
    sup_j = std::max(sup_j, std::fabs(r.j_m_per_s3));
    sup_v = std::max(sup_v, std::fabs(r.v_m_per_s));
    sup_a = std::max(sup_a, std::fabs(r.a_m_per_s2));
    sup_ua = std::max(sup_ua, std::fabs(feedforward_V(n, r)));
  }
  FeedforwardBound b;
  b.jerk_term_V = n.theta1 * sup_j;
  b.velocity_term_V = n.theta2 * sup_v;
  b.acceleration_term_V = n.theta3 * sup_a;
  b.sum_of_suprema_V = b.jerk_term_V + b.velocity_term_V + b.acceleration_term_V;
  b.max_abs_feedforward_V = sup_ua;
  b.gamma1_V = gamma1_V;
  b.u_bar_V = b.sum_of_suprema_V + gamma1_V;
  return b;
}

double flow_gain_for_bound(const PlantParameters& p, const Trajectory& trajectory, double horizon_s,
                           double sample_period_s, double u_sat_V, double gamma1_V) {
  const double budget = u_sat_V - gamma1_V;
  if (!(budget > 0.0)) {
    throw std::invalid_argument("no flow gain satisfies (13): u_sat - gamma1 = " +
                                std::to_string(budget) + " V leaves nothing for u_a");
  }
  const FeedforwardBound b =
      feedforward_bound(theta_from(p), trajectory, horizon_s, sample_period_s, gamma1_V);
  if (!(b.sum_of_suprema_V > 0.0)) {
    throw std::invalid_argument("flow gain sizing: the trajectory never moves, u_a = 0");
  }
  return p.flow_gain_m3_per_s_V * b.sum_of_suprema_V / budget;
}

}  // namespace hyservo
