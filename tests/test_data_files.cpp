// A reference and a force read from CSV files ([trajectory] type "file", [[disturbance]] type
// "file"): the numbers they give and the errors bad files get.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "hyservo/hyservo.hpp"
#include "scenario_files.hpp"

using namespace hyservo;
namespace fs = std::filesystem;

namespace {

std::string case1_text() {
  return test::scenario_text("consistent-case1");
}

class DataFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("hyservo-data-" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string write(const std::string& name, const std::string& text) const {
    std::ofstream(dir_ / name) << text;
    return (dir_ / name).string();
  }
  // Case 1's reference x1d = a sin(π t)(1 − exp(−0.01 t²)) sampled every `step` s to 20 s.
  std::string case1_reference(double step) const {
    std::string text = "time_s,x_m\n";
    char line[96];
    for (long i = 0; i <= std::lround(20.0 / step); ++i) {
      const double t = static_cast<double>(i) * step;
      std::snprintf(line, sizeof line, "%.17g,%.17g\n", t,
                    0.02 * std::sin(M_PI * t) * (1.0 - std::exp(-0.01 * t * t)));
      text += line;
    }
    return write("case1-reference.csv", text);
  }
  fs::path dir_;
};

Metrics run(const Scenario& s, const char* controller) {
  const PlantModel plant = make_plant(s);
  auto c = make_controller(s, controller);
  return simulate(plant, s.nominal_parameters, *c, s.trajectory, s.disturbance, s.simulation)
      .metrics;
}

std::string refusal(const std::string& text, const std::vector<ScenarioOverride>& o = {}) {
  try {
    (void)parse_scenario(text, "case1", o);
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

// docs/scenarios.md: a file sampling Case 1's reference at 1 ms (position only) gives the built-in
// run's max|z1| within 1e-9 (relative; measured: 5e-11), the derivatives at the samples those of
// the degree-6 polynomial through the 7 nearest.
TEST_F(DataFiles, ACsvSamplingTheBuiltInReferenceReproducesItsRun) {
  const Scenario built_in = parse_scenario(case1_text(), "case1");
  const std::string file = case1_reference(1e-3);
  const Scenario from_file = parse_scenario(
      case1_text(), "case1", {{"trajectory", "{type = \"file\", file = \"" + file + "\"}"}});
  ASSERT_TRUE(std::holds_alternative<SampledTrajectory>(from_file.trajectory));
  for (const char* controller : {"srise", "rise", "pid"}) {
    const double a = run(built_in, controller).max_abs_error_m;
    const double b = run(from_file, controller).max_abs_error_m;
    EXPECT_NEAR(b, a, 1e-9 * a) << controller;
  }
}

// A constant force read from a file is the constant disturbance, bit for bit, over the file.
TEST_F(DataFiles, AForceFileGivesTheForceItHolds) {
  std::string text = "# a constant 500 N\ntime_s, f_N\n";
  for (int i = 0; i <= 50; ++i) text += std::to_string(0.1 * i) + ",500\n";
  const std::string file = write("force.csv", text);
  const std::vector<ScenarioOverride> horizon{{"simulation.horizon_s", "5"}};
  auto with = [&](const std::string& d) {
    return parse_scenario(case1_text() + "\n[[disturbance]]\n" + d, "case1", horizon);
  };
  const Scenario from_file = with("type = \"file\"\nfile = \"" + file + "\"\n");
  const Scenario constant = with("type = \"constant\"\nvalue_N = 500.0\n");
  const Metrics a = run(from_file, "pid"), b = run(constant, "pid");
  EXPECT_EQ(a.max_abs_error_m, b.max_abs_error_m);
  EXPECT_EQ(a.rms_error_m, b.rms_error_m);
  // Between samples: linear, and `scale` multiplies.
  const Scenario scaled = with("type = \"file\"\nfile = \"" + file + "\"\nscale = -2.0\n");
  EXPECT_DOUBLE_EQ(scaled.disturbance.force_N(1.234), -1000.0);
  EXPECT_EQ(scaled.disturbance.force_N(5.5), 0.0);  // after the file's end
}

TEST_F(DataFiles, AFileNamedRelativelyIsFoundBesideItsScenario) {
  write("ref.csv", "time_s,x_m\n0,0\n0.5,0.001\n1,0.002\n1.5,0.002\n2,0.002\n");
  const std::string scenario = write("s.toml", case1_text());
  const Scenario s = load_scenario(
      scenario,
      {{"simulation.horizon_s", "2"}, {"trajectory", "{type = \"file\", file = \"ref.csv\"}"}});
  EXPECT_DOUBLE_EQ(evaluate(s.trajectory, 1.0).x_m, 0.002);
}

TEST_F(DataFiles, BadFilesAreRefusedSayingWhereAndWhy) {
  auto trajectory = [&](const std::string& name, const std::string& text) {
    const std::string file = write(name, text);
    return refusal(case1_text(), {{"trajectory", "{type = \"file\", file = \"" + file + "\"}"}});
  };
  auto expect_says = [](const std::string& message, const std::string& what) {
    EXPECT_NE(message.find(what), std::string::npos) << message;
    EXPECT_NE(message.find("trajectory.file"), std::string::npos) << message;
  };
  expect_says(trajectory("a.csv", "time_s,x_m\n0,0\n0.1,0\n0.25,0\n"), "uniformly spaced");
  expect_says(trajectory("b.csv", "time_s,y\n0,0\n0.1,0\n"), "expected columns time_s and x_m");
  expect_says(trajectory("c.csv", "time_s,x_m\n0,0\n0.1,abc\n"), "c.csv:3: x_m = 'abc'");
  expect_says(trajectory("d.csv", "time_s,x_m\n0,0\n0.1\n"), "d.csv:3: 1 values, expected 2");
  expect_says(trajectory("e.csv", "time_s,x_m\n0.5,0\n0.6,0\n"), "must start at 0");
  expect_says(trajectory("f.csv", "time_s,x_m\n0,0\n"), "two rows or more");
  expect_says(trajectory("g.csv", "time_s,x_m\n0,0\n0.1,nan\n"), "expected a finite number");
  const std::string missing =
      refusal(case1_text(), {{"trajectory", "{type = \"file\", file = \"/nonexistent/x.csv\"}"}});
  expect_says(missing, "cannot open");
  const std::string folder = refusal(
      case1_text(), {{"trajectory", "{type = \"file\", file = \"" + dir_.string() + "\"}"}});
  expect_says(folder, "is a folder");
  // A file shorter than the run.
  expect_says(trajectory("h.csv", "time_s,x_m\n0,0\n1,0\n"), "end at 1 s");
}

// type = "samples": the same reference written inline, as Python's with_reference() writes it.
TEST_F(DataFiles, InlineSamplesAreTheFileReference) {
  const std::string file = write("r.csv", "time_s,x_m\n0,0\n0.5,0.001\n1,0.003\n1.5,0.002\n");
  const std::vector<ScenarioOverride> horizon{{"simulation.horizon_s", "1.5"}};
  auto with = [&](const std::string& table) {
    std::vector<ScenarioOverride> o = horizon;
    o.push_back({"trajectory", table});
    return parse_scenario(case1_text(), "case1", o);
  };
  const Scenario a = with("{type = \"file\", file = \"" + file + "\"}");
  const Scenario b = with("{type = \"samples\", step_s = 0.5, x_m = [0, 0.001, 0.003, 0.002]}");
  EXPECT_EQ(a.trajectory, b.trajectory);
  const std::string wrong =
      refusal(case1_text(), {{"simulation.horizon_s", "1.5"},
                             {"trajectory",
                              "{type = \"samples\", step_s = 0.5, x_m = [0, 0.001, 0.003, "
                              "0.002], v_m_per_s = [0, 0]}"}});
  EXPECT_NE(wrong.find("trajectory.v_m_per_s"), std::string::npos) << wrong;
  EXPECT_NE(wrong.find("expected an array of 4 numbers"), std::string::npos) << wrong;
  const std::string force =
      refusal(case1_text() + "\n[[disturbance]]\ntype = \"samples\"\nstep_s = 0.1\nf_N = [1.0]\n");
  EXPECT_NE(force.find("disturbance[1].f_N: expected two samples"), std::string::npos) << force;
}

// One dropped sample in a long log moves the mean step: the first row off it was far from the
// drop (the message named row 2 for a gap at row 2503). The interval that differs is named.
TEST(UniformStep, NamesTheIntervalThatDiffers) {
  std::vector<double> t;
  for (int i = 0; i < 5000; ++i) t.push_back((i < 2502 ? i : i + 1) * 0.0002);
  try {
    (void)uniform_step(t);
    ADD_FAILURE() << "accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()),
              "time_s = 0.5006 at row 2503: the samples must be uniformly spaced (a step of "
              "0.0004 s after 2501 steps of 0.0002 s)");
  }
  t.resize(2502);
  EXPECT_DOUBLE_EQ(uniform_step(t), 0.0002);
}
