// hyservo merge's checks on what it merges: the study's identity, runs, metrics and header.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "hyservo/scenario/scenario.hpp"
#include "hyservo/studies/montecarlo.hpp"
#include "scenario_files.hpp"

using namespace hyservo;

namespace {

Scenario robust(double horizon_s) {
  return parse_scenario(test::scenario_text("robust-case1"), "robust-case1.toml",
                        {{"simulation.horizon_s", std::to_string(horizon_s)}});
}

// A partial read both ways, the whole document (rows_from_partial) and while it is parsed
// (read_partial, what `hyservo merge` does): the same rows, or the same message.
MonteCarloRows read_both_ways(const nlohmann::json& j, const std::string& source) {
  std::string whole_error = "(no error)", parsed_error = "(no error)";
  MonteCarloRows whole, parsed;
  try {
    whole = rows_from_partial(j, source);
  } catch (const std::invalid_argument& e) {
    whole_error = e.what();
  }
  try {
    parsed = read_partial(j.dump(), source);
  } catch (const std::invalid_argument& e) {
    parsed_error = e.what();
  }
  std::string streamed_error = "(no error)";
  MonteCarloRows streamed;
  try {
    std::istringstream in(j.dump());
    streamed = read_partial(in, source);
  } catch (const std::invalid_argument& e) {
    streamed_error = e.what();
  }
  EXPECT_EQ(parsed_error, whole_error) << j.dump().substr(0, 200);
  EXPECT_EQ(streamed_error, whole_error) << j.dump().substr(0, 200);
  if (whole_error != "(no error)") throw std::invalid_argument(whole_error);
  EXPECT_EQ(partial_json(parsed).dump(), partial_json(whole).dump());
  EXPECT_EQ(partial_json(streamed).dump(), partial_json(whole).dump());
  return whole;
}

std::string read_error(const nlohmann::json& j, const std::string& source = "x.json") {
  try {
    (void)read_both_ways(j, source);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace

// A shard's file is written draw by draw and run by run (write_partial_json): the text is the
// whole document's dump, byte for byte; read back while parsed it gives the same rows, and a
// broken file the same message as the whole document gives.
TEST(MonteCarloMerge, APartialIsWrittenAndReadPieceByPieceAsTheWholeDocument) {
  const Scenario s = robust(1.0);
  MonteCarloSettings m;
  m.seed = 5;
  m.samples = 5;
  m.controllers = {"srise", "rise", "pid"};
  m.shard = Shard{2, 2};
  const MonteCarloRows rows = run_montecarlo(s, m);
  std::ostringstream text;
  write_partial_json(text, rows);
  const nlohmann::json whole = partial_json(rows);
  EXPECT_EQ(text.str(), whole.dump());
  ASSERT_EQ(read_both_ways(whole, "p.json").runs.size(), 9u);
  EXPECT_EQ(partial_json(read_partial(text.str(), "p.json")).dump(), whole.dump());
  // Broken in the elements (met while parsing, before the header) and in the header.
  nlohmann::json no_mass = whole;
  no_mass["draws"][1]["truth"].erase("mass_kg");
  EXPECT_NE(read_error(no_mass).find("x.json: malformed partial result"), std::string::npos)
      << read_error(no_mass);
  nlohmann::json both = no_mass;
  both["format"] = "something else";
  EXPECT_NE(read_error(both).find("not a partial result"), std::string::npos) << read_error(both);
  nlohmann::json bad_run = whole;
  bad_run["runs"][4]["metrics"]["max_abs_error_m"] = -2.0;
  EXPECT_NE(read_error(bad_run).find("the run of rise on sample 3"), std::string::npos)
      << read_error(bad_run);
  auto edited = [](nlohmann::json j, const std::function<void(nlohmann::json&)>& edit) {
    edit(j);
    return j;
  };
  std::vector<nlohmann::json> odd_files{nlohmann::json::array({whole}), nlohmann::json(3),
                                        nlohmann::json{{"draws", 1}}};
  odd_files.push_back(edited(whole, [](nlohmann::json& j) {
    j["draws"] = nlohmann::json::array({1, 2});
  }));
  odd_files.push_back(edited(whole, [](nlohmann::json& j) { j.erase("runs"); }));
  // A number before a broken run: the number's error, as in the document.
  odd_files.push_back(
      edited(bad_run, [](nlohmann::json& j) { j["runs"].insert(j["runs"].begin(), 7); }));
  // draws not a list, runs broken: the draws' error first, as in the document.
  odd_files.push_back(edited(bad_run, [](nlohmann::json& j) { j["draws"] = 2.5; }));
  for (const nlohmann::json& odd : odd_files) {
    EXPECT_NE(read_error(odd), "(no error)") << odd.dump().substr(0, 100);
  }
  EXPECT_THROW(read_partial(text.str().substr(0, 100), "cut.json"), nlohmann::json::parse_error);
  // From a file, streamed (what `hyservo merge` reads): the same rows; a folder, a missing file
  // and a file going on past the limit named with what is wrong; a device of zeros not JSON at
  // its first byte (read no further).
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "hyservo-read-partial";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::filesystem::path file = dir / "partial-2-of-2.json";
  std::ofstream(file) << text.str();
  EXPECT_EQ(partial_json(read_partial_file(file)).dump(), whole.dump());
  auto file_error = [](const std::filesystem::path& f, std::uintmax_t limit) {
    try {
      (void)read_partial_file(f, limit);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  EXPECT_EQ(file_error(dir, 1 << 20), dir.string() + ": is a folder, not a partial result");
  EXPECT_EQ(file_error(dir / "none.json", 1 << 20),
            (dir / "none.json").string() + ": cannot open the file");
  EXPECT_EQ(file_error(file, 1 << 20), "(no error)");            // 1 MiB: more than the file
  EXPECT_EQ(file_error(file, text.str().size()), "(no error)");  // exactly the file
  EXPECT_EQ(file_error(file, text.str().size() - 1), file.string() + ": larger than " +
                                                         std::to_string(text.str().size() - 1) +
                                                         " bytes; not a file hyservo reads");
  if (std::filesystem::exists("/dev/zero")) {
    EXPECT_THROW((void)read_partial_file("/dev/zero"), nlohmann::json::parse_error);
  }
  std::filesystem::remove_all(dir);
  // A key given twice (found by fuzz_partial): the last one counts, as in the document.
  const std::string twice = R"({"runs":[{"broken":1}],)" + text.str().substr(1);
  EXPECT_EQ(partial_json(read_partial(twice, "twice.json")).dump(), whole.dump());
  // Integers that are not (found by fuzz_partial: 1.2e34 as an index was converted to an
  // unsigned integer, undefined behaviour): refused, naming the field.
  auto refused = [&](const std::function<void(nlohmann::json&)>& edit,
                     const std::string& expected) {
    const std::string error = read_error(edited(whole, edit));
    EXPECT_NE(error.find(expected), std::string::npos) << error;
  };
  refused([](nlohmann::json& j) { j["draws"][0]["index"] = 1.2e34; },
          "a draw's index = 1.2e+34: expected an integer in [0, 18446744073709551615]");
  refused([](nlohmann::json& j) { j["draws"][1]["noise_seed"] = -3; }, "a draw's noise_seed = -3");
  refused([](nlohmann::json& j) { j["runs"][2]["sample"] = 2.5; }, "a run's sample = 2.5");
  refused([](nlohmann::json& j) { j["runs"][2]["metrics"]["periods"] = 1e30; },
          "the run of pid on sample 2: metrics.periods = 1e+30: expected an integer");
  refused([](nlohmann::json& j) { j["study"]["digest"] = "abc"; }, "study.digest = \"abc\"");
  // A seed of 2^63 or more is a seed (the header's seed was read as a signed integer and such a
  // study's shards were refused).
  nlohmann::json big_seed = whole;
  big_seed["study"]["seed"] = std::uint64_t{9223372036854775809u};
  EXPECT_EQ(read_error(big_seed), "(no error)");
  // JSON with a number a double cannot hold (found by fuzz_partial): refused, naming the file
  // (`hyservo merge` exited 1 with nlohmann's message alone before).
  std::string huge = text.str();
  const std::size_t value = huge.find("\"max_abs_u_cmd_V\":") + 18;
  huge.replace(value, huge.find_first_of(",}", value) - value, "1e400");
  try {
    (void)read_partial(huge, "huge.json");
    ADD_FAILURE() << "1e400 was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()).rfind("huge.json: malformed partial result: ", 0), 0u)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("number overflow"), std::string::npos) << e.what();
  }
}

// merge checks what it merges: the identity by digest (not the path's spelling), each run once
// and on a sample its partial draws, metrics a run can give, the header's fields and types.
TEST(MonteCarloMerge, VerifiesIdentityRunsMetricsAndHeader) {
  const Scenario s = robust(1.0);
  MonteCarloSettings m;
  m.seed = 3;
  m.samples = 4;
  m.controllers = {"srise", "pid"};
  std::vector<nlohmann::json> files;
  for (long i = 1; i <= 2; ++i) {
    m.shard = Shard{i, 2};
    files.push_back(partial_json(run_montecarlo(s, m)));
  }
  auto parts_of = [](const std::vector<nlohmann::json>& f) {
    std::vector<MonteCarloRows> p;
    for (const auto& j : f) p.push_back(read_both_ways(j, "p.json"));
    return p;
  };
  auto error_of = [&](const std::vector<nlohmann::json>& f) {
    try {
      (void)merge_partials(parts_of(f), {"a.json", "b.json"});
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  // The same study with the scenario's path spelled differently ("./robust-case1.toml").
  std::vector<nlohmann::json> spelled = files;
  spelled[1]["study"]["source"] = "./" + spelled[1]["study"]["source"].get<std::string>();
  EXPECT_EQ(error_of(spelled), "(no error)");
  // A run given twice, and a run on a sample the partial does not draw.
  std::vector<nlohmann::json> twice = files;
  twice[1]["runs"].push_back(twice[1]["runs"][0]);
  EXPECT_NE(error_of(twice).find("twice"), std::string::npos) << error_of(twice);
  std::vector<nlohmann::json> foreign = files;
  foreign[1]["runs"].push_back(files[0]["runs"][0]);
  EXPECT_NE(error_of(foreign).find("which it does not draw"), std::string::npos);
  // A run left out is named by its controller and sample; a run of a controller the study does
  // not list is left out of the merge, and refused when given twice.
  std::vector<nlohmann::json> lacking = files;
  lacking[1]["runs"].erase(lacking[1]["runs"].size() - 1);  // pid on sample 3
  EXPECT_EQ(error_of(lacking), "merge: no run of controller pid on sample 3");
  std::vector<nlohmann::json> unlisted = files;
  unlisted[0]["runs"].push_back(files[0]["runs"][0]);
  unlisted[0]["runs"].back()["controller"] = "rise";
  EXPECT_EQ(error_of(unlisted), "(no error)");
  EXPECT_EQ(merge_partials(parts_of(unlisted), {"a.json", "b.json"}).runs.size(), 8u);
  unlisted[0]["runs"].push_back(unlisted[0]["runs"].back());
  EXPECT_EQ(error_of(unlisted), "merge: a.json has the run of rise on sample 0 twice");
  // Moved out of the parts or copied: the same rows; the moved-from parts are left empty, and
  // untouched when the merge throws.
  std::vector<MonteCarloRows> parts = parts_of(files);
  const MonteCarloRows copied = merge_partials(parts, {"a.json", "b.json"});
  const MonteCarloRows moved = merge_partials(parts_of(files), {"a.json", "b.json"});
  EXPECT_EQ(partial_json(moved).dump(), partial_json(copied).dump());
  ASSERT_EQ(copied.runs.size(), 8u);
  std::vector<MonteCarloRows> consumed = parts;
  (void)merge_partials(std::move(consumed), {"a.json", "b.json"});
  EXPECT_TRUE(consumed.empty());  // NOLINT(bugprone-use-after-move): its documented state
  std::vector<MonteCarloRows> refused = {parts[0], parts[0]};
  EXPECT_THROW((void)merge_partials(std::move(refused), {"a.json", "b.json"}),
               std::invalid_argument);
  ASSERT_EQ(refused.size(), 2u);  // NOLINT(bugprone-use-after-move): untouched when it throws
  EXPECT_EQ(partial_json(refused[1]).dump(), partial_json(parts[0]).dump());
  // A header claiming 10^15 samples: the missing ones named, no table of 10^15 allocated
  // (std::bad_alloc, exit 1, before).
  std::vector<nlohmann::json> claimed = files;
  for (auto& f : claimed) f["study"]["samples"] = 1000000000000000;
  EXPECT_EQ(error_of(claimed),
            "merge: 999999999999996 of 1000000000000000 samples are in no partial (first: 4, 5, "
            "6, 7, 8); a shard is missing");
  // Edited metrics: a negative error, rms above max, a share above 1.
  for (const auto& [key, value] : std::vector<std::pair<std::string, double>>{
           {"max_abs_error_m", -1.0}, {"rms_error_m", 1.0}, {"saturated_fraction", 1.5}}) {
    nlohmann::json edited = files[0];
    edited["runs"][0]["metrics"][key] = value;
    try {
      (void)read_both_ways(edited, "edited.json");
      ADD_FAILURE() << key << " = " << value << " was accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_EQ(std::string(e.what()).rfind("edited.json: the run of srise on sample 0", 0), 0u)
          << e.what();
    }
  }
  // An impossible shard, and a header without its sample count: the field is named.
  auto header_error = [](const nlohmann::json& j) { return read_error(j, "h.json"); };
  nlohmann::json bad_shard = files[0];
  bad_shard["shard"]["index"] = 3;
  EXPECT_NE(header_error(bad_shard).find("expected 1 <= index <= count"), std::string::npos)
      << header_error(bad_shard);
  nlohmann::json no_samples = files[0];
  no_samples["study"].erase("samples");
  EXPECT_EQ(header_error(no_samples), "h.json: study.samples: missing");
  nlohmann::json wrong_type = files[0];
  wrong_type["study"]["samples"] = "four";
  EXPECT_NE(header_error(wrong_type).find("study.samples = \"four\": expected an integer"),
            std::string::npos)
      << header_error(wrong_type);
}

// merge re-derives every draw from (scenario, seed, index): an edited draw is refused, naming
// the sample and the field, and so is a scenario that is not the study's.
TEST(MonteCarloMerge, ReDerivesEveryDrawFromTheScenario) {
  const Scenario s = robust(1.0);
  MonteCarloSettings m;
  m.seed = 3;
  m.samples = 3;
  m.controllers = {"pid"};
  const nlohmann::json file = partial_json(run_montecarlo(s, m));
  EXPECT_NO_THROW(verify_draws(read_both_ways(file, "p.json"), s, "robust-case1.toml"));
  auto error_of = [&](const nlohmann::json& j, const Scenario& with) {
    try {
      verify_draws(read_both_ways(j, "p.json"), with, "robust-case1.toml");
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  nlohmann::json edited = file;
  edited["draws"][1]["truth"]["mass_kg"] = edited["draws"][1]["truth"]["mass_kg"].get<double>() + 1;
  EXPECT_NE(error_of(edited, s).find("sample 1: the recorded draw differs"), std::string::npos)
      << error_of(edited, s);
  EXPECT_NE(error_of(edited, s).find("in truth.mass_kg"), std::string::npos) << error_of(edited, s);
  nlohmann::json seeded = file;
  seeded["draws"][2]["noise_seed"] = 7;
  EXPECT_NE(error_of(seeded, s).find("sample 2: the recorded draw differs"), std::string::npos);
  EXPECT_NE(error_of(seeded, s).find("in noise_seed"), std::string::npos) << error_of(seeded, s);
  EXPECT_NE(error_of(file, robust(2.0)).find("is not the study's scenario"), std::string::npos);
}
