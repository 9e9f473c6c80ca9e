// Progress of long work (batch, Monte Carlo, the tuner) for a front end to show.
#pragma once

#include <cstddef>
#include <functional>

namespace hyservo {

/// Called as work completes with (done, total): runs for batch and Monte Carlo (a Monte Carlo
/// group of samples advanced together reports its runs at once), evaluations for the tuner (total =
/// the evaluation budget). Called from worker threads, possibly concurrently: it must be
/// thread-safe and cheap. Results never depend on it.
using ProgressFn = std::function<void(std::size_t done, std::size_t total)>;

}  // namespace hyservo
