// The plot/report front ends over tools/hyservo_report.py.
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "hyservo/io/run.hpp"
#include "signals.hpp"
#include "study_commands.hpp"

namespace fs = std::filesystem;

namespace hyservo::cli {
namespace {

/// The figure and report generator: tools/hyservo_report.py, installed beside the binary's
/// share/ folder or found in the source tree this binary was built from.
std::string report_script() {
  if (const char* env = std::getenv("HYSERVO_REPORT_SCRIPT")) return env;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const fs::path installed =
        exe.parent_path() / ".." / "share" / "hyservo" / "tools" / "hyservo_report.py";
    if (fs::exists(installed)) return installed.string();
  }
  return std::string(HYSERVO_SOURCE_TOOLS_DIR) + "/hyservo_report.py";
}

/// Debian's python3 (where python3-matplotlib installs) unless HYSERVO_PYTHON says otherwise.
std::string python() {
  if (const char* env = std::getenv("HYSERVO_PYTHON")) return env;
  if (::access("/usr/bin/python3", X_OK) == 0) return "/usr/bin/python3";
  return "python3";
}

// Runs `args` and waits for it: its exit status, 128 + the signal that ended it, or -1 when it
// could not be started. A stop signal hyservo gets while it waits is passed on to the child (a
// terminal's Ctrl-C reaches both; `kill PID` reaches only hyservo), which then ends as it does.
int spawn(const std::vector<std::string>& args, bool quiet = false) {
  std::vector<char*> argv;
  argv.reserve(args.size() + 1);
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  if (quiet) {
    posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
    posix_spawn_file_actions_addopen(&actions, 2, "/dev/null", O_WRONLY, 0);
  }
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) return -1;
  int status = 0;
  bool passed_on = false;
  for (;;) {
    const pid_t done = waitpid(pid, &status, WNOHANG);
    if (done == pid) break;
    if (done < 0 && errno != EINTR) return -1;
    if (!passed_on && stop_signal() != 0) {
      ::kill(pid, stop_signal());
      passed_on = true;
    }
    ::usleep(20'000);
  }
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace

int report_tool(const char* command, const std::vector<std::string>& args) {
  const std::string py = python();
  if (spawn({py, "-c", "import matplotlib"}, true) != 0) {
    std::cerr << "hyservo " << command << ": matplotlib is not available to " << py
              << ": install it with 'apt-get install python3-matplotlib' (./run.sh does), or set "
                 "HYSERVO_PYTHON to a python that has it\n";
    return kExitRunFailed;
  }
  const std::string script = report_script();
  if (!fs::exists(script)) {
    std::cerr << "hyservo " << command << ": " << script
              << " not found (set HYSERVO_REPORT_SCRIPT)\n";
    return kExitRunFailed;
  }
  std::vector<std::string> argv = {py, script, command};
  argv.insert(argv.end(), args.begin(), args.end());
  const int rc = spawn(argv);
  if (rc == 0 || rc == kExitBadInput) return rc;
  // Stopped: the tool said so (or died by the signal); nothing more to add.
  if (rc == 128 + SIGINT || rc == 128 + SIGTERM) return rc;
  return kExitRunFailed;
}

}  // namespace hyservo::cli
