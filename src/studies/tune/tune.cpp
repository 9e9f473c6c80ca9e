#include "hyservo/studies/tune.hpp"

#include <nlopt.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "hyservo/core/interrupt.hpp"
#include "hyservo/studies/batch.hpp"
#include "hyservo/studies/montecarlo.hpp"
#include "hyservo/theory/theory.hpp"

namespace hyservo {
namespace {

// One member of the tuning set with its input tables, built once.
struct Member {
  Scenario scenario;
  PrecomputedInputs inputs;
};

std::vector<Member> tuning_set(const Scenario& s, const TuneSettings& settings) {
  std::vector<Scenario> scenarios{s};
  for (long k = 0; k < settings.samples; ++k) {
    scenarios.push_back(
        apply_draw(s, draw_sample(s, settings.seed, static_cast<std::uint64_t>(k))));
  }
  auto substeps = [](const Scenario& x) { return run_substeps(x); };
  const PrecomputedInputs reference = precompute_inputs(
      s.trajectory, Disturbance{}, s.simulation, substeps(s), thread_count(settings.threads));
  // Each member's sensor noise drawn once for all evaluations (bitwise what the loop draws), as
  // long as the set's noise tables stay within the table budget.
  const bool noise_tables = static_cast<double>(sensor_noise_bytes(s.simulation)) *
                                static_cast<double>(scenarios.size()) <=
                            static_cast<double>(kPrecomputeBudgetBytes);
  std::vector<Member> set;
  for (Scenario& x : scenarios) {
    PrecomputedInputs in = precompute_force(reference, x.disturbance, substeps(x));
    if (noise_tables && !x.simulation.sensors.noise_free()) {
      in = with_sensor_noise(std::move(in), x.simulation.sensors, thread_count(settings.threads));
    }
    set.push_back(Member{std::move(x), std::move(in)});
  }
  return set;
}

// The worst margins over the set's linearised loops, and whether they meet the settings.
void judge_margins(const std::vector<Member>& set, const TuneSettings& settings,
                   const GainSet& gains, TuneEvaluation& e) {
  double pm = std::numeric_limits<double>::infinity(), gm = pm, ms = 0.0, rho = 0.0;
  for (const Member& m : set) {
    const Scenario x = with_gains(m.scenario, settings.controller, gains);
    const LinearLoop loop(x, settings.controller, x.simulation.initial.y_m);
    const LoopMargins l = loop.margins(0.1, highest_analysed_Hz(x.simulation.period_s), 100);
    pm = std::min(pm, l.phase_margin_deg);
    gm = std::min(gm, l.gain_margin_dB);
    ms = std::max(ms, l.peak_sensitivity);
    rho = std::max(rho, loop.closed_loop_spectral_radius());
  }
  e.phase_margin_deg = pm;
  e.gain_margin_dB = gm;
  e.peak_sensitivity = ms;
  e.spectral_radius = rho;
  e.margins_ok = rho < 1.0 &&
                 (!settings.min_phase_margin_deg || pm >= *settings.min_phase_margin_deg) &&
                 (!settings.min_gain_margin_dB || gm >= *settings.min_gain_margin_dB) &&
                 (!settings.max_peak_sensitivity || ms <= *settings.max_peak_sensitivity);
}

TuneEvaluation evaluate_on(const std::vector<Member>& set, const Scenario& base,
                           const TuneSettings& settings, const GainSet& gains) {
  std::vector<Metrics> metrics(set.size());
  std::vector<char> completed(set.size(), 0);
  parallel_for_each_index(set.size(), settings.threads, [&](std::size_t i) {
    const Scenario x = with_gains(set[i].scenario, settings.controller, gains);
    SimulationConfig cfg = x.simulation;
    cfg.record = false;
    try {
      const std::unique_ptr<Controller> c = make_controller(x, settings.controller);
      const SimulationResult r = simulate(make_plant(x), x.nominal_parameters, *c, x.trajectory,
                                          x.disturbance, cfg, &set[i].inputs);
      metrics[i] = r.metrics;
      completed[i] = r.completed ? 1 : 0;
    } catch (const std::exception&) {
      completed[i] = 0;
    }
  });

  TuneEvaluation e;
  double rms_sum = 0;
  for (std::size_t i = 0; i < set.size(); ++i) {
    e.all_completed = e.all_completed && completed[i];
    e.max_abs_error_mm = std::max(e.max_abs_error_mm, 1e3 * metrics[i].max_abs_error_m);
    rms_sum += 1e3 * metrics[i].rms_error_m;
    e.max_abs_u_cmd_V = std::max(e.max_abs_u_cmd_V, metrics[i].max_abs_u_cmd_V);
    e.max_u_cmd_variation_V_per_s =
        std::max(e.max_u_cmd_variation_V_per_s, metrics[i].u_cmd_variation_V_per_s);
  }
  e.mean_rms_error_mm = rms_sum / static_cast<double>(set.size());
  e.objective_mm =
      settings.objective == TuneObjective::max_error ? e.max_abs_error_mm : e.mean_rms_error_mm;
  if (!e.all_completed || !std::isfinite(e.objective_mm)) e.objective_mm = 1e3;
  e.within_u_sat = settings.allow_saturation || e.max_abs_u_cmd_V <= base.simulation.u_sat_V;
  e.no_chattering = e.max_u_cmd_variation_V_per_s <= settings.max_variation_V_per_s;
  const ControllerSpec& spec = controller_spec(settings.controller);
  if (spec.design_margin || spec.command_bound) {
    const Scenario x = with_gains(base, settings.controller, gains);
    const ControllerContext context = controller_context(x);
    const std::vector<double>& g = x.find_controller(settings.controller)->gains;
    if (spec.design_margin) {
      e.lambda_min = spec.design_margin(context, g);
      e.lambda_ok = !settings.require_lambda_pd || !e.lambda_min || *e.lambda_min > 0.0;
    }
    if (spec.command_bound) {
      e.command_bound_V = spec.command_bound(context, g);
      e.bound_ok = !e.command_bound_V || *e.command_bound_V <= base.simulation.u_sat_V;
    }
  }
  if (settings.margins_constrained()) judge_margins(set, settings, gains, e);
  return e;
}

const char* result_name(nlopt::result r) {
  switch (r) {
    case nlopt::SUCCESS:
      return "success";
    case nlopt::STOPVAL_REACHED:
      return "stopval reached";
    case nlopt::FTOL_REACHED:
      return "ftol reached";
    case nlopt::XTOL_REACHED:
      return "xtol reached (the step fell below 1e-3 in every gain)";
    case nlopt::MAXEVAL_REACHED:
      return "evaluation budget used";
    case nlopt::MAXTIME_REACHED:
      return "time limit";
    default:
      return "stopped";
  }
}

}  // namespace

TuneEvaluation evaluate_gains(const Scenario& s, const TuneSettings& settings,
                              const GainSet& gains) {
  return evaluate_on(tuning_set(s, settings), s, settings, gains);
}

namespace {

// The search coordinates of each gain: log10 of the gain, ±2 decades around the start, or a
// bound in volts (SRISE's γ1) as it is, on [0.05, 1] u_sat.
struct SearchSpace {
  GainSet start;
  std::vector<bool> linear;
  std::vector<double> x0, lo, hi, step;

  SearchSpace(const GainSet& before, const ControllerSpec& spec, double u_sat)
      : start(before), linear(before.names.size()) {
    const std::size_t n = before.names.size();
    x0.resize(n), lo.resize(n), hi.resize(n), step.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      linear[i] =
          spec.fields[*field_index(spec.fields, before.names[i])].tune == TuneScale::up_to_u_sat;
      const double v = before.values[i];
      if (linear[i]) {
        lo[i] = 0.05 * u_sat;
        hi[i] = u_sat;
        x0[i] = std::clamp(v, lo[i], hi[i]);
        step[i] = 0.1 * u_sat;
      } else {
        x0[i] = std::log10(v);
        lo[i] = x0[i] - 2.0;
        hi[i] = x0[i] + 2.0;
        step[i] = 0.25;
      }
    }
  }
  GainSet gains_at(const double* x) const {
    GainSet g = start;
    for (std::size_t i = 0; i < linear.size(); ++i) {
      g.values[i] = linear[i] ? x[i] : std::pow(10.0, x[i]);
    }
    return g;
  }
};

// The constraint terms, each <= 0 when met; λ_min enters through asinh, a scale COBYLA can step
// on across the decades λ_min spans.
struct Constraints {
  double u_sat;
  double v_max;
  bool require_lambda_pd;
  const TuneSettings* settings;
  // The margin terms, relative (a margin that does not exist, +∞, is met); an unstable loop
  // violates them all by its spectral radius.
  double margins(const TuneEvaluation& e) const {
    if (!e.spectral_radius) return -1.0;
    double v = -1.0;
    auto worst = [&](double term) { v = std::max(v, term); };
    const TuneSettings& t = *settings;
    if (t.min_phase_margin_deg)
      worst((*t.min_phase_margin_deg - *e.phase_margin_deg) /
            std::max(1.0, *t.min_phase_margin_deg));
    if (t.min_gain_margin_dB && std::isfinite(*e.gain_margin_dB))
      worst((*t.min_gain_margin_dB - *e.gain_margin_dB) / std::max(1.0, *t.min_gain_margin_dB));
    if (t.max_peak_sensitivity)
      worst((*e.peak_sensitivity - *t.max_peak_sensitivity) / *t.max_peak_sensitivity);
    if (*e.spectral_radius >= 1.0) worst(*e.spectral_radius);
    return v;
  }
  double over_u_sat(const TuneEvaluation& e) const {
    return settings->allow_saturation ? -1.0 : (e.max_abs_u_cmd_V - u_sat) / u_sat;
  }
  double chattering(const TuneEvaluation& e) const {
    return (e.max_u_cmd_variation_V_per_s - v_max) / v_max;
  }
  static double not_pd(const TuneEvaluation& e) {
    return e.lambda_min ? -std::asinh(*e.lambda_min) : -1.0;
  }
  double bound_over_u_sat(const TuneEvaluation& e) const {
    return e.command_bound_V ? (*e.command_bound_V - u_sat) / u_sat : -1.0;
  }
  // How far from feasible: the sum of the violated terms (10 for a run that did not complete).
  double violation(const TuneEvaluation& e) const {
    double v = std::max(0.0, over_u_sat(e)) + std::max(0.0, chattering(e)) +
               std::max(0.0, bound_over_u_sat(e)) + std::max(0.0, margins(e));
    if (require_lambda_pd) v += std::max(0.0, not_pd(e));
    if (!e.all_completed) v += 10.0;
    return v;
  }
};

// The evaluations so far: the last (NLopt asks for the objective and each constraint at the same
// x) and the best: the feasible one of least objective, else the least infeasible.
struct Search {
  std::vector<double> last_x;
  TuneEvaluation last;
  int evaluations = 0;
  bool have_feasible = false;
  double best_objective = std::numeric_limits<double>::infinity();
  double least_violation = std::numeric_limits<double>::infinity();
  GainSet best;
  TuneEvaluation best_evaluation;

  void record(const GainSet& g, const Constraints& c) {
    const TuneEvaluation& e = last;
    if (e.feasible() && e.objective_mm < best_objective) {
      have_feasible = true;
      best_objective = e.objective_mm;
      best = g;
      best_evaluation = e;
    } else if (!have_feasible && c.violation(e) < least_violation) {
      least_violation = c.violation(e);
      best = g;
      best_evaluation = e;
    }
  }
};

// The result from the search, or the start itself when it is the best feasible point.
void finish_result(TuneResult& result, const Search& search) {
  result.evaluations = search.evaluations;
  result.found_feasible = search.have_feasible;
  result.after = search.evaluations ? search.best : result.before;
  result.after_evaluation = search.evaluations ? search.best_evaluation : result.before_evaluation;
  if (result.before_evaluation.feasible() &&
      (!search.have_feasible ||
       result.before_evaluation.objective_mm <= result.after_evaluation.objective_mm)) {
    result.after = result.before;
    result.after_evaluation = result.before_evaluation;
    result.found_feasible = true;
  }
}

void check_settings(const Scenario& s, const TuneSettings& settings) {
  if (settings.max_evaluations < 1) {
    throw std::invalid_argument("max_evaluations = " + std::to_string(settings.max_evaluations) +
                                ": expected at least 1");
  }
  if (!(settings.max_variation_V_per_s > 0 && std::isfinite(settings.max_variation_V_per_s))) {
    throw std::invalid_argument(
        "max_variation_V_per_s = " + toml_number(settings.max_variation_V_per_s) +
        ": expected a chattering bound > 0 V/s, finite");
  }
  // A NaN bound is met by nothing, and no message would say why; so is one outside what a loop
  // can have (a phase margin beyond 180 degrees, max |S| below 1): both refused.
  auto bound = [](const std::optional<double>& v, const char* name, double low, double high,
                  const char* expected) {
    if (v && !(*v >= low && *v <= high)) {
      throw std::invalid_argument(std::string(name) + " = " + toml_number(*v) + ": expected " +
                                  expected);
    }
  };
  bound(settings.min_phase_margin_deg, "min_phase_margin_deg", -180.0, 180.0, "-180 to 180 deg");
  bound(settings.min_gain_margin_dB, "min_gain_margin_dB", -1e3, 1e3,
        "a finite gain margin, -1000 to 1000 dB");
  bound(settings.max_peak_sensitivity, "max_peak_sensitivity", 1.0, 1e6,
        "1 to 1e6 (max |S| of a stable loop is at least 1)");
  if (settings.margins_constrained() &&
      !make_controller(s, settings.controller)->linearised({}, {})) {
    throw std::invalid_argument("margins constrained, but controller '" + settings.controller +
                                "' offers no linearisation to measure them on");
  }
}

// Runs the search from x; why it stopped.
std::string optimise(nlopt::opt& opt, std::vector<double> x) {
  double fmin = 0;
  try {
    return result_name(opt.optimize(x, fmin));
  } catch (const nlopt::forced_stop&) {
    return "interrupted";
  } catch (const nlopt::roundoff_limited&) {
    return "roundoff limited";
  } catch (const std::runtime_error& e) {
    return std::string("NLopt failure: ") + e.what();
  }
}

}  // namespace

TuneResult tune(const Scenario& s, const TuneSettings& settings) {
  check_settings(s, settings);
  TuneResult result;
  result.before = tunable_gains(s, settings.controller);
  const std::vector<Member> set = tuning_set(s, settings);
  result.tuning_runs = static_cast<long>(set.size());
  const std::size_t n = result.before.names.size();
  const ControllerSpec& spec = controller_spec(settings.controller);
  const SearchSpace space(result.before, spec, s.simulation.u_sat_V);
  const Constraints c{s.simulation.u_sat_V, settings.max_variation_V_per_s,
                      settings.require_lambda_pd, &settings};
  Search search;
  auto evaluate = [&](const double* x) -> const TuneEvaluation& {
    if (search.evaluations > 0 && std::equal(x, x + n, search.last_x.begin())) return search.last;
    search.last_x.assign(x, x + n);
    const GainSet g = space.gains_at(x);
    search.last = evaluate_on(set, s, settings, g);
    ++search.evaluations;
    if (settings.progress) {
      settings.progress(static_cast<std::size_t>(search.evaluations),
                        static_cast<std::size_t>(settings.max_evaluations));
    }
    search.record(g, c);
    return search.last;
  };

  // NLopt calls plain functions: each objective or constraint is a Context, evaluated at x (one
  // simulation set per x, cached by `evaluate`).
  struct Context {
    decltype(evaluate)* eval;
    std::function<double(const TuneEvaluation&)> value;
  };
  auto callback = [](unsigned, const double* x, double*, void* data) -> double {
    if (stop_requested()) throw nlopt::forced_stop();  // NLopt returns from optimize()
    auto* ctx = static_cast<Context*>(data);
    return ctx->value((*ctx->eval)(x));
  };
  Context objective{&evaluate, [](const TuneEvaluation& e) { return e.objective_mm; }};
  Context within_u_sat{
      &evaluate, [&](const TuneEvaluation& e) { return e.all_completed ? c.over_u_sat(e) : 1.0; }};
  Context no_chattering{
      &evaluate, [&](const TuneEvaluation& e) { return e.all_completed ? c.chattering(e) : 1.0; }};
  Context lambda_pd{&evaluate, &Constraints::not_pd};
  Context bound_within_u_sat{&evaluate,
                             [&](const TuneEvaluation& e) { return c.bound_over_u_sat(e); }};
  Context margins{&evaluate, [&](const TuneEvaluation& e) { return c.margins(e); }};
  Context completed{&evaluate,
                    [](const TuneEvaluation& e) { return e.all_completed ? -1.0 : 1.0; }};
  nlopt::opt opt(nlopt::LN_COBYLA, static_cast<unsigned>(n));
  opt.set_lower_bounds(space.lo);
  opt.set_upper_bounds(space.hi);
  opt.set_initial_step(space.step);
  opt.set_min_objective(callback, &objective);
  if (!settings.allow_saturation) opt.add_inequality_constraint(callback, &within_u_sat, 1e-9);
  opt.add_inequality_constraint(callback, &no_chattering, 1e-9);
  if (spec.design_margin && settings.require_lambda_pd) {
    opt.add_inequality_constraint(callback, &lambda_pd, 1e-9);
  }
  if (spec.command_bound) opt.add_inequality_constraint(callback, &bound_within_u_sat, 1e-9);
  if (settings.margins_constrained()) opt.add_inequality_constraint(callback, &margins, 1e-9);
  opt.add_inequality_constraint(callback, &completed, 0.0);
  opt.set_maxeval(settings.max_evaluations);
  opt.set_xtol_abs(1e-3);
  result.stop_reason = optimise(opt, space.x0);
  result.before_evaluation = evaluate_on(set, s, settings, result.before);
  finish_result(result, search);
  return result;
}

}  // namespace hyservo
