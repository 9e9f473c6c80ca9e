// Plugins and factories that are not what they claim: refused with a reason, and nothing of them
// left registered. (The plugin example that works is in the contract suite.)
#include <gtest/gtest.h>

#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>

#include "hyservo/hyservo.hpp"
#include "scenario_files.hpp"

using namespace hyservo;

TEST(Contracts, PluginThatIsNotOneIsRefusedWithAReason) {
  try {
    Registry::instance().load_plugin("/nonexistent/plugin.so");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("no such file"), std::string::npos) << e.what();
  }
  // A folder, and a file that is not a regular one, are named as such.
  for (const auto& [path, says] : {std::pair<const char*, const char*>{"/tmp", "is a folder"},
                                   {"/dev/null", "is not a regular file"}}) {
    try {
      Registry::instance().load_plugin(path);
      FAIL() << path;
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(says), std::string::npos) << e.what();
    }
  }
  // A shared library without the HYSERVO_PLUGIN entry point (libm is one everywhere).
  for (const char* lib :
       {"/lib/x86_64-linux-gnu/libm.so.6", "/usr/lib/x86_64-linux-gnu/libm.so.6"}) {
    if (!std::filesystem::exists(lib)) continue;
    try {
      Registry::instance().load_plugin(lib);
      FAIL();
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("not a hyservo plugin"), std::string::npos) << e.what();
    }
    break;
  }
}

TEST(Contracts, APluginOfAnotherVersionIsRefusedBeforeItRuns) {
  try {
    Registry::instance().load_plugin(HYSERVO_MISMATCHED_PLUGIN);
    FAIL() << "loaded";
  } catch (const std::runtime_error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("built against 'hyservo 0.0.1"), std::string::npos) << msg;
    EXPECT_NE(msg.find(abi_tag()), std::string::npos) << msg;
    EXPECT_NE(msg.find("rebuild the plugin"), std::string::npos) << msg;
  }
}

// A registration that throws anything, a std::exception or not, is reported with the plugin's
// path and leaves nothing of the plugin registered.
TEST(Contracts, APluginWhoseRegistrationFailsLeavesNothingRegistered) {
  try {
    Registry::instance().load_plugin(HYSERVO_FAILING_PLUGIN);
    FAIL() << "loaded";
  } catch (const std::runtime_error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("registration failed"), std::string::npos) << msg;
    EXPECT_NE(msg.find("not a std::exception"), std::string::npos) << msg;
  }
  EXPECT_EQ(Registry::instance().controller("half_registered"), nullptr);
}

// A factory that returns no controller is a bug of whoever registered it: make_controller says
// so instead of handing the engine a null pointer.
TEST(Contracts, AFactoryThatReturnsNothingIsAnError) {
  ControllerSpec spec;
  spec.name = "null_factory";
  spec.label = "null";
  spec.description = "returns nullptr";
  spec.make = [](const ControllerContext&, GainValues) -> std::unique_ptr<Controller> {
    return nullptr;
  };
  Registry::instance().add_controller(spec);
  const Scenario s = parse_scenario(
      test::scenario_text("consistent-case1") + "\n[controllers.null_factory]\n", "null.toml");
  try {
    (void)make_controller(s, "null_factory");
    ADD_FAILURE() << "made";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("factory returned no controller"), std::string::npos)
        << e.what();
  }
  Registry::instance().remove_controller("null_factory");
}
