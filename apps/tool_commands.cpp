// hyservo stats (windowed peaks read back from a run's CSV files) and the plot/report
// front ends over tools/hyservo_report.py.
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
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
  if (waitpid(pid, &status, 0) < 0) return -1;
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
  return rc == 0 ? kExitOk : (rc == 2 ? kExitBadInput : kExitRunFailed);
}

/// max |signal| over [from, to) of every CSV in a results folder, read from the files.
int stats_command(const std::string& dir, const std::string& signal, double from, double to) {
  if (!(from < to) || std::isnan(from) || std::isnan(to)) {
    std::cerr << "hyservo stats: --from " << from << " --to " << to
              << ": an empty window (expected from < to)\n";
    return kExitBadInput;
  }
  std::vector<fs::path> files;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    if (e.path().extension() == ".csv") files.push_back(e.path());
  }
  if (ec || files.empty()) {
    std::cerr << "hyservo stats: " << dir << ": no CSV files (" << ec.message() << ")\n";
    return kExitBadInput;
  }
  std::sort(files.begin(), files.end());
  int with_column = 0;
  for (const auto& f : files) {
    std::ifstream in(f);
    std::string header;
    std::getline(in, header);
    std::vector<std::string> names;
    std::stringstream hs(header);
    for (std::string n; std::getline(hs, n, ',');) names.push_back(n);
    const auto it = std::find(names.begin(), names.end(), signal);
    if (names.empty() || names.front() != "time_s" || it == names.end()) {
      std::cerr << "hyservo stats: " << f.string() << ": no column '" << signal << "'\n";
      continue;
    }
    ++with_column;
    const std::size_t col = static_cast<std::size_t>(it - names.begin());
    double peak = 0.0, at = 0.0;
    long rows = 0;
    for (std::string line; std::getline(in, line);) {
      std::stringstream ls(line);
      std::string cell;
      double t = 0.0, v = 0.0;
      for (std::size_t i = 0; std::getline(ls, cell, ',') && i <= col; ++i) {
        if (i == 0) t = std::stod(cell);
        if (i == col) v = std::stod(cell);
      }
      if (t >= from && t < to) {
        ++rows;
        if (std::fabs(v) > peak) {
          peak = std::fabs(v);
          at = t;
        }
      }
    }
    std::printf("%-12s max|%s| over [%g, %g) s = %.6g at t = %.4f s (%ld samples)\n",
                f.stem().string().c_str(), signal.c_str(), from, to, peak, at, rows);
  }
  return with_column > 0 ? kExitOk : kExitBadInput;
}

int table_command(const std::vector<std::string>& paths) {
  std::vector<nlohmann::json> summaries;
  for (const auto& p : paths) {
    fs::path file = fs::is_directory(p) ? fs::path(p) / "summary.json" : fs::path(p);
    std::ifstream in(file);
    if (!in) {
      std::cerr << "hyservo table: " << file.string() << ": cannot open\n";
      return kExitBadInput;
    }
    try {
      summaries.push_back(nlohmann::json::parse(in));
      (void)summaries.back().at("controllers");
    } catch (const nlohmann::json::parse_error& e) {
      std::cerr << "hyservo table: " << file.string() << ": not a hyservo summary (not JSON at "
                << "byte " << e.byte << ")\n";
      return kExitBadInput;
    } catch (const std::exception& e) {
      std::cerr << "hyservo table: " << file.string() << ": not a hyservo summary: " << e.what()
                << "\n";
      return kExitBadInput;
    }
  }
  std::cout << hyservo::metrics_table(summaries);
  return kExitOk;
}

}  // namespace hyservo::cli
