// hyservo tune: a thin wrapper over tune.hpp.
#include <chrono>
#include <filesystem>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "hyservo/hyservo.hpp"
#include "progress_reporter.hpp"
#include "signals.hpp"
#include "study_commands.hpp"

namespace hyservo::cli {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

TuneSettings tune_settings(const TuneOptions& o, const Scenario& s) {
  TuneSettings settings;
  settings.controller = o.controller;
  settings.objective = o.objective == "rms" ? TuneObjective::rms_error : TuneObjective::max_error;
  settings.samples = o.samples;
  settings.seed = o.seed;
  settings.max_evaluations = o.max_evaluations;
  settings.max_variation_V_per_s = o.max_variation_per_u_sat * s.simulation.u_sat_V;
  settings.require_lambda_pd = !o.lambda_report_only;
  settings.allow_saturation = o.allow_saturation;
  settings.threads = o.threads;
  settings.min_phase_margin_deg = o.min_phase_margin_deg;
  settings.min_gain_margin_dB = o.min_gain_margin_dB;
  settings.max_peak_sensitivity = o.max_peak_sensitivity;
  return settings;
}

// The command as the tuned scenario's comment quotes it.
std::string tune_command_line(const TuneOptions& o) {
  std::ostringstream c;
  c << "hyservo tune " << o.scenario << " --controller " << o.controller << " --objective "
    << o.objective << " --samples " << o.samples << " --seed " << o.seed;
  if (o.allow_saturation) c << " --allow-saturation";
  return c.str();
}

}  // namespace

int tune_command(const TuneOptions& o) {
  std::string text, why;
  if (!read_input_file(o.scenario, text, why)) {
    std::cerr << "hyservo tune: " << o.scenario << ": " << why << "\n";
    return kExitBadInput;
  }
  Scenario s;
  try {
    s = parse_scenario(text, o.scenario);
    (void)make_controller(s, o.controller);
  } catch (const ScenarioError& e) {
    std::cerr << "hyservo tune: " << failure_text(e) << "\n";
    return kExitBadInput;
  }
  if (!report_plausibility("tune", s, o.strict)) return kExitBadInput;
  TuneSettings settings = tune_settings(o, s);
  if (o.samples > 0 && !s.uncertainty) {
    std::cerr << "hyservo tune: --samples " << o.samples << ": " << s.source
              << " has no [uncertainty] table to draw them from\n";
    return kExitBadInput;
  }
  const fs::path dir = o.out.empty() ? fs::path("results") / ("tune-" + s.name + "-" + o.controller)
                                     : fs::path(o.out);
  const fs::path tuned_file = tuned_scenario_name(s.name) + ".toml";
  std::unique_ptr<ResultsFolder> folder =
      open_output("tune", dir, o.force, {tuned_file.string(), "tune.json", "tune.txt"});
  if (!folder) return kExitBadInput;

  const auto start = std::chrono::steady_clock::now();
  TuneResult r;
  try {
    ProgressReporter progress("tune", "evaluations",
                              ProgressReporter::mode_for(o.quiet, o.progress));
    settings.progress = progress.callback();
    r = tune(s, settings);
    progress.finish();
  } catch (const std::exception& e) {
    std::cerr << "hyservo tune: " << failure_text(e) << "\n";
    return kExitBadInput;
  }
  if (stop_signal()) return interrupted_exit("tune");
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  const json j = tune_json(s, settings, r, wall);
  const std::string table = tune_table(s, settings, r, wall);
  std::cout << table;

  try {
    write_file_atomically(folder->staging() / "tune.json", j.dump(2) + "\n");
    write_file_atomically(folder->staging() / "tune.txt", table);
    if (r.found_feasible) {
      write_file_atomically(folder->staging() / tuned_file,
                            tuned_scenario_text(text, o.scenario, s, o.controller, r.after,
                                                tuned_comment(tune_command_line(o), settings, r)));
    }
  } catch (const std::exception& e) {
    std::cerr << "hyservo tune: " << failure_text(e) << "\n";
    return kExitRunFailed;
  }
  if (const int code = commit_output("tune", *folder); code != kExitOk) return code;
  if (!r.found_feasible) {
    std::cout << "no gains met every constraint (the least infeasible are in "
              << (dir / "tune.json").string() << "); no tuned scenario written\n";
    return kExitRunFailed;
  }
  std::cout << "wrote " << (dir / tuned_file).string() << ", " << (dir / "tune.json").string()
            << " and tune.txt\n";
  return kExitOk;
}

}  // namespace hyservo::cli
