#include "hyservo/io/run.hpp"

#include <algorithm>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "hyservo/control/srise.hpp"
#include "hyservo/io/mat_output.hpp"
#include "hyservo/io/output.hpp"
#include "hyservo/theory/theory.hpp"

namespace hyservo {

std::optional<SeriesFormat> series_format(std::string_view name) noexcept {
  if (name == "csv") return SeriesFormat::csv;
  if (name == "mat") return SeriesFormat::mat;
  if (name == "both") return SeriesFormat::both;
  return std::nullopt;
}

namespace {

// One controller's entry of summary.json, with the scenario's name: the .mat file's `summary`.
nlohmann::json mat_summary(const Scenario& s, const SimulationResult& r) {
  nlohmann::json j = controller_summary_json(s, r);
  j["scenario"] = s.name;
  j["controller"] = r.controller;
  return j;
}

}  // namespace

bool ScenarioRun::all_completed() const noexcept {
  return std::all_of(results.begin(), results.end(),
                     [](const SimulationResult& r) { return r.completed; });
}

ScenarioRun run_scenario(const Scenario& s, const RunSettings& settings,
                         const std::filesystem::path& dir) {
  const std::vector<std::string>& names =
      settings.controllers.empty() ? s.controllers : settings.controllers;
  std::vector<std::unique_ptr<Controller>> controllers;
  controllers.reserve(names.size());
  for (const std::string& n : names) controllers.push_back(make_controller(s, n));
  SimulationConfig cfg = s.simulation;
  cfg.record = settings.series;
  cfg.record_every = settings.record_every;
  cfg.validate();

  ScenarioRun run;
  if (const auto g = srise_gains(s)) {
    const FeedforwardBound b =
        feedforward_bound(nominal_theta(s), s.trajectory, cfg.horizon_s, cfg.period_s, g->gamma1);
    if (b.u_bar_V > cfg.u_sat_V) run.failed_bound13 = b;
  }
  const PlantModel plant = make_plant(s);
  const bool csv_out = cfg.record && settings.format != SeriesFormat::mat;
  const bool mat_out = cfg.record && settings.format != SeriesFormat::csv;
  for (auto& c : controllers) {
    std::optional<CsvFileSink> csv;
    std::optional<MatSeriesBuffer> mat;
    std::optional<TeeSink> both;
    if (csv_out) csv.emplace(dir / (std::string(c->name()) + ".csv"));
    if (mat_out) mat.emplace();
    SeriesSink* sink = nullptr;
    if (csv && mat) {
      both.emplace(*csv, *mat);
      sink = &*both;
    } else if (csv) {
      sink = &*csv;
    } else if (mat) {
      sink = &*mat;
    }
    run.results.push_back(
        simulate(plant, s.nominal_parameters, *c, s.trajectory, s.disturbance, cfg, nullptr, sink));
    if (run.results.back().not_finite_from_start) {
      throw std::invalid_argument(
          std::string(c->name()) + ": " + run.results.back().failure +
          " in the first period, from the initial state: the scenario's values cannot be "
          "simulated (the plant's " +
          plant_stiffness_text(s.true_parameters) + "; or the controller's gains)");
    }
    if (mat) {
      write_mat_file(dir / (std::string(c->name()) + ".mat"), *mat,
                     mat_summary(s, run.results.back()));
    }
  }
  // The paper's claims are judged only where the scenario says it reproduces the paper, or
  // names the claims to judge.
  if (s.reproduces_paper || !s.judged_claims.empty()) {
    std::optional<TheoryReport> theory;
    if (srise_gains(s)) theory = check_theory(s, /*with_identity=*/false);
    run.claims = evaluate_claims(s, run.results, theory);
    if (!s.judged_claims.empty()) {
      std::erase_if(run.claims, [&](const ClaimVerdict& c) {
        return std::find(s.judged_claims.begin(), s.judged_claims.end(), c.id) ==
               s.judged_claims.end();
      });
    }
  }
  write_summary(dir / "summary.json", s, run.results, run.claims);
  return run;
}

namespace {

std::string cell(const nlohmann::json& v, double scale, const char* format) {
  if (v.is_null()) return "-";
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v.get<double>() * scale);
  return buf;
}

struct Column {
  const char* metric;
  const char* header;
  const char* format;
};
constexpr Column kColumns[] = {{"max_abs_error_m", "max|e| mm", "%.4g"},
                               {"rms_error_m", "rms e mm", "%.4g"},
                               {"max_abs_error_before_disturbance_m", "pre-d mm", "%.4g"},
                               {"max_abs_error_disturbance_m", "dist mm", "%.4g"},
                               {"max_abs_error_final_m", "final mm", "%.4g"},
                               {"max_abs_u_cmd_V", "max|ucmd|V", "%.4g"},
                               {"saturated_fraction", "sat frac", "%.3f"},
                               {"first_saturation_s", "1st sat s", "%.4g"}};

}  // namespace

std::string metrics_table(const std::vector<nlohmann::json>& summaries) {
  std::string out;
  char line[512];
  std::snprintf(line, sizeof line, "%-26s %-10s", "scenario", "ctrl");
  out += line;
  for (const Column& c : kColumns) {
    std::snprintf(line, sizeof line, " %10s", c.header);
    out += line;
  }
  out += " status\n";
  for (const nlohmann::json& s : summaries) {
    // In the registry's order (SRISE, RISE, PID, then the others), then any not registered.
    std::vector<std::string> names;
    for (const auto& n : known_controllers()) {
      if (s.at("controllers").contains(n)) names.push_back(n);
    }
    for (const auto& [n, c] : s.at("controllers").items()) {
      if (std::find(names.begin(), names.end(), n) == names.end()) names.push_back(n);
    }
    for (const std::string& name : names) {
      const nlohmann::json& c = s.at("controllers").at(name);
      std::snprintf(line, sizeof line, "%-26s %-10s", s.at("scenario").get<std::string>().c_str(),
                    name.c_str());
      out += line;
      for (const Column& col : kColumns) {
        const MetricInfo* m = find_metric(col.metric);
        std::snprintf(
            line, sizeof line, " %10s",
            cell(c.value(col.metric, nlohmann::json()), m->display_scale, col.format).c_str());
        out += line;
      }
      out += c.at("completed").get<bool>() ? " ok\n" : " FAILED\n";
    }
  }
  return out;
}

}  // namespace hyservo
