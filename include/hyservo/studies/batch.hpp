// Batches of runs: scenario variants from a parameter grid, run across threads. Every run is
// independent and deterministic and its result lands in its own slot, so a batch gives bitwise
// the same results whatever the thread count.
#pragma once

#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "hyservo/engine/simulator.hpp"
#include "hyservo/io/table_rows.hpp"
#include "hyservo/scenario/scenario.hpp"
#include "hyservo/studies/progress.hpp"

namespace hyservo {

/// `requested` threads, or every core when it is 0 or less (at least 1).
int thread_count(int requested) noexcept;

/// Calls job(i) once for every i in [0, count), on up to thread_count(threads) threads (the
/// calling one among them), handing the indices out in order from one atomic counter. Jobs must
/// write only their own slots; then the result does not depend on the thread count. An exception
/// from a job stops the handing out, and the first one is rethrown here once every thread has
/// finished (never std::terminate).
template <class Job>
void parallel_for_each_index(std::size_t count, int threads, Job job) {
  std::atomic<std::size_t> next{0};
  std::mutex error_mutex;
  std::exception_ptr error;
  auto worker = [&] {
    for (std::size_t i = next.fetch_add(1); i < count; i = next.fetch_add(1)) {
      try {
        job(i);
      } catch (...) {
        const std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
        next.store(count);
      }
    }
  };
  const std::size_t n = std::min<std::size_t>(static_cast<std::size_t>(thread_count(threads)),
                                              std::max<std::size_t>(count, 1));
  std::vector<std::thread> pool;
  for (std::size_t t = 1; t < n; ++t) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  if (error) std::rethrow_exception(error);
}

/// One axis of a grid: a dotted scenario key and the TOML values it takes.
struct GridAxis {
  std::string key;
  std::vector<std::string> values;
};

/// Parses "KEY=V1,V2,…" or "KEY=START:STOP:COUNT" (COUNT values evenly spaced, ends included).
/// Throws std::invalid_argument with the text and what is wrong.
GridAxis parse_grid_axis(const std::string& text);

/// The most variants a grid may have (a larger one is refused before anything is allocated):
/// every variant is a whole parsed scenario while the batch runs, about 3.4 kB each (a 10^5
/// grid peaks at 340 MB), so 10^6 variants stay near 3.5 GB.
inline constexpr std::size_t kMaxGridVariants = 1'000'000;
/// Throws std::invalid_argument for a key given on two axes ("--grid plant.mass_kg given twice"),
/// an axis with no values (the library's callers can build one) or a grid of more than
/// kMaxGridVariants combinations.
void check_grid(const std::vector<GridAxis>& axes);

/// Every combination of the axes' values (the last axis varies fastest); one empty variant when
/// there are no axes.
std::vector<std::vector<ScenarioOverride>> grid_variants(const std::vector<GridAxis>& axes);

struct BatchRun {
  std::size_t variant = 0;
  std::string controller;
  Metrics metrics;
  bool completed = true;
  std::string failure;
};

/// Runs every controller of `controllers` on every scenario, on `threads` threads (0: all
/// cores). Inputs that runs share (reference and force tables) are computed once, as long as
/// the tables fit `table_budget_bytes` (beyond: evaluated in the loop, the same results). Results
/// are ordered by (scenario, controller) whatever the thread count. Time series are not stored.
std::vector<BatchRun> run_batch(const std::vector<Scenario>& scenarios,
                                const std::vector<std::string>& controllers, int threads,
                                std::size_t table_budget_bytes = kPrecomputeBudgetBytes,
                                const ProgressFn& progress = {});

/// The batch CSV: one row per run, the grid's values, then every metric of kMetrics (empty
/// where a metric is empty) and the failure, if any. Numbers in shortest round-trip form.
std::string batch_csv(const std::vector<GridAxis>& axes,
                      const std::vector<std::vector<ScenarioOverride>>& variants,
                      const std::vector<BatchRun>& runs);
/// The batch CSV's rows cell by cell (what batch_csv writes).
void batch_rows(const std::vector<GridAxis>& axes,
                const std::vector<std::vector<ScenarioOverride>>& variants,
                const std::vector<BatchRun>& runs, RowSink& sink);

}  // namespace hyservo
