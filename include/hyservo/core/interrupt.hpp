// A process-wide request to stop running simulations, for Ctrl-C in the Python module (and any
// host that wants to interrupt a long run or study). A closed loop checks it every
// kStopCheckPeriods controller periods and, when set, ends the run as failed ("interrupted");
// batch and Monte Carlo jobs not yet started are skipped the same way. Results are not changed
// otherwise: the check reads one atomic flag.
#pragma once

namespace hyservo {

/// How often (in controller periods) a closed loop looks at the flag.
inline constexpr long kStopCheckPeriods = 1024;

/// Sets the flag. Async-signal-safe (a lock-free atomic store): callable from a signal handler.
void request_stop() noexcept;
/// Clears it (before the next run).
void clear_stop_request() noexcept;
/// Whether a stop was requested since the last clear.
bool stop_requested() noexcept;
/// How many stops were ever requested (never cleared): a call that compares it before and after
/// knows whether a stop came while it ran, even if another caller cleared the flag since.
unsigned long stop_requests() noexcept;

/// The failure text of an interrupted run or skipped job.
inline constexpr const char* kInterruptedFailure = "interrupted: a stop was requested; run stopped";

}  // namespace hyservo
