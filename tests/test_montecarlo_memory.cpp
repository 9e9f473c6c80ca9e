// The Monte Carlo study's memory pre-flight (studies/montecarlo.hpp): a study or a merge whose
// results would not fit is refused before it draws or reads, saying how much and what to do.
#include <gtest/gtest.h>

#include <sys/resource.h>
#include <unistd.h>

#include <iomanip>
#include <limits>
#include <sstream>
#include <string>

#include "hyservo/scenario/scenario.hpp"
#include "hyservo/studies/montecarlo.hpp"
#include "scenario_files.hpp"

using namespace hyservo;

namespace {

template <class F>
std::string refusal(F&& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(no error)";
}

std::string gb(std::size_t bytes) {
  std::ostringstream os;
  os << std::setprecision(3) << static_cast<double>(bytes) / 1e9;
  return os.str();
}

}  // namespace

TEST(MonteCarloMemory, ResultsBytesAreTheRowsSizesAndSaturate) {
  EXPECT_EQ(montecarlo_results_bytes(10, 3), 10 * (sizeof(SampleDraw) + 3 * sizeof(SampleRun)));
  EXPECT_EQ(montecarlo_results_bytes(0, 3), 0U);
  EXPECT_EQ(montecarlo_results_bytes(std::numeric_limits<std::size_t>::max() / 2, 3),
            std::numeric_limits<std::size_t>::max());
}

TEST(MonteCarloMemory, UsableMemoryIsAtMostTheMachinesAndTheAddressSpaceLimit) {
  const std::size_t ram = static_cast<std::size_t>(::sysconf(_SC_PHYS_PAGES)) *
                          static_cast<std::size_t>(::sysconf(_SC_PAGE_SIZE));
  EXPECT_GT(usable_memory_bytes(), 0U);
  EXPECT_LE(usable_memory_bytes(), ram);
  rlimit as{};
  ASSERT_EQ(::getrlimit(RLIMIT_AS, &as), 0);
  if (as.rlim_cur != RLIM_INFINITY) {
    EXPECT_LE(usable_memory_bytes(), as.rlim_cur);
  }
}

// `hyservo montecarlo --samples 100000000` drew samples for 12 s, 6.8 GB, then ended in
// "out of memory (std::bad_alloc)", exit 1 (and, with more swap, the kernel's OOM killer).
TEST(MonteCarloMemory, AStudyWhoseResultsDoNotFitIsRefusedBeforeItDraws) {
  const Scenario s = parse_scenario(test::scenario_text("robust-case1"), "robust-case1.toml",
                                    {{"simulation.horizon_s", "0.01"}});
  MonteCarloSettings m;
  m.samples = 100;
  m.threads = 1;
  m.controllers = {"srise", "rise", "pid"};
  m.results_budget_bytes = 1000;
  EXPECT_EQ(refusal([&] { (void)run_montecarlo(s, m); }),
            "100 samples x 3 controllers hold " + gb(montecarlo_results_bytes(100, 3)) +
                " GB of results in memory until they are written, more than the budget of 1e-06 "
                "GB: run fewer samples, or the study in shards (--shard I/N) that each fit "
                "(hyservo merge needs the whole study's memory)");
  m.results_budget_bytes = montecarlo_results_bytes(100, 3);
  EXPECT_EQ(run_montecarlo(s, m).draws.size(), 100U);
  // A shard is held to its own samples: shard 1 of 4 holds 25.
  m.results_budget_bytes = montecarlo_results_bytes(25, 3);
  m.shard = Shard{1, 4};
  EXPECT_EQ(run_montecarlo(s, m).draws.size(), 25U);

  // The default budget: half of what this process may use.
  m = MonteCarloSettings{};
  m.controllers = {"srise", "rise", "pid"};
  m.samples = 100'000'000;
  if (montecarlo_results_bytes(100'000'000, 3) <= usable_memory_bytes() / 2) {
    GTEST_SKIP() << "this machine holds a 10^8-sample study";
  }
  EXPECT_NE(refusal([&] { (void)run_montecarlo(s, m); }).find("GB this process may use"),
            std::string::npos);
}

TEST(MonteCarloMemory, AMergeWhoseStudyDoesNotFitIsRefusedAtItsFirstPartial) {
  MonteCarloRows part;
  part.header = {{"samples", 100'000'000}, {"controllers", {"srise", "rise", "pid"}}};
  if (montecarlo_results_bytes(100'000'000, 3) <= usable_memory_bytes() / 2) {
    GTEST_SKIP() << "this machine holds a 10^8-sample study";
  }
  EXPECT_NE(refusal([&] { check_merge_fits(part); }).find("100000000 samples x 3 controllers hold"),
            std::string::npos);
  part.header["samples"] = 1000;
  EXPECT_EQ(refusal([&] { check_merge_fits(part); }), "(no error)");
}
