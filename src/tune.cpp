#include "hyservo/tune.hpp"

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

#include "hyservo/batch.hpp"
#include "hyservo/interrupt.hpp"
#include "hyservo/montecarlo.hpp"
#include "hyservo/theory.hpp"

namespace hyservo {
namespace {

std::string fmt(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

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
  std::vector<Member> set;
  for (Scenario& x : scenarios) {
    PrecomputedInputs in = precompute_force(reference, x.disturbance, substeps(x));
    set.push_back(Member{std::move(x), std::move(in)});
  }
  return set;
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
  e.within_u_sat = e.max_abs_u_cmd_V <= base.simulation.u_sat_V;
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

GainSet tunable_gains(const Scenario& s, const std::string& controller) {
  (void)make_controller(s, controller);  // throws: not defined in this scenario
  const ControllerSpec& spec = controller_spec(controller);
  GainSet g;
  // Every tunable field that is on: a zero gain (a PID without integral) stays off.
  for (const FieldInfo& f : spec.fields) {
    if (f.tune == TuneScale::none) continue;
    const double v = gain_as_written(s, controller, f.name);
    if (v > 0.0) {
      g.names.emplace_back(f.name);
      g.values.push_back(v);
    }
  }
  if (g.names.empty()) {
    throw std::invalid_argument("tune: no tunable gains for controller '" + controller + "'");
  }
  return g;
}

Scenario with_gains(const Scenario& s, const std::string& controller, const GainSet& gains) {
  Scenario out = s;
  for (std::size_t i = 0; i < gains.names.size(); ++i) {
    set_gain_as_written(out, controller, gains.names[i], gains.values[i]);
  }
  return out;
}

TuneEvaluation evaluate_gains(const Scenario& s, const TuneSettings& settings,
                              const GainSet& gains) {
  return evaluate_on(tuning_set(s, settings), s, settings, gains);
}

TuneResult tune(const Scenario& s, const TuneSettings& settings) {
  if (settings.max_evaluations < 1)
    throw std::invalid_argument("tune: max evaluations must be >= 1");
  if (!(settings.max_variation_V_per_s > 0)) {
    throw std::invalid_argument("tune: the chattering bound must be > 0 V/s");
  }
  TuneResult result;
  result.before = tunable_gains(s, settings.controller);
  const std::vector<Member> set = tuning_set(s, settings);
  result.tuning_runs = static_cast<long>(set.size());
  const double u_sat = s.simulation.u_sat_V;
  const std::size_t n = result.before.names.size();

  // Search coordinates: log10 of each gain, a bound in volts (SRISE's γ1) as it is.
  const ControllerSpec& spec = controller_spec(settings.controller);
  auto is_linear = [&](std::size_t i) {
    return spec.fields[*field_index(spec.fields, result.before.names[i])].tune ==
           TuneScale::up_to_u_sat;
  };
  std::vector<double> x0(n), lo(n), hi(n), step(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double v = result.before.values[i];
    if (is_linear(i)) {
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
  auto gains_at = [&](const double* x) {
    GainSet g = result.before;
    for (std::size_t i = 0; i < n; ++i) g.values[i] = is_linear(i) ? x[i] : std::pow(10.0, x[i]);
    return g;
  };

  struct Search {
    std::vector<double> last_x;
    TuneEvaluation last;
    int evaluations = 0;
    bool have_feasible = false;
    double best_objective = std::numeric_limits<double>::infinity();
    double least_violation = std::numeric_limits<double>::infinity();
    GainSet best;
    TuneEvaluation best_evaluation;
  } search;
  // The constraint terms, each <= 0 when met; λ_min enters through asinh, a scale COBYLA can
  // step on across the decades λ_min spans.
  const double v_max = settings.max_variation_V_per_s;
  auto over_u_sat = [u_sat](const TuneEvaluation& e) {
    return (e.max_abs_u_cmd_V - u_sat) / u_sat;
  };
  auto chattering = [v_max](const TuneEvaluation& e) {
    return (e.max_u_cmd_variation_V_per_s - v_max) / v_max;
  };
  auto not_pd = [](const TuneEvaluation& e) {
    return e.lambda_min ? -std::asinh(*e.lambda_min) : -1.0;
  };
  auto bound_over_u_sat = [u_sat](const TuneEvaluation& e) {
    return e.command_bound_V ? (*e.command_bound_V - u_sat) / u_sat : -1.0;
  };
  auto violation = [&](const TuneEvaluation& e) {
    double v = std::max(0.0, over_u_sat(e)) + std::max(0.0, chattering(e)) +
               std::max(0.0, bound_over_u_sat(e));
    if (settings.require_lambda_pd) v += std::max(0.0, not_pd(e));
    if (!e.all_completed) v += 10.0;
    return v;
  };
  auto evaluate = [&](const double* x) -> const TuneEvaluation& {
    if (search.evaluations > 0 && std::equal(x, x + n, search.last_x.begin())) return search.last;
    search.last_x.assign(x, x + n);
    const GainSet g = gains_at(x);
    search.last = evaluate_on(set, s, settings, g);
    ++search.evaluations;
    if (settings.progress) {
      settings.progress(static_cast<std::size_t>(search.evaluations),
                        static_cast<std::size_t>(settings.max_evaluations));
    }
    const TuneEvaluation& e = search.last;
    if (e.feasible() && e.objective_mm < search.best_objective) {
      search.have_feasible = true;
      search.best_objective = e.objective_mm;
      search.best = g;
      search.best_evaluation = e;
    } else if (!search.have_feasible && violation(e) < search.least_violation) {
      search.least_violation = violation(e);
      search.best = g;
      search.best_evaluation = e;
    }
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
    auto* c = static_cast<Context*>(data);
    return c->value((*c->eval)(x));
  };
  Context objective{&evaluate, [](const TuneEvaluation& e) { return e.objective_mm; }};
  Context within_u_sat{
      &evaluate, [&](const TuneEvaluation& e) { return e.all_completed ? over_u_sat(e) : 1.0; }};
  Context no_chattering{
      &evaluate, [&](const TuneEvaluation& e) { return e.all_completed ? chattering(e) : 1.0; }};
  Context lambda_pd{&evaluate, not_pd};
  Context bound_within_u_sat{&evaluate, bound_over_u_sat};
  Context completed{&evaluate,
                    [](const TuneEvaluation& e) { return e.all_completed ? -1.0 : 1.0; }};
  nlopt::opt opt(nlopt::LN_COBYLA, static_cast<unsigned>(n));
  opt.set_lower_bounds(lo);
  opt.set_upper_bounds(hi);
  opt.set_initial_step(step);
  opt.set_min_objective(callback, &objective);
  opt.add_inequality_constraint(callback, &within_u_sat, 1e-9);
  opt.add_inequality_constraint(callback, &no_chattering, 1e-9);
  if (spec.design_margin && settings.require_lambda_pd) {
    opt.add_inequality_constraint(callback, &lambda_pd, 1e-9);
  }
  if (spec.command_bound) opt.add_inequality_constraint(callback, &bound_within_u_sat, 1e-9);
  opt.add_inequality_constraint(callback, &completed, 0.0);
  opt.set_maxeval(settings.max_evaluations);
  opt.set_xtol_abs(1e-3);
  std::vector<double> x = x0;
  double fmin = 0;
  try {
    result.stop_reason = result_name(opt.optimize(x, fmin));
  } catch (const nlopt::forced_stop&) {
    result.stop_reason = "interrupted";
  } catch (const nlopt::roundoff_limited&) {
    result.stop_reason = "roundoff limited";
  } catch (const std::runtime_error& e) {
    result.stop_reason = std::string("NLopt failure: ") + e.what();
  }
  result.before_evaluation = evaluate_on(set, s, settings, result.before);
  result.evaluations = search.evaluations;
  result.found_feasible = search.have_feasible;
  result.after = search.evaluations ? search.best : result.before;
  result.after_evaluation = search.evaluations ? search.best_evaluation : result.before_evaluation;
  // The start itself may be the best feasible point.
  if (result.before_evaluation.feasible() &&
      (!search.have_feasible ||
       result.before_evaluation.objective_mm <= result.after_evaluation.objective_mm)) {
    result.after = result.before;
    result.after_evaluation = result.before_evaluation;
    result.found_feasible = true;
  }
  return result;
}

std::string tuned_scenario_name(const std::string& name) {
  const std::string suffix = "-tuned";
  const bool already = name.size() >= suffix.size() &&
                       name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0;
  return already ? name : name + suffix;
}

std::string tuned_scenario_text(const std::string& text, const std::string& source,
                                const Scenario& s, const std::string& controller,
                                const GainSet& gains, const std::string& comment) {
  std::vector<std::string> lines;
  std::stringstream ss(text);
  for (std::string l; std::getline(ss, l);) lines.push_back(l);
  auto trim = [](const std::string& x) {
    const auto b = x.find_first_not_of(" \t");
    const auto e = x.find_last_not_of(" \t\r");
    return b == std::string::npos ? std::string() : x.substr(b, e - b + 1);
  };
  auto key_of = [&](const std::string& line) {
    const std::string t = trim(line);
    const auto eq = t.find('=');
    if (t.empty() || t[0] == '#' || t[0] == '[' || eq == std::string::npos) return std::string();
    return trim(t.substr(0, eq));
  };
  // Replaces the value of `key = value  # comment`, keeping the comment and the alignment.
  // With `note`, the comment says the value was tuned and what it was.
  auto set_value = [&](std::string& line, const std::string& value, bool note) {
    const auto eq = line.find('=');
    const auto hash = line.find('#', eq);
    const std::string old_value =
        trim(line.substr(eq + 1, hash == std::string::npos ? std::string::npos : hash - eq - 1));
    std::string remark = hash == std::string::npos ? std::string() : trim(line.substr(hash + 1));
    if (note) remark = "tuned, was " + old_value + (remark.empty() ? "" : "; " + remark);
    std::string head = line.substr(0, eq + 1) + " " + value;
    if (!remark.empty()) {
      const std::size_t width =
          std::max<std::size_t>(hash == std::string::npos ? 40 : hash, head.size() + 1);
      head.resize(width, ' ');
      head += "# " + remark;
    }
    line = head;
  };
  const std::string section = "[controllers." + controller + "]";
  std::size_t begin = lines.size(), end = lines.size();
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const std::string t = trim(lines[i]);
    if (begin == lines.size() && t.rfind(section, 0) == 0) {
      begin = i;
    } else if (begin < lines.size() && i > begin && !t.empty() && t[0] == '[') {
      end = i;
      break;
    }
  }
  if (begin == lines.size()) {
    throw std::runtime_error(source + ": no " + section + " table to write the tuned gains into");
  }
  for (std::size_t g = 0; g < gains.names.size(); ++g) {
    const std::string value = fmt(gains.values[g]);
    bool done = false;
    for (std::size_t i = begin + 1; i < end && !done; ++i) {
      if (key_of(lines[i]) == gains.names[g]) {
        set_value(lines[i], value, true);
        done = true;
      }
    }
    if (!done) {
      lines.insert(lines.begin() + static_cast<long>(begin) + 1,
                   gains.names[g] + " = " + value + "  # added by hyservo tune");
      ++end;
    }
  }
  for (std::string& line : lines) {
    if (key_of(line) == "name") {
      set_value(line, "\"" + tuned_scenario_name(s.name) + "\"", false);
      break;
    }
  }
  std::string out;
  std::stringstream cs(comment);
  for (std::string l; std::getline(cs, l);) out += "# " + l + "\n";
  for (const std::string& l : lines) out += l + "\n";
  // Read back: the file must give exactly the tuned gains (to the 10 digits written).
  const Scenario back = parse_scenario(out, source + " (tuned)");
  const GainSet got = tunable_gains(back, controller);
  for (std::size_t g = 0; g < gains.names.size(); ++g) {
    const double want = std::stod(fmt(gains.values[g]));
    const auto it = std::find(got.names.begin(), got.names.end(), gains.names[g]);
    if (it == got.names.end() ||
        std::fabs(got.values[static_cast<std::size_t>(it - got.names.begin())] - want) >
            1e-12 * std::fabs(want)) {
      throw std::runtime_error("tuned scenario: gain " + gains.names[g] +
                               " did not read back as written");
    }
  }
  return out;
}

}  // namespace hyservo
