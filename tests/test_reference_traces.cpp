// Reference traces of the consistent cases, pinned with per-signal tolerances. The traces in
// tests/data/ are decimated to every 0.1 s (every 500th controller period). After a deliberate
// change of the numerics, regenerate them with
//   HYSERVO_REGENERATE_TRACES=1 build/release/tests/test_reference_traces
// and say why in the commit.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>

#include "hyservo/io/output.hpp"
#include "hyservo/scenario/scenario.hpp"

using namespace hyservo;

namespace {

struct Csv {
  std::vector<std::string> names;
  std::vector<std::vector<double>> columns;
};

Csv read_csv(const std::string& path) {
  std::ifstream in(path);
  Csv csv;
  std::string line;
  if (!std::getline(in, line)) return csv;
  std::stringstream header(line);
  for (std::string name; std::getline(header, name, ',');) csv.names.push_back(name);
  csv.columns.resize(csv.names.size());
  while (std::getline(in, line)) {
    std::stringstream row(line);
    std::size_t i = 0;
    for (std::string cell; std::getline(row, cell, ',') && i < csv.columns.size(); ++i) {
      csv.columns[i].push_back(std::stod(cell));
    }
  }
  return csv;
}

// Tolerance of each signal: absolute floor plus a share of the signal's range in the trace.
struct Tolerance {
  double abs;
  double rel_of_peak;
};
const std::map<std::string, Tolerance> kTolerances = {
    {"time_s", {1e-12, 0}},           {"x1d_m", {1e-12, 0}},         {"x1_m", {1e-10, 1e-6}},
    {"x2_m_per_s", {1e-9, 1e-6}},     {"x3_m_per_s2", {1e-7, 1e-5}}, {"z1_m", {1e-10, 1e-5}},
    {"u_cmd_V", {1e-8, 1e-6}},        {"u_V", {1e-8, 1e-6}},         {"f_N", {1e-9, 0}},
    {"pL_Pa", {1e-3, 1e-6}},          {"tanh_zf", {1e-9, 1e-5}},     {"tanh_v", {1e-9, 1e-5}},
    {"rise_integral_V", {1e-9, 1e-5}}};

class ReferenceTrace : public ::testing::TestWithParam<std::tuple<std::string, std::string>> {};

TEST_P(ReferenceTrace, MatchesPinnedTrace) {
  const auto& [scenario_name, controller] = GetParam();
  const Scenario s =
      load_scenario(std::string(HYSERVO_SOURCE_DIR) + "/scenarios/" + scenario_name + ".toml");
  SimulationConfig cfg = s.simulation;
  cfg.record_every = 500;
  auto c = make_controller(s, controller);
  const SimulationResult r =
      simulate(make_plant(s), s.nominal_parameters, *c, s.trajectory, s.disturbance, cfg);
  ASSERT_TRUE(r.completed) << r.failure;
  const std::string path =
      std::string(HYSERVO_TEST_DATA_DIR) + "/" + scenario_name + "-" + controller + ".csv";
  if (std::getenv("HYSERVO_REGENERATE_TRACES")) {
    write_csv(path, r.series);
    GTEST_SKIP() << "regenerated " << path;
  }
  const Csv ref = read_csv(path);
  ASSERT_EQ(ref.names, r.series.names) << path;
  ASSERT_EQ(ref.columns.front().size(), r.series.rows()) << path;
  for (std::size_t i = 0; i < ref.names.size(); ++i) {
    const Tolerance tol = kTolerances.at(ref.names[i]);
    const auto& want = ref.columns[i];
    const auto& got = r.series.columns[i];
    double peak = 0;
    for (double v : want) peak = std::max(peak, std::fabs(v));
    const double allowed = tol.abs + tol.rel_of_peak * peak;
    for (std::size_t k = 0; k < want.size(); ++k) {
      ASSERT_NEAR(got[k], want[k], allowed) << ref.names[i] << " at t = " << ref.columns[0][k];
    }
  }
}

INSTANTIATE_TEST_SUITE_P(ConsistentCases, ReferenceTrace,
                         ::testing::Combine(::testing::Values("consistent-case1",
                                                              "consistent-case2"),
                                            ::testing::Values("srise", "rise")),
                         [](const auto& param_info) {
                           std::string n =
                               std::get<0>(param_info.param) + "_" + std::get<1>(param_info.param);
                           std::replace(n.begin(), n.end(), '-', '_');
                           return n;
                         });

}  // namespace
