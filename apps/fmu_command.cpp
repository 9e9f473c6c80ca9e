// hyservo export-fmu: an FMI 2.0 co-simulation FMU of a controller or of the plant (docs/fmu.md).
#include <filesystem>
#include <iostream>
#include <string>

#include <CLI/CLI.hpp>

#include "hyservo/bindings/fmu.hpp"
#include "hyservo/scenario/scenario.hpp"
#include "signals.hpp"
#include "study_commands.hpp"

namespace fs = std::filesystem;

namespace hyservo::cli {

CLI::App* add_export_fmu_command(CLI::App& app, ExportFmuOptions& o) {
  CLI::App* c = app.add_subcommand(
      "export-fmu",
      "Write an FMI 2.0 co-simulation FMU of a controller (--controller) or of the plant "
      "(--plant), for Simulink, OpenModelica, Dymola, FMPy (docs/fmu.md)");
  c->add_option("scenario", o.scenario,
                "Scenario TOML file: start values, period, reference (default: the built-in "
                "consistent Case 1)");
  c->add_option("--controller", o.controller, "The controller to export; " + controllers_help());
  c->add_flag("--plant", o.plant, "Export the scenario's plant instead");
  c->add_flag("--reference-inputs", o.reference_inputs,
              "Controller: take x1d and its three derivatives as inputs instead of computing the "
              "scenario's reference inside");
  c->add_option("--out", o.out, "Output folder (default: fmu/)");
  return c;
}

int export_fmu_command(const ExportFmuOptions& o) {
  if (o.plant == !o.controller.empty()) {
    std::cerr << "hyservo export-fmu: give exactly one of --controller NAME and --plant\n";
    return kExitBadInput;
  }
  if (o.plant && o.reference_inputs) {
    std::cerr << "hyservo export-fmu: --reference-inputs is for a controller FMU\n";
    return kExitBadInput;
  }
  std::string text, source, why;
  if (o.scenario.empty()) {
    text = std::string(default_scenario_text());
    source = "<built-in consistent-case1>";
  } else if (!read_input_file(o.scenario, text, why)) {
    std::cerr << "hyservo export-fmu: " << o.scenario << ": " << why << "\n";
    return kExitBadInput;
  } else {
    source = o.scenario;
  }
  FmuOptions options;
  options.kind = o.plant ? FmuKind::plant : FmuKind::controller;
  options.controller = o.controller;
  options.reference_inputs = o.reference_inputs;
  try {
    (void)fmu_variables(text, source, options);  // every input problem, before anything is made
  } catch (const std::exception& e) {
    std::cerr << "hyservo export-fmu: " << failure_text(e) << "\n";
    return kExitBadInput;
  }
  const fs::path dir = o.out.empty() ? fs::path("fmu") : fs::path(o.out);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) {
    std::cerr << "hyservo export-fmu: " << dir.string() << ": " << ec.message() << "\n";
    return kExitBadInput;
  }
  const fs::path fmu = export_fmu(text, source, options, dir);
  std::cout << "wrote " << fmu.string() << "\n";
  return kExitOk;
}

}  // namespace hyservo::cli
