// The benchmark (studies/benchmark.hpp): suite files read or refused by name, the scorecard read
// off the steps' results, and a short suite run, kept and refused on another folder's inputs.
#include <gtest/gtest.h>

#include <unistd.h>
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "hyservo/io/run.hpp"
#include "hyservo/scenario/scenario.hpp"
#include "hyservo/studies/benchmark.hpp"

namespace hyservo {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const std::string kHead = "name = \"t\"\ncontrollers = [\"srise\", \"pid\"]\n";
const std::string kRun =
    "[[step]]\nname = \"a\"\nkind = \"run\"\nscenario = \"x.toml\"\n"
    "[[step.score]]\nname = \"err\"\nvalue = \"max_abs_error_m\"\nscale = 1000.0\nunit = \"mm\"\n";

std::string error_of(const std::string& text) {
  try {
    (void)parse_benchmark_suite(text, "suite.toml", ".");
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "";
}

TEST(BenchmarkSuite, ReadsStepsScoresAndDefaults) {
  const BenchmarkSuite s = parse_benchmark_suite(
      kHead + kRun +
          "[[step]]\nname = \"t1\"\nkind = \"tune\"\nscenario = \"y.toml\"\nsamples = 4\n"
          "objective = \"rms\"\nlambda_report_only = true\n"
          "[[step]]\nname = \"m\"\nkind = \"montecarlo\"\nscenario = \"tuned:t1\"\n"
          "set = [\"simulation.horizon_s=2\"]\n",
      "suite.toml", "dir");
  ASSERT_EQ(s.steps.size(), 3u);
  EXPECT_EQ(s.controllers, (std::vector<std::string>{"srise", "pid"}));
  EXPECT_EQ(s.steps[0].kind, BenchmarkStepKind::run);
  ASSERT_EQ(s.steps[0].scores.size(), 1u);
  EXPECT_EQ(s.steps[0].scores[0].scale, 1000.0);
  EXPECT_TRUE(s.steps[0].scores[0].lower_is_better);
  EXPECT_EQ(s.steps[1].objective, "rms");
  EXPECT_EQ(s.steps[1].samples, 4);
  EXPECT_EQ(s.steps[1].max_evaluations, 300);  // the tuner's default
  EXPECT_EQ(s.steps[1].max_variation_per_u_sat, 20.0);
  EXPECT_TRUE(s.steps[1].lambda_report_only);
  EXPECT_EQ(s.steps[2].samples, 100);  // a study's default N
  EXPECT_EQ(s.steps[2].set, (std::vector<std::string>{"simulation.horizon_s=2"}));
  EXPECT_EQ(s.steps[0].series_every, 0);  // a run step writes no series unless asked
  // The digest's input: two steps that differ in one setting differ in their declaration.
  EXPECT_NE(s.steps[1].declaration().dump(), s.steps[2].declaration().dump());
}

TEST(BenchmarkSuite, RefusesBadInputByFileLineAndKey) {
  EXPECT_NE(error_of(kHead + "[[step]]\nname = \"a\"\nkidn = \"run\"\nscenario = \"x\"\n")
                .find("did you mean 'kind'"),
            std::string::npos);
  EXPECT_NE(error_of(kHead + "[[step]]\nname = \"a\"\nkind = \"walk\"\nscenario = \"x\"\n")
                .find("suite.toml:5:8: step[0].kind = \"walk\": expected one of \"run\", "
                      "\"batch\", \"montecarlo\", \"tune\""),
            std::string::npos);
  const std::string batch = "[[step]]\nname = \"b\"\nkind = \"batch\"\nscenario = \"x\"\n";
  EXPECT_NE(error_of(kHead + batch).find("a batch step needs grid"), std::string::npos);
  EXPECT_NE(error_of(kHead + batch + "grid = [\"plant.mass_kg=1,2\", \"plant.mass_kg=3\"]\n")
                .find("suite.toml:7:30: step[0].grid: \"plant.mass_kg=3\": grid key "
                      "'plant.mass_kg' is given twice"),
            std::string::npos);
  EXPECT_NE(error_of(kHead + kRun +
                     "[[step]]\nname = \"b\"\nkind = \"run\"\n"
                     "scenario = \"tuned:a\"\n")
                .find("\"tuned:a\": no tune step of that name before this one"),
            std::string::npos);
  EXPECT_NE(error_of(kHead + kRun + kRun).find("a second step of that name"), std::string::npos);
  EXPECT_NE(error_of(kHead + kRun +
                     "[[step]]\nname = \"b\"\nkind = \"run\"\nscenario = \"x\"\n"
                     "[[step.score]]\nname = \"err\"\nvalue = \"rms_error_m\"\n")
                .find("score 'err' is declared by an earlier step too"),
            std::string::npos);
  EXPECT_NE(error_of(kHead + "[[step]]\nname = \"a\"\nkind = \"run\"\nscenario = \"x\"\n"
                             "set = [\"horizon\"]\n")
                .find("step[0].set: \"horizon\""),
            std::string::npos);
  EXPECT_NE(error_of(kHead + "[[step]]\nname = \"a b\"\nkind = \"run\"\nscenario = \"x\"\n")
                .find("expected letters, digits, '-' and '_' only"),
            std::string::npos);
  EXPECT_NE(error_of("name = \"t\"\ncontrollers = []\n" + kRun).find("non-empty array"),
            std::string::npos);
  EXPECT_NE(error_of(kHead).find("at least one [[step]]"), std::string::npos);
  EXPECT_NE(error_of(kHead + "[[step]]\nname = \"m\"\nkind = \"montecarlo\"\nscenario = \"x\"\n"
                             "samples = 0\n")
                .find("step[0].samples = 0: out of range"),
            std::string::npos);
  EXPECT_NE(error_of(kHead + "[[step]]\nname = \"a\"\nkind = \"run\"\nscenario = \"x\"\n"
                             "series_every = -1\n")
                .find("step[0].series_every = -1: out of range"),
            std::string::npos);
  EXPECT_NE(error_of(kHead + "[[step]]\nname = \"m\"\nkind = \"montecarlo\"\nscenario = \"x\"\n"
                             "series_every = 5\n")
                .find("series_every"),
            std::string::npos);  // a run step's key only
}

TEST(BenchmarkSuite, TheShippedSuiteReadsAndNamesShippedScenarios) {
  const fs::path file = fs::path(HYSERVO_SOURCE_DIR) / "benchmarks" / "hyservo.toml";
  const BenchmarkSuite s = load_benchmark_suite(file);
  EXPECT_EQ(s.controllers.size(), 6u);
  EXPECT_EQ(s.steps.size(), 32u);
  for (const BenchmarkStep& step : s.steps) {
    if (step.scenario.rfind("tuned:", 0) == 0) continue;
    const fs::path scenario = file.parent_path() / step.scenario;
    EXPECT_TRUE(fs::exists(scenario)) << step.name << ": " << scenario;
    EXPECT_NO_THROW((void)load_scenario(scenario)) << step.name;
  }
}

TEST(BenchmarkScorecard, ReadsEachScoreOffItsStepScaledAndNullWhereMissing) {
  const BenchmarkSuite s = parse_benchmark_suite(kHead + kRun, "suite.toml", ".");
  const json results = {
      {"a",
       {{"controllers",
         {{"srise", {{"max_abs_error_m", 2e-4}}}, {"pid", {{"max_abs_error_m", "n/a"}}}}}}}};
  const json card = benchmark_scorecard(s, {"srise", "pid", "mine"}, results);
  EXPECT_DOUBLE_EQ(card["table"]["srise"]["err"].get<double>(), 0.2);
  EXPECT_TRUE(card["table"]["pid"]["err"].is_null());   // not a number
  EXPECT_TRUE(card["table"]["mine"]["err"].is_null());  // no entry
  const std::string md = scorecard_markdown(card);
  EXPECT_NE(md.find("| controller | err [mm] |"), std::string::npos) << md;
  EXPECT_NE(md.find("| srise | [**0.2**](steps/a/) |"), std::string::npos) << md;
  EXPECT_NE(md.find("| mine | [–](steps/a/) |"), std::string::npos) << md;   // not run
  EXPECT_NE(md.find("| pid | [n/a](steps/a/) |"), std::string::npos) << md;  // no number
  EXPECT_EQ(card["not_run"]["mine"], json({"a"}));
  // A run that stopped has no score, and the card says which.
  json stopped = results;
  stopped["a"]["controllers"]["srise"]["completed"] = false;
  const json card2 = benchmark_scorecard(s, {"srise"}, stopped);
  EXPECT_TRUE(card2["table"]["srise"]["err"].is_null());
  EXPECT_EQ(card2["stopped"]["srise"], json({"a"}));
  EXPECT_NE(scorecard_markdown(card2).find("| srise | [stopped](steps/a/) |"), std::string::npos);
}

TEST(BenchmarkRun, AFreqrespStepScoresTheMeasuredMargins) {
  const fs::path dir =
      fs::temp_directory_path() / ("hyservo-bench-fr-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const std::string text =
      "name = \"fr\"\ncontrollers = [\"pid\"]\n[[step]]\nname = \"m\"\nkind = \"freqresp\"\n"
      "scenario = \"scenarios/consistent-case1.toml\"\n"
      "[[step.score]]\nname = \"pm\"\nvalue = \"measured.phase_margin_deg\"\nbetter = \"higher\"\n";
  const BenchmarkSuite s = parse_benchmark_suite(text, "fr.toml", HYSERVO_SOURCE_DIR);
  const BenchmarkOutcome o = run_benchmark(s, {}, dir);
  std::ifstream in(dir / "steps" / "m" / "freqresp.json");
  const json fr = json::parse(in);
  const double pm = fr["controllers"]["pid"]["measured"]["phase_margin_deg"].get<double>();
  EXPECT_GT(pm, 30.0);  // the shipped PID's loop is well damped (docs/analysis.md: 75.8 deg)
  EXPECT_EQ(o.scorecard["table"]["pid"]["pm"].get<double>(), pm);
  fs::remove_all(dir);
}

// A run step with series_every writes the series `hyservo run --every N` writes, byte for byte.
TEST(BenchmarkRun, ARunStepWritesTheSeriesOfARunWithEveryN) {
  const fs::path dir =
      fs::temp_directory_path() / ("hyservo-bench-series-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const fs::path scenario = fs::path(HYSERVO_SOURCE_DIR) / "scenarios" / "consistent-case1.toml";
  const BenchmarkSuite s = parse_benchmark_suite(
      "name = \"s\"\ncontrollers = [\"rise\"]\n[[step]]\nname = \"r\"\nkind = \"run\"\n"
      "scenario = \"" +
          scenario.string() +
          "\"\nset = [\"simulation.horizon_s=0.1\"]\n"
          "series_every = 10\n",
      "suite.toml", "/");
  (void)run_benchmark(s, {}, dir / "bench");
  RunSettings settings;
  settings.controllers = {"rise"};
  settings.record_every = 10;
  fs::create_directories(dir / "run");
  (void)run_scenario(load_scenario(scenario, {parse_override("simulation.horizon_s=0.1")}),
                     settings, dir / "run");
  auto text = [](const fs::path& p) {
    std::ifstream in(p);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  const std::string series = text(dir / "bench" / "steps" / "r" / "rise.csv");
  // The header, then periods 0, 10, ..., 500 of the 0.1 s run.
  EXPECT_EQ(std::count(series.begin(), series.end(), '\n'), 1 + 51);
  EXPECT_EQ(series, text(dir / "run" / "rise.csv"));
  fs::remove_all(dir);
}

TEST(BenchmarkRun, RunsKeepsAndRefusesAnotherSuitesFolder) {
  const fs::path dir = fs::temp_directory_path() / ("hyservo-bench-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const BenchmarkSuite s =
      load_benchmark_suite(fs::path(HYSERVO_TEST_DATA_DIR) / "benchmark-short.toml");
  const BenchmarkOutcome first = run_benchmark(s, {}, dir);
  EXPECT_FALSE(first.interrupted);
  EXPECT_EQ(first.ran, (std::vector<std::string>{"case1", "tune", "robust", "masses"}));
  // The run step's number is summary.json's, scaled.
  std::ifstream summary(dir / "steps" / "case1" / "summary.json");
  const json j = json::parse(summary);
  EXPECT_DOUBLE_EQ(first.scorecard["table"]["srise"]["case1_max_error"].get<double>(),
                   1000.0 * j["controllers"]["srise"]["max_abs_error_m"].get<double>());
  // The study ran the tuned gains.
  EXPECT_TRUE(fs::exists(dir / "steps" / "tune" / "tuned.toml"));
  const BenchmarkOutcome again = run_benchmark(s, {}, dir);
  EXPECT_TRUE(again.ran.empty());
  EXPECT_EQ(again.kept.size(), 4u);
  EXPECT_EQ(again.scorecard, first.scorecard);
  // Another controller set is another benchmark: refused, not mixed in.
  BenchmarkSettings more;
  more.extra_controllers = {"rise"};
  EXPECT_THROW(run_benchmark(s, more, dir), std::invalid_argument);
  BenchmarkSuite other = s;
  other.name = "other";
  EXPECT_THROW(run_benchmark(other, {}, dir), std::invalid_argument);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace hyservo
