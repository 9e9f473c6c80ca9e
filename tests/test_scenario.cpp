#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <unistd.h>

#include "hyservo/control/bound.hpp"
#include "hyservo/hyservo.hpp"
#include "hyservo/scenario/scenario.hpp"
#include "scenario_files.hpp"

using namespace hyservo;

namespace {

std::string read(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

const std::string kDir = std::string(HYSERVO_SOURCE_DIR) + "/scenarios/";

// The message of the ScenarioError that parsing `text` throws.
std::string error_of(const std::string& text) {
  try {
    parse_scenario(text, "bad.toml");
  } catch (const ScenarioError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no error for:\n" << text;
  return {};
}

// The consistent Case 1 with one line replaced (or appended when `from` is empty).
std::string variant(const std::string& from, const std::string& to) {
  std::string s = read(kDir + "consistent-case1.toml");
  if (from.empty()) return s + to;
  const auto pos = s.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  return s.replace(pos, from.size(), to);
}

}  // namespace

TEST(Scenario, ShippedScenariosParse) {
  for (const std::string name :
       {"paper-case1", "paper-case2", "consistent-case1", "consistent-case2"}) {
    const Scenario s = load_scenario(kDir + name + ".toml");
    EXPECT_EQ(s.name, name);
    EXPECT_TRUE(s.find_controller("srise") && s.find_controller("rise")) << name;
    const std::vector<std::string> expected =
        name.rfind("consistent", 0) == 0
            ? std::vector<std::string>{"srise", "rise", "rise_aw", "pid", "arc", "adrc"}
            : std::vector<std::string>{"srise", "rise"};
    EXPECT_EQ(s.controllers, expected) << name;
    EXPECT_DOUBLE_EQ(s.simulation.period_s, 2e-4);
    EXPECT_DOUBLE_EQ(s.simulation.horizon_s, 20.0);
  }
}

TEST(Scenario, PaperCasesAsPrinted) {
  const Scenario c1 = load_scenario(kDir + "paper-case1.toml");
  EXPECT_DOUBLE_EQ(c1.true_parameters.flow_gain_m3_per_s_V, 1.18e-8);
  EXPECT_DOUBLE_EQ(c1.simulation.u_sat_V, 0.8);
  EXPECT_DOUBLE_EQ(srise_gains(c1)->gamma1, 0.7);
  EXPECT_DOUBLE_EQ(srise_gains(c1)->kr1, 20.0);
  EXPECT_DOUBLE_EQ(gains_of<RiseGains>(c1, "rise", kRiseGainFields)->beta, 0.05);
  EXPECT_EQ(c1.volt_gain_scale, 1.0);
  const Scenario c2 = load_scenario(kDir + "paper-case2.toml");
  EXPECT_DOUBLE_EQ(c2.simulation.u_sat_V, 0.6);
  EXPECT_DOUBLE_EQ(srise_gains(c2)->gamma1, 0.6);
  EXPECT_TRUE(std::holds_alternative<PointToPointTrajectory>(c2.trajectory));
  // (13) for the printed Case 1: ū ≈ 4.9·10³ V (docs/consistent-benchmark.md).
  const FeedforwardBound b = feedforward_bound(nominal_theta(c1), c1.trajectory, 20.0, 2e-4, 0.7);
  EXPECT_NEAR(b.u_bar_V, 4.92e3, 0.02e3);
  EXPECT_GT(b.u_bar_V, c1.simulation.u_sat_V);
}

// k_g of the consistent reading is computed, not pasted: ≈ 1.18e-8 · 4.9e4 ≈ 5.8e-4, and with
// it (13) holds with equality for Case 1.
TEST(Scenario, ConsistentFlowGainIsSizedByBound13) {
  const Scenario s = load_scenario(kDir + "consistent-case1.toml");
  ASSERT_TRUE(s.flow_gain_sizing);
  EXPECT_NEAR(s.true_parameters.flow_gain_m3_per_s_V, 5.8e-4, 0.1e-4);
  EXPECT_EQ(s.nominal_parameters.flow_gain_m3_per_s_V, s.true_parameters.flow_gain_m3_per_s_V);
  const FeedforwardBound b =
      feedforward_bound(nominal_theta(s), s.trajectory, 20.0, 2e-4, srise_gains(s)->gamma1);
  EXPECT_NEAR(b.u_bar_V, 0.8, 1e-12);
  // Volt gains follow: kr1 and β times k_g,table / k_g,sized; rate gains untouched.
  const double scale = 1.18e-8 / s.true_parameters.flow_gain_m3_per_s_V;
  EXPECT_DOUBLE_EQ(s.volt_gain_scale, scale);
  EXPECT_DOUBLE_EQ(srise_gains(s)->kr1, 20.0 * scale);
  EXPECT_DOUBLE_EQ(srise_gains(s)->beta, 0.05 * scale);
  EXPECT_DOUBLE_EQ(gains_of<RiseGains>(s, "rise", kRiseGainFields)->kr1, 20.0 * scale);
  EXPECT_DOUBLE_EQ(srise_gains(s)->k1, 50.0);
  EXPECT_DOUBLE_EQ(srise_gains(s)->kr2, 10.0);
  EXPECT_DOUBLE_EQ(srise_gains(s)->gamma1, 0.7);
  // Case 2 runs the same plant.
  const Scenario s2 = load_scenario(kDir + "consistent-case2.toml");
  EXPECT_EQ(s2.true_parameters.flow_gain_m3_per_s_V, s.true_parameters.flow_gain_m3_per_s_V);
}

TEST(Scenario, BuiltInDefaultIsConsistentCase1) {
  EXPECT_EQ(std::string(default_scenario_text()), read(kDir + "consistent-case1.toml"));
  EXPECT_EQ(default_scenario().name, "consistent-case1");
}

TEST(Scenario, UnknownKeyNamesFileLineKeyAndSuggestion) {
  const std::string msg = error_of(variant("mass_kg = 30.0", "mass_kgs = 30.0"));
  EXPECT_NE(msg.find("bad.toml:14:1"), std::string::npos) << msg;
  EXPECT_NE(msg.find("plant.mass_kgs"), std::string::npos) << msg;
  EXPECT_NE(msg.find("unknown key"), std::string::npos) << msg;
  EXPECT_NE(msg.find("did you mean 'mass_kg'"), std::string::npos) << msg;
}

TEST(Scenario, OutOfRangeValueNamesKeyValueAndRange) {
  const std::string msg = error_of(variant("bulk_modulus_Pa = 700e6", "bulk_modulus_Pa = -5"));
  EXPECT_NE(msg.find("plant.bulk_modulus_Pa = -5"), std::string::npos) << msg;
  EXPECT_NE(msg.find("> 0 Pa"), std::string::npos) << msg;
  EXPECT_EQ(msg.rfind("bad.toml:18:19: ", 0), 0u) << msg;  // file:line:column of the value
}

TEST(Scenario, WrongTypeMissingKeyAndBadChoice) {
  std::string msg = error_of(variant("k1 = 50.0", "k1 = \"fifty\""));
  EXPECT_NE(msg.find("controllers.srise.k1 = \"fifty\" (a string): expected a number"),
            std::string::npos)
      << msg;
  msg = error_of(variant("area_m2 = 9e-4", ""));
  EXPECT_NE(msg.find("required key 'area_m2' is missing"), std::string::npos) << msg;
  EXPECT_NE(msg.find("[plant]"), std::string::npos) << msg;
  msg = error_of(variant("model = \"linear\"", "model = \"orifise\""));
  EXPECT_NE(msg.find("unknown plant model; did you mean 'orifice'?"), std::string::npos) << msg;
  msg = error_of(variant("model = \"linear\"", "model = \"cubic\""));
  EXPECT_NE(
      msg.find("plant.model = \"cubic\": unknown plant model (registered: \"linear\", \"orifice\""),
      std::string::npos)
      << msg;
  msg = error_of(variant("acceleration = \"true\"", "acceleration = true"));
  EXPECT_NE(msg.find("simulation.acceleration"), std::string::npos) << msg;
}

TEST(Scenario, PhysicalAndControlSanity) {
  std::string msg = error_of(variant("\ngamma1 = 0.7", "\ngamma1 = 0.9"));
  EXPECT_NE(msg.find("controllers.srise.gamma1 = 0.9: expected <= simulation.u_sat_V = 0.8"),
            std::string::npos)
      << msg;
  // A rule across fields (the spec's check) names its field: PID's T_t is required with ki > 0.
  msg = error_of(variant("tracking_time_s = 0.05131", "tracking_time_s = 0.0"));
  EXPECT_NE(msg.find("controllers.pid.tracking_time_s = 0: expected > 0 s when ki > 0"),
            std::string::npos)
      << msg;
  msg = error_of(variant("\nperiod_s = 2e-4", "\nperiod_s = 0.0"));
  EXPECT_NE(msg.find("simulation.period_s = 0"), std::string::npos) << msg;
  msg = error_of(variant("kr2 = 10.0", "kr2 = 0"));
  EXPECT_NE(msg.find("controllers.srise.kr2 = 0: out of range, expected > 0"), std::string::npos)
      << msg;
  msg = error_of(variant("", "\n[controllers.lqr]\nq = 1.0\n"));
  EXPECT_NE(msg.find("controllers.lqr"), std::string::npos) << msg;
  msg = error_of(variant("gamma1_V = 0.7", "gamma1_V = 0.8"));
  EXPECT_NE(msg.find("gamma1_V"), std::string::npos) << msg;
  msg = error_of(variant("", "\n[nominal]\nreturn_pressure_Pa = 30e6\n"));
  EXPECT_NE(msg.find("nominal.return_pressure_Pa = 30000000: expected < supply_pressure_Pa"),
            std::string::npos)
      << msg;
}

TEST(Scenario, SyntaxErrorHasLine) {
  const std::string msg = error_of("name = \"x\"\n[plant\nmass_kg = 3\n");
  EXPECT_NE(msg.find("bad.toml:2:"), std::string::npos) << msg;
  EXPECT_NE(msg.find("TOML syntax error"), std::string::npos) << msg;
}

TEST(Scenario, NominalOverridesOnlyWhatItNames) {
  const Scenario s = parse_scenario(variant("", "\n[nominal]\nmass_kg = 36.0\n"), "nominal.toml");
  EXPECT_EQ(s.nominal_parameters.mass_kg, 36.0);
  EXPECT_EQ(s.true_parameters.mass_kg, 30.0);
  EXPECT_EQ(s.nominal_parameters.flow_gain_m3_per_s_V, s.true_parameters.flow_gain_m3_per_s_V);
}

TEST(Scenario, MissingFileAndUndefinedController) {
  EXPECT_THROW(load_scenario("/nonexistent/x.toml"), ScenarioError);
  std::string text = read(kDir + "consistent-case1.toml");
  text.resize(text.find("[controllers.rise]"));
  const Scenario s = parse_scenario(text, "srise-only.toml");
  EXPECT_EQ(s.controllers, std::vector<std::string>{"srise"});  // [controllers.pid] is after rise
  try {
    make_controller(s, "rise");
    FAIL();
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("it defines: srise"), std::string::npos) << e.what();
  }
}

// Every input the fuzzer (tests/fuzz/) ever stopped on, and the tricky ones found by hand: each
// is either a scenario or a ScenarioError with a message naming the file, quickly.
TEST(Scenario, FuzzRegressions) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(HYSERVO_SOURCE_DIR) / "tests" / "fuzz" / "regressions";
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    ++files;
    const std::string name = e.path().filename().string();
    try {
      const Scenario s = load_scenario(e.path());
      for (const auto& c : s.controllers) (void)make_controller(s, c);
    } catch (const ScenarioError& err) {
      EXPECT_NE(std::string(err.what()).find(name), std::string::npos) << err.what();
    }
  }
  EXPECT_GE(files, 5);
}

// The name becomes results/<name>: a path in it (a shared file's "../../x" or "/tmp/x") is
// refused like any bad value; plain names pass.
TEST(Scenario, NameMustBeAPlainFileNameComponent) {
  for (const char* bad :
       {"../../../tmp/x", "/tmp/x", ".hidden", "a b", "", "x/y", "..", "tab\there"}) {
    const std::string msg =
        error_of(variant("name = \"consistent-case1\"", std::string("name = \"") + bad + "\""));
    EXPECT_NE(msg.find("plain file-name component"), std::string::npos) << bad << ": " << msg;
    EXPECT_EQ(msg.rfind("bad.toml:", 0), 0u) << msg;  // file:line:column
  }
  for (const char* good : {"case-1", "my_case.v2", "A1"}) {
    EXPECT_EQ(parse_scenario(
                  variant("name = \"consistent-case1\"", std::string("name = \"") + good + "\""),
                  "good.toml")
                  .name,
              good);
  }
}

// A folder, or a file without end (/dev/zero), is refused with a message, not read.
TEST(Scenario, FolderAndEndlessFileAreRefused) {
  try {
    (void)load_scenario(kDir);
    ADD_FAILURE() << "a folder was accepted";
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("is a folder"), std::string::npos) << e.what();
  }
  try {
    (void)load_scenario("/dev/zero");
    ADD_FAILURE() << "/dev/zero was accepted";
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("larger than 16 MiB"), std::string::npos) << e.what();
  }
}

// read_input_file (the reader behind every scenario file, sharing its capped reading with the
// merge's partials): a file up to the limit is read whole, one byte over it is refused by size,
// a folder and a missing file by name, and nothing is left in `text` after a refusal.
TEST(Scenario, InputFileIsReadUpToItsLimitAndRefusedPastIt) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("hyservo-input-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::filesystem::path file = dir / "s.toml";
  const std::string body = read(kDir + "consistent-case1.toml");
  std::ofstream(file, std::ios::binary) << body;
  std::string text, why;
  ASSERT_TRUE(read_input_file(file, text, why, body.size())) << why;
  EXPECT_EQ(text, body);
  EXPECT_FALSE(read_input_file(file, text, why, body.size() - 1));
  EXPECT_EQ(why,
            "larger than " + std::to_string(body.size() - 1) + " bytes; not a file hyservo reads");
  EXPECT_TRUE(text.empty());
  EXPECT_FALSE(read_input_file(dir, text, why));
  EXPECT_EQ(why, "is a folder, not a scenario file");
  EXPECT_FALSE(read_input_file(dir / "none.toml", text, why));
  EXPECT_EQ(why, "cannot open scenario file");
  std::filesystem::remove_all(dir);
}

// toml++ 3.3 has undefined behaviour on some characters beyond ASCII outside strings and
// comments (found by fuzz_run); TOML allows them only there, so they are refused first.
TEST(Scenario, NonAsciiOutsideStringsIsRefusedInsideIsKept) {
  std::string t = hyservo::test::scenario_text("consistent-case1");
  const std::string mass = "mass_kg = 30.0";
  std::string bad = t;
  bad.replace(bad.find(mass), mass.size(), mass + "\xCB\x99");  // U+02D9 after the number
  try {
    (void)parse_scenario(bad, "bad.toml");
    FAIL() << "accepted";
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.toml:14:15: TOML syntax error: a character beyond "
                                         "ASCII (byte 0xCB) outside a string or comment"),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW((void)parse_scenario(t, "s.toml", {{"plant.mass_kg", "30\xCB\x99"}}), ScenarioError);
  // In a comment and in a string (with an escaped quote before it): allowed.
  std::string good = t;
  good.replace(good.find(mass), mass.size(), mass + "  # \xC2\xB1 20 %");
  good.insert(good.find("description = \"") + 15, "\xCE\xB6 = 0.7, \\\" ");
  const Scenario s = parse_scenario(good, "good.toml");
  EXPECT_NE(s.description.find("\xCE\xB6 = 0.7"), std::string::npos);
}

// A boolean and a choice are fields like the numbers: declared in a table (kControllerOptionFields,
// kSimulationFields' acceleration), read and refused by it, listed by key with their values.
TEST(Scenario, BooleanAndChoiceKeysAreFields) {
  const std::optional<FieldInfo> acc = scenario_key_field("simulation.acceleration");
  ASSERT_TRUE(acc);
  EXPECT_EQ(acc->kind, FieldKind::choice);
  ASSERT_EQ(acc->choices.size(), 2u);
  EXPECT_EQ(acc->choices[1], "from_pressure");
  EXPECT_EQ(field_text(*acc, *acc->default_value), "\"true\"");
  EXPECT_EQ(describe_range(*acc), "\"true\" or \"from_pressure\"");
  const std::optional<FieldInfo> follow =
      scenario_key_field("controllers.volt_gains_follow_flow_gain");
  ASSERT_TRUE(follow);
  EXPECT_EQ(follow->kind, FieldKind::boolean);
  EXPECT_EQ(field_text(*follow, *follow->default_value), "false");
  EXPECT_EQ(field_json(*follow)["default"], false);
  EXPECT_EQ(field_json(*acc)["choices"][1], "from_pressure");

  std::string msg =
      error_of(variant("volt_gains_follow_flow_gain = true", "volt_gains_follow_flow_gain = 1"));
  EXPECT_NE(msg.find("controllers.volt_gains_follow_flow_gain = 1 (an integer): expected true or "
                     "false"),
            std::string::npos)
      << msg;
  msg = error_of(variant("acceleration = \"true\"", "acceleration = \"measured\""));
  EXPECT_NE(msg.find("simulation.acceleration = \"measured\": expected one of \"true\", "
                     "\"from_pressure\""),
            std::string::npos)
      << msg;
  const Scenario s = parse_scenario(
      variant("acceleration = \"true\"", "acceleration = \"from_pressure\""), "ok.toml");
  EXPECT_EQ(s.simulation.acceleration, AccelerationMeasurement::from_pressure);
  EXPECT_EQ(fields_json(s.simulation, kSimulationFields)["acceleration"], "from_pressure");
}
