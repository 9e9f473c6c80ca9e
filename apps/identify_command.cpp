// hyservo excite and hyservo identify: an excitation for a rig (and its log on the scenario's
// plant) and the design model identified from a log (studies/excitation.hpp, identify.hpp).
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>

#include "hyservo/hyservo.hpp"
#include "signals.hpp"
#include "study_commands.hpp"

namespace hyservo::cli {
namespace {

namespace fs = std::filesystem;

// "--amplitude-V" for the field amplitude_V.
std::string option_name(std::string_view field) {
  std::string s = "--" + std::string(field);
  for (char& c : s) c = c == '_' ? '-' : c;
  return s;
}

// An option per field of `table`, its help the field's doc, unit and default; the texts given
// are kept in `given` by field name and read by apply_fields().
template <class S, std::size_t N>
void add_field_options(CLI::App* c, const Field<S> (&table)[N],
                       std::map<std::string, std::string>& given) {
  for (const Field<S>& f : table) {
    const FieldInfo& i = f.info;
    std::string help =
        std::string(i.doc) + (i.unit.empty() ? "" : " [" + std::string(i.unit) + "]");
    if (i.default_value) help += " (default " + field_text(i, *i.default_value) + ")";
    c->add_option(option_name(i.name), given[std::string(i.name)], help);
  }
}

// The options given, into `s`: a choice by its text, a number in the C locale. Throws
// std::invalid_argument "--name = 'text': expected ...".
template <class S, std::size_t N>
void apply_fields(const std::map<std::string, std::string>& given, const Field<S> (&table)[N],
                  S& s) {
  for (const Field<S>& f : table) {
    const std::string& text = given.at(std::string(f.info.name));
    if (text.empty()) continue;
    const std::string where = option_name(f.info.name) + " = '" + text + "'";
    if (f.info.kind == FieldKind::choice) {
      std::size_t k = 0;
      while (k < f.info.choices.size() && f.info.choices[k] != text) ++k;
      if (k == f.info.choices.size())
        throw std::invalid_argument(where + ": expected " + describe_range(f.info));
      f.set(s, static_cast<double>(k));
      continue;
    }
    std::istringstream in(text);
    in.imbue(std::locale::classic());
    double v = 0.0;
    in >> v;
    if (in.fail() || in.peek() != EOF || !f.info.range.contains(v) ||
        (f.info.kind == FieldKind::integer && v != std::floor(v))) {
      throw std::invalid_argument(where + ": expected " + describe_range(f.info));
    }
    f.set(s, v);
  }
}

Scenario scenario_of(const std::string& path, const std::vector<ScenarioOverride>& overrides = {}) {
  return path.empty()
             ? parse_scenario(default_scenario_text(), "<built-in consistent-case1>", overrides)
             : load_scenario(path, overrides);
}

// The --model's own fit: the --scenario with that plant model, started from the m, B and k_g
// that the identified θ gives (the scenario's values where θ gives no physical plant).
PlantFit fit_model(const IdentifyCommandOptions& o, const Identification& id,
                   const MeasuredLog& log) {
  Scenario s = scenario_of(o.scenario, {{"plant.model", "\"" + o.model + "\""}});
  try {
    const PlantParameters p = physical_from_theta(id.output_error.theta, s.true_parameters);
    s.true_parameters.mass_kg = p.mass_kg;
    s.true_parameters.viscous_friction_N_s_per_m = p.viscous_friction_N_s_per_m;
    s.true_parameters.flow_gain_m3_per_s_V = p.flow_gain_m3_per_s_V;
  } catch (const std::invalid_argument&) {  // the scenario's own values
  }
  IdentifyOptions options;
  apply_fields(o.given, kIdentifyFields, options);
  std::vector<std::string> names = split_list(o.fit);
  if (names.empty()) names = kDefaultPlantFitNames;
  return fit_plant(s, log, names, options);
}

}  // namespace

CLI::App* add_excite_command(CLI::App& app, ExciteOptions& o) {
  CLI::App* c = app.add_subcommand(
      "excite",
      "Write a valve-command excitation (prbs, multisine or chirp) for an identification "
      "experiment as CSV (time_s, u_V); with --respond also the scenario's plant's response as "
      "a rig would log it (x1_m through [sensors], pL_Pa, f_N), for hyservo identify");
  c->add_option("scenario", o.scenario,
                "Scenario TOML file: its period, plant and sensors (default: the built-in "
                "consistent Case 1)");
  add_field_options(c, kExcitationFields, o.given);
  c->add_flag("--respond", o.respond,
              "Play the excitation open loop on the scenario's true plant, unloaded, and log its "
              "response");
  c->add_flag("--loaded", o.loaded,
              "With --respond: the scenario's [[disturbance]] force on the plant too");
  c->add_option("--closed-loop", o.closed_loop,
                "With --respond: a closed-loop experiment instead, the scenario's CONTROLLER "
                "holding the initial position while the excitation is added to its command "
                "(the log holds the input the valve got)");
  c->add_option("--out", o.out, "The CSV file to write (must not exist)")->required();
  return c;
}

int excite_command(const ExciteOptions& o) {
  ExcitationOptions options;
  Scenario s;
  std::vector<double> u;
  try {
    s = scenario_of(o.scenario);
    apply_fields(o.given, kExcitationFields, options);
    u = excitation_signal(options, s.simulation.period_s);
  } catch (const std::exception& e) {
    std::cerr << "hyservo excite: " << failure_text(e) << "\n";
    return kExitBadInput;
  }
  std::error_code ec;
  if (fs::exists(fs::symlink_status(o.out, ec))) {
    std::cerr << "hyservo excite: --out " << o.out
              << ": exists; hyservo excite does not replace a file (remove it or name another)\n";
    return kExitBadInput;
  }
  MeasuredLog log;
  log.period_s = s.simulation.period_s;
  log.u_V = u;
  log.x1_m.assign(u.size(), 0.0);
  std::string failure;
  if (o.respond && !o.closed_loop.empty()) {
    try {
      log = closed_loop_excitation_log(s, o.closed_loop, u, &failure);
    } catch (const std::exception& e) {
      std::cerr << "hyservo excite: --closed-loop " << o.closed_loop << ": " << failure_text(e)
                << "\n";
      return kExitBadInput;
    }
  } else if (o.respond) {
    log = excitation_log(s, u, &failure, o.loaded);
  }
  if (stop_signal()) return interrupted_exit("excite");
  struct Interrupted {};
  try {
    // A stop signal while the rows are written (seconds for the longest record) discards them.
    write_new_file(o.out, [&](std::ostream& os) {
      write_log_csv(os, log, o.respond);
      if (stop_signal()) throw Interrupted{};
    });
  } catch (const Interrupted&) {
    return interrupted_exit("excite");
  } catch (const std::exception& e) {
    std::cerr << "hyservo excite: " << failure_text(e) << "\n";
    return kExitRunFailed;
  }
  double peak = 0.0;
  for (const double x : log.x1_m) peak = std::max(peak, std::fabs(x - log.x1_m.front()));
  std::cout << "wrote " << o.out << ": " << log.u_V.size()
            << " rows, |u| <= " << format_number(options.amplitude_V) << " V";
  if (o.respond) std::cout << ", the plant's largest excursion " << format_number(peak) << " m";
  std::cout << "\n";
  if (!failure.empty()) {
    std::cerr << "hyservo excite: the plant stopped after " << log.u_V.size()
              << " rows: " << failure << "\n";
    return kExitRunFailed;
  }
  return kExitOk;
}

CLI::App* add_identify_command(CLI::App& app, IdentifyCommandOptions& o) {
  CLI::App* c = app.add_subcommand(
      "identify",
      "Identify the design model's theta from a log (time_s, u_V, x1_m): equation error, then "
      "output error with intervals, fit and residual tests; write DIR/identify.json, "
      "identified.toml ([nominal] and an [uncertainty] box) and fit.csv");
  c->add_option("log", o.log,
                "The log CSV (time_s, u_V, x1_m; hyservo excite --respond writes one)")
      ->required();
  c->add_option("--scenario", o.scenario,
                "Scenario whose area_m2, total_volume_m3, bulk_modulus_Pa and leakage_m5_per_N_s "
                "turn theta into m, B and k_g (default: the built-in consistent Case 1)");
  add_field_options(c, kIdentifyFields, o.given);
  c->add_option("--model", o.model,
                "design (default): theta of (5) only; or a plant model (linear, orifice, ...): "
                "also that model's own output-error fit, the --scenario's plant with this model");
  c->add_option("--fit", o.fit,
                "Comma-separated [plant] keys the model's fit estimates (default mass_kg, "
                "viscous_friction_N_s_per_m, flow_gain_m3_per_s_V)");
  c->add_option("--out", o.out, "Output folder (default results/identify-<log name>)");
  c->add_flag("--force", o.force, "Replace an earlier result in the output folder");
  c->add_flag("--quiet", o.quiet, "Print nothing but errors");
  return c;
}

int identify_command(const IdentifyCommandOptions& o) {
  IdentifyOptions options;
  Scenario s;
  MeasuredLog log;
  Identification id;
  std::string fragment;
  try {
    s = scenario_of(o.scenario);
    apply_fields(o.given, kIdentifyFields, options);
    log = read_log(o.log);
    id = identify_design_model(log, options);
  } catch (const std::exception& e) {
    std::cerr << "hyservo identify: " << failure_text(e) << "\n";
    return kExitBadInput;
  }
  std::string no_fragment;  // why there is no identified.toml
  try {
    fragment = identified_fragment(id, s.true_parameters, o.log);
  } catch (const std::exception& e) {
    no_fragment = e.what();
  }
  std::optional<PlantFit> plant;
  if (o.model != "design") {
    try {
      plant = fit_model(o, id, log);
    } catch (const std::exception& e) {
      std::cerr << "hyservo identify: --model " << o.model << ": " << failure_text(e) << "\n";
      return kExitBadInput;
    }
    fragment += plant_fit_comment(*plant);
  }
  if (std::any_of(log.f_N.begin(), log.f_N.end(), [](double f) { return f != 0.0; })) {
    std::cerr << "hyservo identify: the log's f_N is not zero: the design model is fitted "
                 "without a load force, so the force is in its residuals\n";
  }
  if (stop_signal()) return interrupted_exit("identify");
  const fs::path dir = o.out.empty()
                           ? fs::path("results") / ("identify-" + fs::path(o.log).stem().string())
                           : fs::path(o.out);
  std::unique_ptr<ResultsFolder> folder =
      open_output("identify", dir, o.force, {"identify.json", "identified.toml", "fit.csv"});
  if (!folder) return kExitBadInput;
  try {
    nlohmann::json j = identification_json(id, log);
    if (plant) j["plant_fit"] = plant_fit_json(*plant);
    write_file_atomically(folder->staging() / "identify.json", j.dump(2) + "\n");
    if (no_fragment.empty()) write_file_atomically(folder->staging() / "identified.toml", fragment);
    write_file_atomically(folder->staging() / "fit.csv", identification_fit_csv(id, log));
  } catch (const std::exception& e) {
    std::cerr << "hyservo identify: " << failure_text(e) << "\n";
    return kExitRunFailed;
  }
  if (const int code = commit_output("identify", *folder); code != kExitOk) return code;
  if (!no_fragment.empty()) {
    std::cerr << "hyservo identify: no identified.toml: " << no_fragment << "\n";
    std::cout << "wrote " << (dir / "identify.json").string() << " and fit.csv\n";
    return kExitRunFailed;
  }
  if (!o.quiet) {
    std::cout << fragment << "wrote " << (dir / "identify.json").string()
              << ", identified.toml and fit.csv\n";
  }
  return kExitOk;
}

}  // namespace hyservo::cli
