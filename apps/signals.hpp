// SIGINT and SIGTERM for the CLI: the first one asks the library to stop (hyservo::request_stop:
// a run ends at its next check, a study skips the jobs not started) and is remembered, so that
// the command discards its staged results and exits 128 + the signal's number (130, 143); a
// second one ends the process at once (the staging folder it leaves is removed as a leftover of
// a dead process by the next writer).
#pragma once

#include <exception>
#include <string>

namespace hyservo::cli {

void install_stop_signals() noexcept;
/// What a failure says: the exception's text, or "out of memory (std::bad_alloc)".
std::string failure_text(const std::exception& e);
/// The signal that asked to stop, or 0.
int stop_signal() noexcept;
/// Prints "hyservo COMMAND: interrupted by SIGINT; ..." and returns 128 + signal.
int interrupted_exit(const char* command);

}  // namespace hyservo::cli
