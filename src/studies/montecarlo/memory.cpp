// What a study's results take in memory, and what this process may use: the pre-flight check
// that refuses a study before it runs out of memory part way (or the kernel kills it).
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <fstream>
#include <iomanip>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

#include "hyservo/studies/montecarlo.hpp"

namespace hyservo {

std::size_t montecarlo_results_bytes(std::size_t samples, std::size_t controllers) {
  const std::size_t per_sample = sizeof(SampleDraw) + controllers * sizeof(SampleRun);
  const std::size_t most = std::numeric_limits<std::size_t>::max();
  return samples > most / per_sample ? most : samples * per_sample;  // saturated, never wrapped
}

std::size_t usable_memory_bytes() {
  std::size_t usable = std::numeric_limits<std::size_t>::max();
  const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGE_SIZE);
  if (pages > 0 && page > 0)
    usable = static_cast<std::size_t>(pages) * static_cast<std::size_t>(page);
  rlimit address_space{};
  if (::getrlimit(RLIMIT_AS, &address_space) == 0 && address_space.rlim_cur != RLIM_INFINITY) {
    usable = std::min(usable, static_cast<std::size_t>(address_space.rlim_cur));
  }
  // cgroup v2: the limit of this process's group, "max" when there is none.
  std::ifstream cgroup("/sys/fs/cgroup/memory.max");
  std::string limit;
  if (cgroup >> limit && limit != "max") {
    try {
      usable = std::min(usable, static_cast<std::size_t>(std::stoull(limit)));
    } catch (const std::exception&) {  // not a number: no limit known
    }
  }
  return usable;
}

// A study whose results would not fit in memory once ran until it ran out (exit 1,
// "std::bad_alloc") or the kernel killed it.
void check_montecarlo_results_fit(std::size_t samples, std::size_t controllers,
                                  std::size_t budget) {
  const std::size_t usable = usable_memory_bytes();
  const std::size_t limit = budget > 0 ? budget : usable / 2;
  const std::size_t need = montecarlo_results_bytes(samples, controllers);
  if (need <= limit) return;
  auto gb = [](std::size_t bytes) {
    std::ostringstream os;
    os << std::setprecision(3) << static_cast<double>(bytes) / 1e9;
    return os.str();
  };
  throw std::invalid_argument(
      std::to_string(samples) + " samples x " + std::to_string(controllers) + " controllers hold " +
      gb(need) + " GB of results in memory until they are written, more than " +
      (budget > 0 ? "the budget of " + gb(budget) + " GB"
                  : "half of the " + gb(usable) + " GB this process may use") +
      ": run fewer samples, or the study in shards (--shard I/N) that each fit (hyservo merge "
      "needs the whole study's memory)");
}

void check_merge_fits(const MonteCarloRows& part) {
  check_montecarlo_results_fit(part.header.at("samples").get<std::size_t>(),
                               part.header.at("controllers").size());
}

}  // namespace hyservo
