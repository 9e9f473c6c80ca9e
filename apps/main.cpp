// hyservo: a thin command-line front end over the library.
//
// Exit codes: 0 success, 2 bad usage or bad input, 1 a run that failed.
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>
#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "hyservo/hyservo.hpp"
#include "study_commands.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

using hyservo::cli::kExitBadInput;
using hyservo::cli::kExitOk;
using hyservo::cli::kExitRunFailed;
using hyservo::cli::split_list;

std::string cell(const json& v, double scale, const char* format) {
  if (v.is_null()) return "-";
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v.get<double>() * scale);
  return buf;
}

/// One row per controller of a summary: the metrics people compare, in mm and V.
void print_table(const std::vector<json>& summaries, std::ostream& os) {
  char line[512];
  std::snprintf(line, sizeof line, "%-26s %-5s %10s %10s %10s %10s %10s %10s %8s %9s %s\n",
                "scenario", "ctrl", "max|e| mm", "rms e mm", "pre-d mm", "dist mm", "final mm",
                "max|ucmd|V", "sat frac", "1st sat s", "status");
  os << line;
  for (const json& s : summaries) {
    // SRISE first, then RISE, then any other, as everywhere else.
    std::vector<std::string> names;
    for (const auto& n : hyservo::known_controllers()) {
      if (s.at("controllers").contains(n)) names.push_back(n);
    }
    for (const auto& [n, c] : s.at("controllers").items()) {
      if (std::find(names.begin(), names.end(), n) == names.end()) names.push_back(n);
    }
    for (const std::string& name : names) {
      const json& c = s.at("controllers").at(name);
      std::snprintf(
          line, sizeof line, "%-26s %-5s %10s %10s %10s %10s %10s %10s %8s %9s %s\n",
          s.at("scenario").get<std::string>().c_str(), name.c_str(),
          cell(c.at("max_abs_error_m"), 1e3, "%.4g").c_str(),
          cell(c.at("rms_error_m"), 1e3, "%.4g").c_str(),
          cell(c.value("max_abs_error_before_disturbance_m", json()), 1e3, "%.4g").c_str(),
          cell(c.at("max_abs_error_disturbance_m"), 1e3, "%.4g").c_str(),
          cell(c.at("max_abs_error_final_m"), 1e3, "%.4g").c_str(),
          cell(c.at("max_abs_u_cmd_V"), 1.0, "%.4g").c_str(),
          cell(c.at("saturated_fraction"), 1.0, "%.3f").c_str(),
          cell(c.at("first_saturation_s"), 1.0, "%.4g").c_str(),
          c.at("completed").get<bool>() ? "ok" : "FAILED");
      os << line;
    }
  }
}

struct RunOptions {
  std::string scenario;
  std::string controllers;
  std::string out;
  int every = 1;
  bool quiet = false;
  bool no_series = false;
  bool force = false;
  std::optional<std::uint64_t> sample;  ///< replay this Monte Carlo sample
  std::optional<std::uint64_t> seed;    ///< its seed (default: [uncertainty] seed)
};

int run_command(const RunOptions& o) {
  hyservo::Scenario scenario;
  try {
    scenario =
        o.scenario.empty() ? hyservo::default_scenario() : hyservo::load_scenario(o.scenario);
  } catch (const hyservo::ScenarioError& e) {
    std::cerr << "hyservo run: " << e.what() << "\n";
    return kExitBadInput;
  }
  if (o.seed && !o.sample) {
    std::cerr << "hyservo run: --seed needs --sample (it is the seed of the Monte Carlo sample)\n";
    return kExitBadInput;
  }
  if (o.sample) {
    try {
      const std::uint64_t seed =
          o.seed.value_or(scenario.uncertainty ? scenario.uncertainty->seed : std::uint64_t{1});
      scenario = hyservo::apply_draw(scenario, hyservo::draw_sample(scenario, seed, *o.sample));
    } catch (const hyservo::ScenarioError& e) {
      std::cerr << "hyservo run: --sample " << *o.sample << ": " << e.what() << "\n";
      return kExitBadInput;
    }
  }
  std::vector<std::string> names =
      o.controllers.empty() ? scenario.controllers : split_list(o.controllers);
  std::vector<std::unique_ptr<hyservo::Controller>> controllers;
  for (const auto& n : names) {
    try {
      controllers.push_back(hyservo::make_controller(scenario, n));
    } catch (const std::exception& e) {
      std::cerr << "hyservo run: --controller " << n << ": " << e.what() << "\n";
      return kExitBadInput;
    }
  }
  const fs::path out = o.out.empty() ? fs::path("results") / scenario.name : fs::path(o.out);
  // A folder that holds an earlier run is refused, or (--force) cleared of that run as a whole
  // first: never a mix of two runs' files.
  std::vector<fs::path> earlier;
  std::error_code ec;
  if (fs::is_directory(out, ec)) {
    for (const auto& e : fs::directory_iterator(out, ec)) {
      const fs::path& p = e.path();
      const std::string name = p.filename().string();
      if (p.extension() == ".csv" || name == "summary.json" || name == "check.json" ||
          name == "figures") {
        earlier.push_back(p);
      }
    }
  }
  if (!earlier.empty() && !o.force) {
    std::cerr << "hyservo run: --out " << out.string() << " holds an earlier run ("
              << earlier.front().filename().string() << (earlier.size() > 1 ? " and more" : "")
              << "); nothing was written. Use --force to replace it, or another --out\n";
    return kExitBadInput;
  }
  fs::create_directories(out, ec);
  if (ec) {
    std::cerr << "hyservo run: --out " << out.string() << ": cannot create folder: " << ec.message()
              << "\n";
    return kExitBadInput;
  }
  if (!earlier.empty()) {
    for (const auto& p : earlier) fs::remove_all(p, ec);
    if (!o.quiet) std::cout << "replacing the earlier run in " << out.string() << "\n";
  }

  hyservo::SimulationConfig cfg = scenario.simulation;
  cfg.record_every = o.every;
  cfg.record = !o.no_series;
  const hyservo::PlantModel plant = hyservo::make_plant(scenario);
  if (const auto srise = hyservo::srise_gains(scenario)) {
    const auto b = hyservo::feedforward_bound(hyservo::nominal_theta(scenario), scenario.trajectory,
                                              cfg.horizon_s, cfg.period_s, srise->gamma1);
    if (b.u_bar_V > cfg.u_sat_V) {
      std::cerr << "hyservo run: warning: " << scenario.name
                << ": the bound (13) fails: u_bar = " << b.u_bar_V << " V > u_sat = " << cfg.u_sat_V
                << " V, so SRISE's command is not guaranteed within the limit\n";
    }
  }

  std::vector<hyservo::SimulationResult> results;
  bool all_ok = true;
  for (auto& c : controllers) {
    hyservo::SimulationResult r;
    try {
      // The CSV is streamed as the run goes: memory stays bounded whatever the horizon.
      std::optional<hyservo::CsvFileSink> csv;
      if (cfg.record) csv.emplace(out / (std::string(c->name()) + ".csv"));
      r = hyservo::simulate(plant, scenario.nominal_parameters, *c, scenario.trajectory,
                            scenario.disturbance, cfg, nullptr, csv ? &*csv : nullptr);
    } catch (const std::invalid_argument& e) {
      std::cerr << "hyservo run: " << scenario.source << ": " << e.what() << "\n";
      return kExitBadInput;
    } catch (const std::exception& e) {
      std::cerr << "hyservo run: " << e.what() << "\n";
      return kExitRunFailed;
    }
    if (!r.completed) {
      all_ok = false;
      std::cerr << "hyservo run: " << scenario.name << " / " << r.controller << ": " << r.failure
                << "\n";
    }
    results.push_back(std::move(r));
  }
  std::optional<hyservo::TheoryReport> theory;
  if (hyservo::srise_gains(scenario))
    theory = hyservo::check_theory(scenario, /*with_identity=*/false);
  const auto claims = hyservo::evaluate_claims(scenario, results, theory);
  try {
    hyservo::write_summary(out / "summary.json", scenario, results, claims);
  } catch (const std::exception& e) {
    std::cerr << "hyservo run: " << e.what() << "\n";
    return kExitRunFailed;
  }
  if (!o.quiet) {
    print_table({hyservo::summary_json(scenario, results)}, std::cout);
    for (const auto& c : claims) {
      std::cout << "claim " << c.id << " (" << c.claim << "): " << hyservo::verdict_name(c.verdict)
                << " -- " << c.evidence << "\n";
    }
    std::cout << "wrote " << (out / "summary.json").string() << " and "
              << (cfg.record ? results.size() : 0) << " CSV file(s)\n";
  }
  return all_ok ? kExitOk : kExitRunFailed;
}

int table_command(const std::vector<std::string>& paths) {
  std::vector<json> summaries;
  for (const auto& p : paths) {
    fs::path file = fs::is_directory(p) ? fs::path(p) / "summary.json" : fs::path(p);
    std::ifstream in(file);
    if (!in) {
      std::cerr << "hyservo table: " << file.string() << ": cannot open\n";
      return kExitBadInput;
    }
    try {
      summaries.push_back(json::parse(in));
      (void)summaries.back().at("controllers");
    } catch (const std::exception& e) {
      std::cerr << "hyservo table: " << file.string() << ": not a hyservo summary: " << e.what()
                << "\n";
      return kExitBadInput;
    }
  }
  print_table(summaries, std::cout);
  return kExitOk;
}

/// max |signal| over [from, to) of every CSV in a results folder, read from the files.
int stats_command(const std::string& dir, const std::string& signal, double from, double to) {
  std::vector<fs::path> files;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    if (e.path().extension() == ".csv") files.push_back(e.path());
  }
  if (ec || files.empty()) {
    std::cerr << "hyservo stats: " << dir << ": no CSV files (" << ec.message() << ")\n";
    return kExitBadInput;
  }
  std::sort(files.begin(), files.end());
  int with_column = 0;
  for (const auto& f : files) {
    std::ifstream in(f);
    std::string header;
    std::getline(in, header);
    std::vector<std::string> names;
    std::stringstream hs(header);
    for (std::string n; std::getline(hs, n, ',');) names.push_back(n);
    const auto it = std::find(names.begin(), names.end(), signal);
    if (names.empty() || names.front() != "time_s" || it == names.end()) {
      std::cerr << "hyservo stats: " << f.string() << ": no column '" << signal << "'\n";
      continue;
    }
    ++with_column;
    const std::size_t col = static_cast<std::size_t>(it - names.begin());
    double peak = 0.0, at = 0.0;
    long rows = 0;
    for (std::string line; std::getline(in, line);) {
      std::stringstream ls(line);
      std::string cell;
      double t = 0.0, v = 0.0;
      for (std::size_t i = 0; std::getline(ls, cell, ',') && i <= col; ++i) {
        if (i == 0) t = std::stod(cell);
        if (i == col) v = std::stod(cell);
      }
      if (t >= from && t < to) {
        ++rows;
        if (std::fabs(v) > peak) {
          peak = std::fabs(v);
          at = t;
        }
      }
    }
    std::printf("%-12s max|%s| over [%g, %g) s = %.6g at t = %.4f s (%ld samples)\n",
                f.stem().string().c_str(), signal.c_str(), from, to, peak, at, rows);
  }
  return with_column > 0 ? kExitOk : kExitBadInput;
}

void print_theory(const hyservo::TheoryReport& r, std::ostream& os) {
  char buf[512];
  auto line = [&](const char* fmt, auto... args) {
    std::snprintf(buf, sizeof buf, fmt, args...);
    os << buf;
  };
  line("scenario %s\n", r.scenario.c_str());
  line(
      "1. theta_n = [%.6g, %.6g, %.6g] (V s^3/m, V s/m, V s^2/m); omega_h = %.6g rad/s; "
      "design model: omega_n = %.6g rad/s, zeta = %.4g\n",
      r.theta_nominal.theta1, r.theta_nominal.theta2, r.theta_nominal.theta3,
      r.hydraulic_natural_frequency_rad_per_s, r.modes.natural_frequency_rad_per_s,
      r.modes.damping_ratio);
  const auto& b = r.bound13.bound;
  line(
      "2. bound (13): %.4g (jerk) + %.4g (velocity) + %.4g (acceleration) + gamma1 %.4g = "
      "u_bar %.6g V vs u_sat %.4g V: %s\n",
      b.jerk_term_V, b.velocity_term_V, b.acceleration_term_V, b.gamma1_V, b.u_bar_V,
      r.bound13.u_sat_V, r.bound13.holds ? "holds" : "FAILS");
  if (!r.bound13.holds) {
    if (r.bound13.largest_gamma1_V) {
      line("   the largest gamma1 satisfying (13) is %.6g V\n", *r.bound13.largest_gamma1_V);
    } else {
      line("   no gamma1 > 0 satisfies (13) for this trajectory (sum of suprema %.6g V >= u_sat)\n",
           b.sum_of_suprema_V);
    }
  }
  if (r.coefficients && r.lambda) {
    const auto& c = *r.coefficients;
    line("3. c1..c5 (15, derived) = %.6g, %.6g, %.6g, %.6g, %.6g\n", c.c1, c.c2, c.c3, c.c4, c.c5);
    const auto& e = r.lambda->eigenvalues;
    line("   eig(Lambda (20)) = %.6g, %.6g, %.6g, %.6g, %.6g; lambda_min = %.6g: %s\n", e[0], e[1],
         e[2], e[3], e[4], r.lambda->lambda_min,
         r.lambda->positive_definite ? "positive definite" : "NOT positive definite");
  }
  if (r.beta) {
    const auto& be = *r.beta;
    line(
        "4. sigma1 = %.6g V/s, sigma2 = %.6g V/s^2 (Delta reconstructed along an SRISE run); "
        "beta_min (17) = %.6g vs beta = %.6g: %s\n",
        be.sigma1_V_per_s, be.sigma2_V_per_s2, be.beta_min, be.beta, be.holds ? "holds" : "FAILS");
    if (be.largest_jump_V > 0) {
      line(
          "   Delta jumps by %.6g V at a disturbance window's end (f' jumps): Assumption 3 holds "
          "only piecewise\n",
          be.largest_jump_V);
    }
  }
  if (r.identity) {
    os << "5. identity (22): rms residual / rms rhs =";
    for (std::size_t i = 0; i < r.identity->periods_s.size(); ++i) {
      line(" %.3g (T=%.2g s)", r.identity->relative_residual[i], r.identity->periods_s[i]);
    }
    if (!r.identity->applicable) {
      os << ": NOT APPLICABLE (the projection of tanh v or tanh z_f is active in more than half "
            "of the periods, outside the paper's analysis)\n";
    } else {
      os << (r.identity->converges ? ": converges (derived c1..c5 confirmed)\n"
                                   : ": DOES NOT converge\n");
    }
  }
  if (r.search) {
    const auto& g = *r.search;
    if (g.found) {
      line(
          "6. Lambda positive definite for this k1,k2,k3: e.g. kr1 = %.4g, kr2 = %.4g, gamma1 = "
          "%.4g (lambda_min %.4g)\n",
          g.kr1, g.kr2, g.gamma1, g.lambda_min);
    } else {
      line(
          "6. no kr1 in [%.0e, %.0e], kr2 in [%.0e, %.0e], gamma1 within (13) makes Lambda "
          "positive definite for this k1,k2,k3 (best lambda_min %.4g at kr1 = %.4g, kr2 = %.4g)\n",
          g.kr1_min, g.kr1_max, g.kr2_min, g.kr2_max, g.lambda_min, g.kr1, g.kr2);
    }
  }
  line("Theorem 1's conditions (Lambda PD and (17)): %s\n",
       r.theorem1_conditions_hold ? "hold" : "do NOT hold");
}

int check_command(const std::string& path, bool as_json, bool no_identity) {
  hyservo::Scenario scenario;
  try {
    scenario = path.empty() ? hyservo::default_scenario() : hyservo::load_scenario(path);
  } catch (const hyservo::ScenarioError& e) {
    std::cerr << "hyservo check: " << e.what() << "\n";
    return kExitBadInput;
  }
  const hyservo::TheoryReport r = hyservo::check_theory(scenario, !no_identity);
  if (as_json) {
    std::cout << hyservo::theory_json(r).dump(2) << "\n";
  } else {
    print_theory(r, std::cout);
  }
  return kExitOk;
}

struct BatchOptions {
  std::string scenario;
  std::vector<std::string> grids;
  std::string controllers;
  int threads = 0;
  std::string out;
};

int batch_command(const BatchOptions& o) {
  std::string text, source;
  if (o.scenario.empty()) {
    text = std::string(hyservo::default_scenario_text());
    source = "<built-in consistent-case1>";
  } else {
    if (!hyservo::cli::read_text(o.scenario, text)) {
      std::cerr << "hyservo batch: " << o.scenario << ": cannot open scenario file\n";
      return kExitBadInput;
    }
    source = o.scenario;
  }
  std::vector<hyservo::GridAxis> axes;
  try {
    for (const auto& g : o.grids) axes.push_back(hyservo::parse_grid_axis(g));
  } catch (const std::invalid_argument& e) {
    std::cerr << "hyservo batch: --grid " << e.what() << "\n";
    return kExitBadInput;
  }
  const auto variants = hyservo::grid_variants(axes);
  std::vector<hyservo::Scenario> scenarios;
  scenarios.reserve(variants.size());
  for (std::size_t v = 0; v < variants.size(); ++v) {
    try {
      scenarios.push_back(hyservo::parse_scenario(text, source, variants[v]));
    } catch (const hyservo::ScenarioError& e) {
      std::cerr << "hyservo batch: variant " << v << ": " << e.what() << "\n";
      return kExitBadInput;
    }
  }
  const std::vector<std::string> names =
      o.controllers.empty() ? scenarios.front().controllers : split_list(o.controllers);
  for (const auto& n : names) {
    try {
      (void)hyservo::make_controller(scenarios.front(), n);
    } catch (const std::exception& e) {
      std::cerr << "hyservo batch: --controller " << n << ": " << e.what() << "\n";
      return kExitBadInput;
    }
  }
  const auto start = std::chrono::steady_clock::now();
  const std::vector<hyservo::BatchRun> runs = hyservo::run_batch(scenarios, names, o.threads);
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  int failed = 0;
  for (const auto& r : runs) failed += r.completed ? 0 : 1;
  const fs::path out = o.out.empty()
                           ? fs::path("results") / ("batch-" + scenarios.front().name + ".csv")
                           : fs::path(o.out);
  try {
    if (!out.parent_path().empty()) fs::create_directories(out.parent_path());
    hyservo::write_file_atomically(out, hyservo::batch_csv(axes, variants, runs));
  } catch (const std::exception& e) {
    std::cerr << "hyservo batch: " << e.what() << "\n";
    return kExitRunFailed;
  }
  std::printf(
      "%zu variants x %zu controllers = %zu runs in %.3f s (%.1f runs/s); %d failed; "
      "wrote %s\n",
      variants.size(), names.size(), runs.size(), wall, static_cast<double>(runs.size()) / wall,
      failed, out.string().c_str());
  return failed ? kExitRunFailed : kExitOk;
}

/// The figure and report generator: tools/hyservo_report.py, installed beside the binary's
/// share/ folder or found in the source tree this binary was built from.
std::string report_script() {
  if (const char* env = std::getenv("HYSERVO_REPORT_SCRIPT")) return env;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const fs::path installed =
        exe.parent_path() / ".." / "share" / "hyservo" / "tools" / "hyservo_report.py";
    if (fs::exists(installed)) return installed.string();
  }
  return std::string(HYSERVO_SOURCE_TOOLS_DIR) + "/hyservo_report.py";
}

/// Debian's python3 (where python3-matplotlib installs) unless HYSERVO_PYTHON says otherwise.
std::string python() {
  if (const char* env = std::getenv("HYSERVO_PYTHON")) return env;
  if (::access("/usr/bin/python3", X_OK) == 0) return "/usr/bin/python3";
  return "python3";
}

int spawn(const std::vector<std::string>& args, bool quiet = false) {
  std::vector<char*> argv;
  argv.reserve(args.size() + 1);
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  if (quiet) {
    posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
    posix_spawn_file_actions_addopen(&actions, 2, "/dev/null", O_WRONLY, 0);
  }
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) return -1;
  int status = 0;
  if (waitpid(pid, &status, 0) < 0) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

int report_tool(const char* command, const std::vector<std::string>& args) {
  const std::string py = python();
  if (spawn({py, "-c", "import matplotlib"}, true) != 0) {
    std::cerr << "hyservo " << command << ": matplotlib is not available to " << py
              << ": install it with 'apt-get install python3-matplotlib' (./run.sh does), or set "
                 "HYSERVO_PYTHON to a python that has it\n";
    return kExitRunFailed;
  }
  const std::string script = report_script();
  if (!fs::exists(script)) {
    std::cerr << "hyservo " << command << ": " << script
              << " not found (set HYSERVO_REPORT_SCRIPT)\n";
    return kExitRunFailed;
  }
  std::vector<std::string> argv = {py, script, command};
  argv.insert(argv.end(), args.begin(), args.end());
  const int rc = spawn(argv);
  return rc == 0 ? kExitOk : (rc == 2 ? kExitBadInput : kExitRunFailed);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "hyservo: simulate and control valve-controlled electro-hydraulic servo systems "
      "(SRISE and RISE of Bai et al.)"};
  app.set_version_flag("--version", std::string("hyservo ") + hyservo::kVersion);
  app.require_subcommand(1);

  RunOptions ro;
  CLI::App* run = app.add_subcommand(
      "run",
      "Run a scenario with its controllers; write DIR/<controller>.csv and DIR/summary.json");
  run->add_option("scenario", ro.scenario,
                  "Scenario TOML file (default: the built-in consistent Case 1)");
  run->add_option("--controller", ro.controllers,
                  "Comma-separated controllers to run (default: all the scenario defines)");
  run->add_option("--out", ro.out, "Output folder (default: results/<scenario name>)");
  run->add_option("--every", ro.every, "Store every N-th controller period in the CSV")
      ->check(CLI::Range(1, 1000000));
  run->add_flag("--quiet", ro.quiet, "Print no table");
  run->add_flag("--force", ro.force,
                "Replace an earlier run in the output folder (otherwise such a folder is refused)");
  run->add_flag("--no-series", ro.no_series,
                "Store no time series and write no CSV (metrics and summary.json only)");
  run->add_option("--sample", ro.sample,
                  "Replay Monte Carlo sample K of the scenario's [uncertainty] exactly (as "
                  "hyservo montecarlo ran it)");
  run->add_option("--seed", ro.seed, "Seed of --sample (default: [uncertainty] seed)");

  std::vector<std::string> table_paths;
  CLI::App* table = app.add_subcommand(
      "table", "Print the metrics table of finished runs (summary.json files or their folders)");
  table->add_option("summaries", table_paths, "summary.json files or folders holding one")
      ->required();

  std::string stats_dir, stats_signal = "z1_m";
  double stats_from = 0.0, stats_to = 1e300;
  CLI::App* stats = app.add_subcommand(
      "stats", "max |signal| over a time window, for every CSV of a results folder");
  stats->add_option("results", stats_dir, "Folder holding the CSV files of a run")->required();
  stats->add_option("--signal", stats_signal, "Column name (default z1_m)");
  stats->add_option("--from", stats_from, "Window start [s] (default 0)");
  stats->add_option("--to", stats_to, "Window end, excluded [s] (default: the end)");

  std::string check_path;
  bool check_json = false, check_no_identity = false;
  CLI::App* check = app.add_subcommand(
      "check",
      "The paper's conditions for a scenario: (13), Lambda (20), beta (17), identity (22)");
  check->add_option("scenario", check_path, "Scenario TOML file (default: the built-in one)");
  check->add_flag("--json", check_json, "Print JSON");
  check->add_flag("--no-identity", check_no_identity, "Skip the (slower) identity check (22)");

  BatchOptions bo;
  CLI::App* batch = app.add_subcommand(
      "batch",
      "Run a grid of scenario variants on all cores; write one CSV row of metrics per run");
  batch->add_option("scenario", bo.scenario, "Scenario TOML file (default: the built-in one)");
  batch->add_option("--grid", bo.grids,
                    "KEY=V1,V2,... or KEY=START:STOP:COUNT, KEY a dotted scenario key (e.g. "
                    "plant.mass_kg, controllers.srise.kr1); repeat for a product grid");
  batch->add_option("--controller", bo.controllers, "Comma-separated controllers (default: all)");
  batch->add_option("--threads", bo.threads, "Threads (default 0: all cores)")
      ->check(CLI::Range(0, 1024));
  batch->add_option("--out", bo.out, "Output CSV (default results/batch-<scenario>.csv)");

  std::vector<std::string> plot_dirs;
  std::string plot_compare;
  CLI::App* plot = app.add_subcommand(
      "plot",
      "Render the figures of finished runs or Monte Carlo studies from their files (into "
      "DIR/figures/)");
  plot->add_option("results", plot_dirs,
                   "Results folders (summary.json and CSVs, or montecarlo.json and samples.csv)")
      ->required();
  plot->add_option("--compare", plot_compare,
                   "Also draw one figure comparing the Monte Carlo studies: STEM.png and STEM.svg");

  std::string report_root = "results", report_out;
  CLI::App* report = app.add_subcommand(
      "report", "Write one self-contained HTML page for every results folder under ROOT");
  report->add_option("root", report_root,
                     "Folder holding one folder per scenario run (default results)");
  report->add_option("--out", report_out, "Output file (default ROOT/report.html)");

  hyservo::cli::MonteCarloOptions mco;
  hyservo::cli::MergeOptions mgo;
  hyservo::cli::TuneOptions tno;
  const auto study = hyservo::cli::add_study_commands(app, mco, mgo, tno);

  CLI::App* print_default =
      app.add_subcommand("default-scenario", "Print the built-in default scenario (TOML)");

  bool list_json = false;
  CLI::App* list_controllers = app.add_subcommand(
      "controllers", "List the registered controllers with every gain's unit, range and default");
  list_controllers->add_flag("--json", list_json, "Print JSON");
  CLI::App* list_plants = app.add_subcommand(
      "plants", "List the registered plant models with every parameter's unit, range and default");
  list_plants->add_flag("--json", list_json, "Print JSON");

  // --plugin on every command.
  std::vector<std::string> plugins;
  for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) {
    sub->add_option("--plugin", plugins,
                    "Load controllers or plant models from a shared library built against this "
                    "hyservo (repeatable; a scenario file never loads code)");
  }

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? kExitOk : kExitBadInput;
  }
  for (const std::string& p : plugins) {
    try {
      hyservo::Registry::instance().load_plugin(p);
    } catch (const std::exception& e) {
      std::cerr << "hyservo: --plugin " << e.what() << "\n";
      return kExitBadInput;
    }
  }
  try {
    if (*list_controllers) return hyservo::cli::list_command(false, list_json);
    if (*list_plants) return hyservo::cli::list_command(true, list_json);
    if (*run) return run_command(ro);
    if (*batch) return batch_command(bo);
    if (*study[0]) return hyservo::cli::montecarlo_command(mco);
    if (*study[1]) return hyservo::cli::merge_command(mgo);
    if (*study[2]) return hyservo::cli::tune_command(tno);
    if (*plot) {
      std::vector<std::string> a;
      if (!plot_compare.empty()) a = {"--compare", plot_compare};
      a.insert(a.end(), plot_dirs.begin(), plot_dirs.end());
      return report_tool("plot", a);
    }
    if (*report) {
      std::vector<std::string> a = {report_root};
      if (!report_out.empty()) a.push_back(report_out);
      return report_tool("report", a);
    }
    if (*table) return table_command(table_paths);
    if (*check) return check_command(check_path, check_json, check_no_identity);
    if (*stats) return stats_command(stats_dir, stats_signal, stats_from, stats_to);
    if (*print_default) {
      std::cout << hyservo::default_scenario_text();
      return kExitOk;
    }
  } catch (const std::exception& e) {
    std::cerr << "hyservo: " << e.what() << "\n";
    return kExitRunFailed;
  }
  return kExitBadInput;
}
