// The contract every registered controller and plant model keeps, checked over the registry
// (built-ins and whatever else is registered in this program): a valid spec, a noexcept,
// allocation-free, deterministic step, reset back to the initial state, internals that are
// named and finite, and a closed-loop run on the consistent Case 1 that completes.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <set>

#include "hyservo/hyservo.hpp"
#include "malloc_counter.hpp"
#include "scenario_files.hpp"

using namespace hyservo;

static_assert(noexcept(std::declval<Controller&>().step(Measurement{}, ReferenceSample{})));
static_assert(noexcept(std::declval<Controller&>().reset()));

namespace {

// The plugin example is loaded before the suite is instantiated, so that the contract covers it
// as it covers the built-ins.
const bool example_plugin_loaded = [] {
  Registry::instance().load_plugin(HYSERVO_EXAMPLE_PLUGIN);
  return true;
}();

const Scenario& case1() {
  static const Scenario s = parse_scenario(test::scenario_text("consistent-case1"), "case1",
                                           {{"simulation.horizon_s", "11.0"}});
  return s;
}

// The gains a contract run uses: the shipped Case 1's where it defines the controller, else the
// spec's defaults (a controller outside the shipped scenarios must have a default for each).
std::vector<double> contract_gains(const ControllerSpec& spec) {
  if (const ControllerSetup* c = case1().find_controller(spec.name)) return c->gains;
  std::vector<double> v;
  for (const FieldInfo& f : spec.fields) {
    if (!f.default_value) {
      ADD_FAILURE() << spec.name << "." << f.name
                    << ": no default and not in consistent-case1; the contract suite cannot "
                       "build it";
      return {};
    }
    v.push_back(*f.default_value);
  }
  return v;
}

std::vector<Measurement> inputs() {
  std::vector<Measurement> y;
  for (int k = 0; k < 4000; ++k) {
    Measurement m{1e-4 * std::sin(k * 1e-3), 1e-3 * std::cos(k * 1e-3), 0.01 * std::sin(k * 7e-3)};
    m.pL_Pa = 1e5 * std::sin(k * 3e-3);
    m.u_applied_V = 0.01 * std::cos(k * 2e-3);
    y.push_back(m);
  }
  return y;
}

class ControllerContract : public ::testing::TestWithParam<std::string> {};

}  // namespace

TEST(Contracts, EveryControllerSpecIsComplete) {
  ASSERT_GE(Registry::instance().controllers().size(), 3u);
  for (const ControllerSpec* spec : Registry::instance().controllers()) {
    EXPECT_FALSE(spec->label.empty()) << spec->name;
    EXPECT_FALSE(spec->description.empty()) << spec->name;
    for (const FieldInfo& f : spec->fields) {
      EXPECT_FALSE(f.doc.empty()) << spec->name << "." << f.name;
      if (f.default_value) {
        EXPECT_TRUE(f.range.contains(*f.default_value));
      }
    }
  }
}

TEST_P(ControllerContract, StepIsDeterministicAllocationFreeAndResets) {
  const ControllerSpec& spec = controller_spec(GetParam());
  const std::vector<double> gains = contract_gains(spec);
  ASSERT_EQ(gains.size(), spec.fields.size());
  const ControllerContext ctx = controller_context(case1());
  auto a = spec.make(ctx, gains), b = spec.make(ctx, gains);
  EXPECT_STREQ(a->name(), spec.name.c_str());
  const std::vector<Measurement> y = inputs();
  const ReferenceSample r{0.0, 0.01, 0.0, 0.0};
  a->reset();
  b->reset();
  std::vector<double> first(y.size());
  const bool counting = test::allocation_counting_available();
  {
    const test::AllocationCounter counter;
    for (std::size_t k = 0; k < y.size(); ++k) {
      first[k] = a->step(y[k], r);
      const double other = b->step(y[k], r);
      if (first[k] != other || !std::isfinite(first[k])) {
        ADD_FAILURE() << spec.name << ": step " << k << " gives " << first[k] << " and " << other;
        break;
      }
      for (std::size_t i = 0; i < a->internal_names().size(); ++i) {
        if (!std::isfinite(a->internal(i))) {
          ADD_FAILURE() << spec.name << ": internal " << i << " not finite at step " << k;
        }
      }
    }
    if (counting) {
      EXPECT_EQ(counter.allocations(), 0) << spec.name << ": step allocates";
    }
  }
  // reset() returns to the initial state: the same inputs replay the same outputs.
  a->reset();
  for (std::size_t k = 0; k < y.size(); ++k) {
    if (a->step(y[k], r) != first[k]) {
      ADD_FAILURE() << spec.name << ": after reset, step " << k << " differs";
      break;
    }
  }
}

// Controller::lanes: five controllers of the spec (two pairs and one alone), each with gains of
// its own and inputs of its own, stepped as lanes give, lane by lane, what a twin stepped
// through step() gives, bit for bit: commands and internals. Every controller registered here is
// written as a law over its number type (law.hpp), so each must offer lanes.
TEST_P(ControllerContract, LanesGiveEachControllersOwnStepBitwise) {
  const ControllerSpec& spec = controller_spec(GetParam());
  const std::vector<double> gains = contract_gains(spec);
  ASSERT_EQ(gains.size(), spec.fields.size());
  const ControllerContext ctx = controller_context(case1());
  constexpr std::size_t kLanes = 5;
  std::vector<std::unique_ptr<Controller>> lanes_owned, alone;
  std::vector<Controller*> group;
  for (std::size_t lane = 0; lane < kLanes; ++lane) {
    std::vector<double> g = gains;
    for (std::size_t i = 0; i < g.size(); ++i) {
      const double moved = g[i] * (1.0 + 1e-3 * static_cast<double>(lane));
      if (spec.fields[i].range.contains(moved)) g[i] = moved;
    }
    lanes_owned.push_back(spec.make(ctx, g));
    alone.push_back(spec.make(ctx, g));
    lanes_owned.back()->reset();
    alone.back()->reset();
    group.push_back(lanes_owned.back().get());
  }
  const std::unique_ptr<ControllerLanes> lanes = group.front()->lanes(group);
  ASSERT_NE(lanes, nullptr) << spec.name << " offers no lanes";
  const std::vector<Measurement> y = inputs();
  std::vector<Measurement> measured(kLanes);
  std::vector<double> u(kLanes);
  for (std::size_t k = 0; k < y.size(); ++k) {
    const ReferenceSample r{1e-4 * std::cos(k * 2e-3), 0.01, 0.5 * std::sin(k * 5e-3), 3.0};
    for (std::size_t lane = 0; lane < kLanes; ++lane)
      measured[lane] = y[(k + 37 * lane) % y.size()];
    lanes->step(measured, r, u);
    for (std::size_t lane = 0; lane < kLanes; ++lane) {
      const double own = alone[lane]->step(measured[lane], r);
      ASSERT_EQ(std::bit_cast<std::uint64_t>(u[lane]), std::bit_cast<std::uint64_t>(own))
          << spec.name << " lane " << lane << " step " << k << ": " << u[lane] << " vs " << own;
      for (std::size_t i = 0; i < alone[lane]->internal_names().size(); ++i) {
        ASSERT_EQ(std::bit_cast<std::uint64_t>(group[lane]->internal(i)),
                  std::bit_cast<std::uint64_t>(alone[lane]->internal(i)))
            << spec.name << " lane " << lane << " internal " << i << " step " << k;
      }
    }
  }
}

TEST_P(ControllerContract, InternalsAreNamedAndDoNotCollideWithTheFixedColumns) {
  const ControllerSpec& spec = controller_spec(GetParam());
  const auto c = spec.make(controller_context(case1()), contract_gains(spec));
  std::set<std::string> seen = {"time_s", "x1d_m",   "x1_m", "x2_m_per_s", "x3_m_per_s2",
                                "z1_m",   "u_cmd_V", "u_V",  "f_N",        "pL_Pa"};
  for (const char* n : c->internal_names()) {
    ASSERT_NE(n, nullptr);
    EXPECT_FALSE(std::string(n).empty());
    EXPECT_TRUE(seen.insert(n).second) << spec.name << ": column '" << n << "' twice";
  }
}

TEST_P(ControllerContract, ClosedLoopOnCase1Completes) {
  const ControllerSpec& spec = controller_spec(GetParam());
  const Scenario& s = case1();
  const auto c = spec.make(controller_context(s), contract_gains(spec));
  SimulationConfig cfg = s.simulation;
  cfg.record = false;
  const SimulationResult r =
      simulate(make_plant(s), s.nominal_parameters, *c, s.trajectory, s.disturbance, cfg);
  EXPECT_TRUE(r.completed) << spec.name << ": " << r.failure;
  EXPECT_TRUE(std::isfinite(r.metrics.max_abs_error_m));
  EXPECT_EQ(r.controller, spec.name);
}

INSTANTIATE_TEST_SUITE_P(Registered, ControllerContract,
                         ::testing::ValuesIn(Registry::instance().controller_names()),
                         [](const auto& p) { return p.param; });

TEST(Contracts, EveryPlantModelBuildsAndRuns) {
  ASSERT_GE(Registry::instance().plants().size(), 2u);
  for (const PlantSpec* p : Registry::instance().plants()) {
    std::vector<double> extra = p->example_fields;
    if (extra.empty()) {
      for (const FieldInfo& f : p->fields) {
        ASSERT_TRUE(f.default_value)
            << p->name << "." << f.name << ": required, and no example_fields";
        extra.push_back(*f.default_value);
      }
    }
    ASSERT_EQ(extra.size(), p->fields.size()) << p->name;
    Scenario s = case1();
    s.plant_model = p->name;
    s.plant_fields = extra;
    const PlantModel plant = make_plant(s);
    EXPECT_STREQ(plant_model_name(plant), p->name.c_str());
    const auto c = make_controller(s, "pid");
    SimulationConfig cfg = s.simulation;
    cfg.record = false;
    const SimulationResult r =
        simulate(plant, s.nominal_parameters, *c, s.trajectory, s.disturbance, cfg);
    EXPECT_TRUE(r.completed) << p->name << ": " << r.failure;
    EXPECT_EQ(r.plant_model, p->name);
  }
}

// Every registered plant model through a study's engine (simulate_together): three samples of
// it (their masses apart), each under SRISE and PID, give what simulate() gives each run alone,
// every metric bit for bit, whether the model advances as lanes (affine, three states) or runs
// sample by sample.
TEST(Contracts, EveryPlantModelRunsTogetherAsAlone) {
  for (const PlantSpec* p : Registry::instance().plants()) {
    std::vector<double> extra = p->example_fields;
    if (extra.empty()) {
      for (const FieldInfo& f : p->fields) extra.push_back(f.default_value.value_or(0.0));
    }
    std::vector<Scenario> scenarios(3, case1());
    std::vector<PlantModel> plants;
    std::vector<std::unique_ptr<Controller>> owned;
    std::vector<Controller*> controllers;
    for (std::size_t i = 0; i < scenarios.size(); ++i) {
      Scenario& s = scenarios[i];
      s.plant_model = p->name;
      s.plant_fields = extra;
      s.true_parameters.mass_kg *= 1.0 + 0.05 * static_cast<double>(i);
      s.simulation.record = false;
      plants.push_back(make_plant(s));
      for (const char* name : {"srise", "pid"}) {
        owned.push_back(make_controller(s, name));
        controllers.push_back(owned.back().get());
      }
    }
    std::vector<TogetherSample> samples;
    for (std::size_t i = 0; i < scenarios.size(); ++i) {
      samples.push_back(TogetherSample{
          &plants[i], &scenarios[i].nominal_parameters, &scenarios[i].disturbance,
          scenarios[i].simulation, std::span<Controller* const>(controllers).subspan(2 * i, 2)});
    }
    const std::vector<SimulationResult> together =
        simulate_together(samples, scenarios.front().trajectory);
    ASSERT_EQ(together.size(), controllers.size()) << p->name;
    for (std::size_t i = 0; i < scenarios.size(); ++i) {
      for (std::size_t j = 0; j < 2; ++j) {
        const SimulationResult alone =
            simulate(plants[i], scenarios[i].nominal_parameters, *controllers[2 * i + j],
                     scenarios[i].trajectory, scenarios[i].disturbance, scenarios[i].simulation);
        const SimulationResult& t = together[2 * i + j];
        const std::string what = p->name + " sample " + std::to_string(i) + " " + alone.controller;
        EXPECT_EQ(t.completed, alone.completed) << what;
        EXPECT_EQ(t.failure, alone.failure) << what;
        EXPECT_EQ(t.plant_model, alone.plant_model) << what;
        for (const MetricInfo& m : kMetrics) {
          const std::optional<double> a = metric_value(t.metrics, m);
          const std::optional<double> b = metric_value(alone.metrics, m);
          ASSERT_EQ(a.has_value(), b.has_value()) << what << " " << m.name;
          if (a) {
            EXPECT_EQ(std::bit_cast<std::uint64_t>(*a), std::bit_cast<std::uint64_t>(*b))
                << what << " " << m.name << ": " << *a << " vs " << *b;
          }
        }
      }
    }
  }
}

TEST(Contracts, UnknownNamesGetSuggestions) {
  try {
    (void)controller_spec("srice");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("did you mean 'srise'"), std::string::npos) << e.what();
  }
  try {
    (void)make_controller(case1(), "rize");
    FAIL();
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("did you mean 'rise'"), std::string::npos) << e.what();
  }
  const std::string text = test::scenario_text("consistent-case1") + "\n[controllers.srice]\n";
  try {
    (void)parse_scenario(text, "f");
    FAIL();
  } catch (const ScenarioError& e) {
    EXPECT_NE(
        std::string(e.what()).find("controllers.srice: unknown controller; did you mean 'srise'?"),
        std::string::npos)
        << e.what();
  }
}

TEST(Contracts, ThePluginExampleRegistersItsController) {
  ASSERT_TRUE(example_plugin_loaded);
  const ControllerSpec* spec = Registry::instance().controller("example_pd");
  ASSERT_NE(spec, nullptr);
  EXPECT_EQ(spec->fields.size(), 2u);
  EXPECT_EQ(spec->fields[0].name, "kp");
  EXPECT_EQ(spec->fields[0].unit, "V/m");
  // Loading it again is a no-op, not a second registration.
  EXPECT_NO_THROW(Registry::instance().load_plugin(HYSERVO_EXAMPLE_PLUGIN));
  // The registry knows where it came from (export-fmu refuses a plugin's controller by it).
  const std::optional<std::string> plugin = Registry::instance().plugin_of("example_pd");
  ASSERT_TRUE(plugin.has_value());
  EXPECT_EQ(std::filesystem::path(*plugin).filename(), "libexample_pd_plugin.so");
  EXPECT_FALSE(Registry::instance().plugin_of("srise").has_value());
  const Scenario s =
      load_scenario(std::string(HYSERVO_SOURCE_DIR) + "/examples/custom-controller/example.toml");
  EXPECT_EQ(s.controllers, (std::vector<std::string>{"srise", "example_pd"}));
}

TEST(Contracts, ASpecsOwnRuleAcrossFieldsNamesTheKey) {
  std::string text = test::scenario_text("consistent-case1");
  const std::string line = "tracking_time_s = 0.05131";
  text.erase(text.find(line), line.size());
  try {
    (void)parse_scenario(text, "t.toml");
    FAIL();
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("[controllers.pid]: key 'tracking_time_s' is missing: "
                                         "expected > 0 s when ki > 0"),
              std::string::npos)
        << e.what();
  }
}
