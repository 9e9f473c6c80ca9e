#include "hyservo/theory/theory.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "hyservo/engine/simulator.hpp"

namespace hyservo {
namespace {

constexpr double sign(double x) noexcept {
  return x > 0.0 ? 1.0 : (x < 0.0 ? -1.0 : 0.0);
}

SriseGains require_srise(const Scenario& s) {
  const std::optional<SriseGains> g = srise_gains(s);
  if (!g) throw std::invalid_argument(s.source + ": the scenario defines no SRISE gains");
  return *g;
}

SimulationResult run_srise(const PlantModel& plant, const PlantParameters& nominal,
                           const Scenario& s, const SimulationConfig& cfg) {
  SriseController c(theta_from(nominal), require_srise(s), cfg.period_s);
  return simulate(plant, nominal, c, s.trajectory, s.disturbance, cfg);
}

// The true jerk ẋ3 = (A Ṗ_L − B ẋ2 − ḟ)/m at a sample, from the plant model's derivative.
double jerk(const PlantModel& plant, const PlantState& x, double u, double f, double df) {
  const std::optional<PlantDerivative> d = plant.runner().design_derivative(x, u, f);
  if (!d) {
    throw std::invalid_argument(
        std::string("the theory checks need a plant whose state is (y, y', P_L), for the Delta of "
                    "(5) along a run; plant model '") +
        plant.name() + "' has " + std::to_string(plant.state_size()) +
        " states (with [plant.spool], [plant.friction] or [plant.end_stops] the true plant has "
        "dynamics (5) does not: check the scenario without them)");
  }
  const PlantParameters& q = plant.parameters();
  return (q.area_m2 * d->dpL - q.viscous_friction_N_s_per_m * d->dv - df) / q.mass_kg;
}

// The ends of the disturbance windows, where ḟ and so Δ jump.
std::vector<double> window_edges(const Disturbance& d) {
  std::vector<double> edges;
  for (const auto& c : d.components()) {
    if (const auto* w = std::get_if<WindowSineDisturbance>(&c)) {
      edges.push_back(w->start_s);
      edges.push_back(w->end_s);
    }
  }
  return edges;
}

}  // namespace

std::optional<SriseGains> srise_gains(const Scenario& s) {
  return gains_of<SriseGains>(s, "srise", kSriseGainFields);
}

Bound13Check check_bound13(const Scenario& s) {
  const std::optional<SriseGains> g = srise_gains(s);
  const double gamma1 = g ? g->gamma1 : 0.0;
  Bound13Check b;
  b.bound = feedforward_bound(nominal_theta(s), s.trajectory, s.simulation.horizon_s,
                              s.simulation.period_s, gamma1);
  b.u_sat_V = s.simulation.u_sat_V;
  b.holds = b.bound.u_bar_V <= b.u_sat_V;
  const double room = b.u_sat_V - b.bound.sum_of_suprema_V;
  if (room > 0.0) b.largest_gamma1_V = room;
  return b;
}

BetaCondition check_beta_condition(const Scenario& s) {
  const SriseGains& g = require_srise(s);
  SimulationConfig cfg = s.simulation;
  cfg.record = true;
  cfg.record_every = 1;
  cfg.acceleration = AccelerationMeasurement::true_state;
  const PlantModel plant = make_plant(s);
  const Theta n = nominal_theta(s);
  const std::vector<double> edges = window_edges(s.disturbance);
  const double T = cfg.period_s;

  // Δ at each sample, and its central differences, as the run goes: three samples are kept, so
  // memory does not grow with the horizon.
  struct DeltaSink final : SeriesSink {
    const Scenario& s;
    const PlantModel& plant;
    const Theta& n;
    const std::vector<double>& edges;
    double T;
    BetaCondition b;
    double d[3] = {0, 0, 0}, t[3] = {0, 0, 0};
    long seen = 0;
    DeltaSink(const Scenario& sc, const PlantModel& pm, const Theta& th,
              const std::vector<double>& e, double period)
        : s(sc), plant(pm), n(th), edges(e), T(period) {}
    // columns: time_s, x1d_m, x1_m, x2_m_per_s, x3_m_per_s2, z1_m, u_cmd_V, u_V, f_N, pL_Pa, ...
    void begin(const std::vector<std::string>&) override {}
    void row(std::span<const double> v) override {
      const DisturbanceSample dist = s.disturbance.evaluate(v[0]);
      const double dx3 = jerk(plant, PlantState{v[2], v[3], v[9]}, v[7], dist.f_N, dist.df_N_per_s);
      d[0] = d[1];
      d[1] = d[2];
      d[2] = n.theta1 * dx3 - v[7] + n.theta2 * v[3] + n.theta3 * v[4];
      t[0] = t[1];
      t[1] = t[2];
      t[2] = v[0];
      if (++seen < 3) return;
      // The middle sample; left out within 2 periods of a window's end, where ḟ jumps.
      const bool near_edge = std::any_of(edges.begin(), edges.end(),
                                         [&](double e) { return std::fabs(t[1] - e) <= 2.5 * T; });
      if (near_edge) {
        b.largest_jump_V = std::max(b.largest_jump_V, std::fabs(d[2] - d[1]));
        return;
      }
      b.sigma1_V_per_s = std::max(b.sigma1_V_per_s, std::fabs((d[2] - d[0]) / (2 * T)));
      b.sigma2_V_per_s2 =
          std::max(b.sigma2_V_per_s2, std::fabs((d[2] - 2 * d[1] + d[0]) / (T * T)));
    }
    void end(bool) override {}
  } sink(s, plant, n, edges, T);

  SriseController c(n, g, cfg.period_s);
  const SimulationResult r =
      simulate(plant, s.nominal_parameters, c, s.trajectory, s.disturbance, cfg, nullptr, &sink);
  BetaCondition b = sink.b;
  b.run_completed = r.completed;
  b.beta = g.beta;
  b.beta_min = (b.sigma1_V_per_s + b.sigma2_V_per_s2 / g.k3) / g.gamma1;
  b.holds = b.beta >= b.beta_min;
  return b;
}

namespace {

// V of (21) and the right-hand side of (22) at every recorded sample of an SRISE run on the
// design model (the run's series: x1, x2, x3, u, P_L, tanh z_f, tanh v).
struct IdentityTerms {
  std::vector<double> V, rhs;
};

IdentityTerms identity_terms(const Scenario& s, const PlantModel& plant, const Theta& n,
                             const SriseGains& g, const LambdaAnalysis& lam, const TimeSeries& ts) {
  const PlantParameters& p = s.nominal_parameters;
  const double kf = p.area_m2 * p.flow_gain_m3_per_s_V;
  const double vf = p.total_volume_m3 / (4.0 * kf * p.bulk_modulus_Pa);
  const auto& t = ts.signal("time_s");
  const auto& x1 = ts.signal("x1_m");
  const auto& x2 = ts.signal("x2_m_per_s");
  const auto& x3 = ts.signal("x3_m_per_s2");
  const auto& u = ts.signal("u_V");
  const auto& pl = ts.signal("pL_Pa");
  const auto& q = ts.signal("tanh_zf");
  const std::size_t rows = ts.rows();
  IdentityTerms out{std::vector<double>(rows), std::vector<double>(rows)};
  for (std::size_t k = 0; k < rows; ++k) {
    const ReferenceSample ref = evaluate(s.trajectory, t[k]);
    const DisturbanceSample d = s.disturbance.evaluate(t[k]);
    const double dx3 = jerk(plant, PlantState{x1[k], x2[k], pl[k]}, u[k], d.f_N, d.df_N_per_s);
    const double z1 = x1[k] - ref.x_m, dz1 = x2[k] - ref.v_m_per_s;
    const double ddz1 = x3[k] - ref.a_m_per_s2, dddz1 = dx3 - ref.j_m_per_s3;
    const double z2 = dz1 + g.k1 * z1, dz2 = ddz1 + g.k1 * dz1, ddz2 = dddz1 + g.k1 * ddz1;
    const double z3 = dz2 + g.k2 * z2 + q[k];
    const double dq = -g.gamma1 * g.kr1 * z3 - g.kr2 * q[k];
    const double r3 = ddz2 + g.k2 * dz2 + dq + g.k3 * z3;  // r = ż3 + k3 z3
    out.V[k] = 0.5 * (z1 * z1 + z2 * z2 + z3 * z3 + n.theta1 * r3 * r3 + q[k] * q[k]);
    const std::array<double, 5> z{z1, z2, z3, q[k], r3};
    double quad = 0.0;
    for (std::size_t i = 0; i < 5; ++i) {
      for (std::size_t j = 0; j < 5; ++j) quad += z[i] * lam.matrix[i][j] * z[j];
    }
    const double ddelta = -p.leakage_m5_per_N_s * d.df_N_per_s / kf - vf * d.d2f_N_per_s2;
    out.rhs[k] = -quad + r3 * (ddelta - g.gamma1 * g.beta * sign(z3));
  }
  return out;
}

}  // namespace

IdentityCheck check_lyapunov_identity(const Scenario& s, Coefficients which, double horizon_s,
                                      const std::vector<double>& periods_s,
                                      double initial_position_error_m) {
  const SriseGains& g = require_srise(s);
  const PlantParameters& p = s.nominal_parameters;  // the design model: nominal = true
  const PlantModel plant = LinearValvePlant(p);
  const Theta n = theta_from(p);
  const LyapunovCoefficients c = coefficients_15(n, g, which);
  const LambdaAnalysis lam = lambda_20(c, g);

  const std::vector<double> edges = window_edges(s.disturbance);
  IdentityCheck out;
  out.periods_s = periods_s;
  out.initial_position_error_m = initial_position_error_m;
  for (double T : periods_s) {
    SimulationConfig cfg = s.simulation;
    cfg.period_s = T;
    cfg.horizon_s = horizon_s;
    cfg.substeps = 0;
    cfg.u_sat_V = 1e300;
    cfg.record = true;
    cfg.record_every = 1;
    cfg.acceleration = AccelerationMeasurement::true_state;
    cfg.initial.y_m += initial_position_error_m;
    const SimulationResult r = run_srise(plant, p, s, cfg);
    const TimeSeries& ts = r.series;
    const auto& t = ts.signal("time_s");
    const auto& q = ts.signal("tanh_zf");
    const auto& w = ts.signal("tanh_v");
    const std::size_t rows = ts.rows();
    const IdentityTerms terms = identity_terms(s, plant, n, g, lam, ts);
    const std::vector<double>&V = terms.V, &rhs = terms.rhs;
    // Periods where (22) does not apply: a projection of q or w active (v = ±∞), or a
    // disturbance window's end inside (Δ jumps there).
    auto excluded = [&](std::size_t k) {
      for (std::size_t j : {k, k + 1}) {
        if (std::fabs(w[j]) >= 1.0 || std::fabs(q[j]) >= 1.0) return true;
      }
      return std::any_of(edges.begin(), edges.end(),
                         [&](double e) { return e >= t[k] && e <= t[k + 1]; });
    };
    double sum_res = 0.0, sum_rhs = 0.0;
    long used = 0;
    for (std::size_t k = 0; k + 1 < rows; ++k) {
      if (excluded(k)) continue;
      const double res = (V[k + 1] - V[k]) / T - 0.5 * (rhs[k] + rhs[k + 1]);
      sum_res += res * res;
      sum_rhs += rhs[k] * rhs[k];
      ++used;
    }
    out.relative_residual.push_back(sum_rhs > 0.0 ? std::sqrt(sum_res / sum_rhs) : 0.0);
    out.used_fraction.push_back(rows > 1 ? static_cast<double>(used) / static_cast<double>(rows - 1)
                                         : 0.0);
  }
  out.converges = out.relative_residual.size() >= 2;
  for (std::size_t i = 1; i < out.relative_residual.size(); ++i) {
    if (!(out.relative_residual[i - 1] >= 1.5 * out.relative_residual[i])) out.converges = false;
  }
  out.applicable = std::all_of(out.used_fraction.begin(), out.used_fraction.end(),
                               [](double f) { return f >= 0.5; });
  return out;
}

GainSearch search_positive_definite_lambda(const Scenario& s, int points_per_decade) {
  const SriseGains& base = require_srise(s);
  const Bound13Check b13 = check_bound13(s);
  std::vector<double> gammas;
  if (b13.largest_gamma1_V) {
    for (int i = 1; i <= 8; ++i) gammas.push_back(*b13.largest_gamma1_V * i / 8.0);
  } else {
    gammas.push_back(base.gamma1);
  }
  return search_positive_definite_lambda(nominal_theta(s), base, gammas, points_per_decade);
}

std::vector<LoopCheck> check_loops(const Scenario& s) {
  std::vector<LoopCheck> loops;
  for (const std::string& name : s.controllers) {
    if (!make_controller(s, name)->linearised({}, {})) continue;
    const LinearLoop loop(s, name, s.simulation.initial.y_m);
    loops.push_back({name, loop.margins(0.1, highest_analysed_Hz(s.simulation.period_s)),
                     loop.closed_loop_spectral_radius(), loop.left_out()});
  }
  return loops;
}

TheoryReport check_theory(const Scenario& s, bool with_identity) {
  TheoryReport r;
  r.scenario = s.name;
  r.theta_nominal = nominal_theta(s);
  r.hydraulic_natural_frequency_rad_per_s =
      hydraulic_natural_frequency_rad_per_s(s.nominal_parameters);
  r.modes = design_model_modes(r.theta_nominal);
  r.bound13 = check_bound13(s);
  if (const std::optional<SriseGains> g = srise_gains(s)) {
    r.coefficients = coefficients_15(r.theta_nominal, *g);
    r.lambda = lambda_20(*r.coefficients, *g);
    r.beta = check_beta_condition(s);
    if (with_identity) r.identity = check_lyapunov_identity(s);
    r.bounds = lambda_20_bounds(r.theta_nominal, g->k1, g->k2, g->k3);
    r.search = search_positive_definite_lambda(s);
    r.theorem1_conditions_hold = r.lambda->positive_definite && r.beta->holds;
  }
  r.loops = check_loops(s);
  return r;
}

}  // namespace hyservo
