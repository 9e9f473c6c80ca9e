// hyservo freqresp: the loop's frequency response and margins (studies/frequency_response.hpp)
// into a results folder.
#include <cmath>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "hyservo/hyservo.hpp"
#include "signals.hpp"
#include "study_commands.hpp"

namespace hyservo::cli {

namespace fs = std::filesystem;

CLI::App* add_freqresp_command(CLI::App& app, FreqrespOptions& o) {
  CLI::App* c = app.add_subcommand(
      "freqresp",
      "Measure the loop's frequency response on the simulation (a sine injected at the valve "
      "input, one frequency at a time) with its margins, beside the closed form of the "
      "linearised loop; write DIR/freqresp.csv, freqresp.json and freqresp.txt");
  c->add_option("scenario", o.scenario,
                "Scenario TOML file (default: the built-in consistent Case 1)");
  c->add_option(
      "--controller", o.controllers,
      "Comma-separated controllers (default: all the scenario defines); " + controllers_help());
  c->add_option("--amplitude-V", o.options.amplitude_V,
                "Amplitude of the injected sine [V] (default 0.01)");
  c->add_option("--from-Hz", o.options.from_Hz, "Lowest frequency [Hz] (default 1)");
  c->add_option("--to-Hz", o.to_Hz,
                "Highest frequency [Hz] (default 1000, at most 0.45 / simulation.period_s)");
  c->add_option("--per-decade", o.options.per_decade, "Frequencies per decade (default 10)");
  c->add_option("--settle-s", o.options.settle_s,
                "Time the loop settles before the windows at each frequency [s] (default 5)");
  c->add_option("--window-s", o.options.window_s,
                "Shortest measurement window [s] (default 1; at least four cycles)");
  c->add_flag("--no-refine", o.no_refine,
              "Read the margins off the grid (otherwise measured again where they are read)");
  c->add_option("--set", o.set, "KEY=VALUE: change one scenario value (repeatable)");
  c->add_option("--out", o.out, "Output folder (default results/freqresp-<scenario name>)");
  c->add_flag("--force", o.force, "Replace an earlier result in the output folder");
  c->add_flag("--quiet", o.quiet, "Print no table");
  return c;
}

int freqresp_command(const FreqrespOptions& o) {
  Scenario s;
  try {
    std::vector<ScenarioOverride> overrides;
    for (const auto& t : o.set) overrides.push_back(parse_override(t));
    s = o.scenario.empty()
            ? parse_scenario(default_scenario_text(), "<built-in consistent-case1>", overrides)
            : load_scenario(o.scenario, overrides);
  } catch (const ScenarioError& e) {
    std::cerr << "hyservo freqresp: " << failure_text(e) << "\n";
    return kExitBadInput;
  }
  FrequencyResponseOptions options = o.options;
  options.refine_margins = !o.no_refine;
  options.to_Hz = o.to_Hz ? *o.to_Hz : std::min(1000.0, highest_analysed_Hz(s.simulation.period_s));
  std::vector<std::string> names = split_list(o.controllers);
  if (names.empty()) names = s.controllers;
  try {
    options.validate(s.simulation.period_s, s.simulation.u_sat_V);
    for (const std::string& n : names) (void)make_controller(s, n);
  } catch (const std::exception& e) {
    std::cerr << "hyservo freqresp: " << failure_text(e) << "\n";
    return kExitBadInput;
  }
  const fs::path dir =
      o.out.empty() ? fs::path("results") / ("freqresp-" + s.name) : fs::path(o.out);
  std::unique_ptr<ResultsFolder> folder =
      open_output("freqresp", dir, o.force, {"freqresp.csv", "freqresp.json", "freqresp.txt"});
  if (!folder) return kExitBadInput;
  std::vector<LoopAnalysis> analyses;
  bool all_completed = true;
  for (const std::string& n : names) {
    analyses.push_back(analyse_loop(s, n, options));
    if (stop_signal()) return interrupted_exit("freqresp");
    all_completed = all_completed && analyses.back().measured.completed;
  }
  const std::string table = frequency_response_table(analyses);
  if (!o.quiet) std::cout << table;
  try {
    write_file_atomically(folder->staging() / "freqresp.csv", frequency_response_csv(analyses));
    write_file_atomically(folder->staging() / "freqresp.json",
                          frequency_response_json(s, options, analyses).dump(2) + "\n");
    write_file_atomically(folder->staging() / "freqresp.txt", table);
  } catch (const std::exception& e) {
    std::cerr << "hyservo freqresp: " << failure_text(e) << "\n";
    return kExitRunFailed;
  }
  if (const int code = commit_output("freqresp", *folder); code != kExitOk) return code;
  if (!o.quiet)
    std::cout << "wrote " << (dir / "freqresp.json").string()
              << ", freqresp.csv and freqresp.txt\n";
  return all_completed ? kExitOk : kExitRunFailed;
}

}  // namespace hyservo::cli
