// hyservo stats (windowed peaks read back from a run's CSV files) and hyservo table (the metrics
// of finished runs): readers of results folders that may hold anything. Only regular files are
// read, a line or a file past a stated size is refused, and every failure is one line naming the
// file (and line), exit 2.
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "hyservo/io/json_input.hpp"
#include "hyservo/io/run.hpp"
#include "hyservo/scenario/scenario.hpp"
#include "signals.hpp"
#include "study_commands.hpp"

namespace fs = std::filesystem;

namespace hyservo::cli {
namespace {

// The longest CSV line stats reads (a run's rows are well under 1 kB).
constexpr std::size_t kMaxLineBytes = std::size_t{1} << 20;
// The largest summary.json table reads.
constexpr std::size_t kMaxSummaryBytes = std::size_t{64} << 20;

struct ReadError {
  std::string what;
};

// The next line of `in` into `line` (without the newline); false at the end. A line longer than
// kMaxLineBytes is refused (a sparse or binary file has none).
bool next_line(std::istream& in, std::string& line, long number) {
  line.clear();
  std::streambuf& buf = *in.rdbuf();
  for (int c = buf.sbumpc(); c != EOF; c = buf.sbumpc()) {
    if (c == '\n') return true;
    if (line.size() >= kMaxLineBytes) {
      throw ReadError{":" + std::to_string(number) + ": a line longer than 1 MiB (not a CSV file " +
                      "hyservo wrote)"};
    }
    line.push_back(static_cast<char>(c));
  }
  return !line.empty();
}

double number_at(const std::string& cell, const std::string& column, long line) {
  const char* begin = cell.c_str();
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(begin, &end);
  if (cell.empty() || end == begin || *end != '\0') {
    throw ReadError{":" + std::to_string(line) + ": " + column + " = '" + cell + "': not a number"};
  }
  return v;
}

struct Peak {
  double peak = 0.0, at = 0.0;
  long rows = 0, not_finite = 0;
};

// max |signal| over [from, to) of one CSV, column `col` (the header already read).
Peak scan(std::istream& in, std::size_t col, const std::string& signal, double from, double to) {
  Peak p;
  std::string line, cell;
  for (long number = 2; next_line(in, line, number); ++number) {
    if (number % 4096 == 0 && stop_signal()) break;
    std::stringstream ls(line);
    double t = 0.0, v = 0.0;
    std::size_t i = 0;
    for (; i <= col && std::getline(ls, cell, ','); ++i) {
      if (i == 0) t = number_at(cell, "time_s", number);
      if (i == col) v = number_at(cell, signal, number);
    }
    if (i <= col)
      throw ReadError{":" + std::to_string(number) + ": a short row (no " + signal + ")"};
    if (!(t >= from && t < to)) continue;
    ++p.rows;
    if (!std::isfinite(v)) {
      ++p.not_finite;
    } else if (std::fabs(v) > p.peak) {
      p.peak = std::fabs(v);
      p.at = t;
    }
  }
  return p;
}

// The regular *.csv files of `dir`; anything else named so is reported and skipped.
std::vector<fs::path> csv_files(const std::string& dir) {
  std::vector<fs::path> files;
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    if (it->path().extension() != ".csv") continue;
    std::error_code sec;
    if (!fs::is_regular_file(it->path(), sec)) {
      std::cerr << "hyservo stats: " << it->path().string() << ": not a regular file, skipped\n";
      continue;
    }
    files.push_back(it->path());
  }
  if (ec) throw ReadError{dir + ": cannot list the folder (" + ec.message() + ")"};
  std::sort(files.begin(), files.end());
  return files;
}

}  // namespace

int stats_command(const std::string& dir, const std::string& signal, double from, double to) {
  if (!(from < to) || std::isnan(from) || std::isnan(to)) {
    std::cerr << "hyservo stats: --from " << from << " --to " << to
              << ": an empty window (expected from < to)\n";
    return kExitBadInput;
  }
  try {
    const std::vector<fs::path> files = csv_files(dir);
    if (files.empty()) {
      std::cerr << "hyservo stats: " << dir << ": no CSV files\n";
      return kExitBadInput;
    }
    int with_column = 0;
    for (const fs::path& f : files) {
      std::ifstream in(f, std::ios::binary);
      if (!in) throw ReadError{f.string() + ": cannot open"};
      std::string header;
      std::vector<std::string> names;
      try {
        next_line(in, header, 1);
        std::stringstream hs(header);
        for (std::string n; std::getline(hs, n, ',');) names.push_back(n);
        const auto it = std::find(names.begin(), names.end(), signal);
        if (names.empty() || names.front() != "time_s" || it == names.end()) {
          std::cerr << "hyservo stats: " << f.string() << ": no column '" << signal << "'\n";
          continue;
        }
        ++with_column;
        const Peak p = scan(in, static_cast<std::size_t>(it - names.begin()), signal, from, to);
        if (stop_signal()) return interrupted_exit("stats");
        std::printf(
            "%-12s max|%s| over [%g, %g) s = %.6g at t = %.4f s (%ld samples%s)\n",
            f.stem().string().c_str(), signal.c_str(), from, to, p.peak, p.at, p.rows,
            p.not_finite ? (", " + std::to_string(p.not_finite) + " not finite").c_str() : "");
      } catch (const ReadError& e) {
        throw ReadError{f.string() + e.what};
      }
    }
    return with_column > 0 ? kExitOk : kExitBadInput;
  } catch (const ReadError& e) {
    std::cerr << "hyservo stats: " << e.what << "\n";
    return kExitBadInput;
  }
}

int table_command(const std::vector<std::string>& paths) {
  std::vector<nlohmann::json> summaries;
  for (const auto& p : paths) {
    std::error_code ec;
    const bool folder = fs::is_directory(p, ec);
    if (ec && ec != std::errc::no_such_file_or_directory) {
      std::cerr << "hyservo table: " << p << ": cannot read (" << ec.message() << ")\n";
      return kExitBadInput;
    }
    const fs::path file = folder ? fs::path(p) / "summary.json" : fs::path(p);
    std::string text, why;
    if (!read_input_file(file, text, why, kMaxSummaryBytes, "summary")) {
      std::cerr << "hyservo table: " << file.string() << ": " << why << "\n";
      return kExitBadInput;
    }
    try {
      nlohmann::json j = hyservo::parse_json_input(text);
      (void)metrics_table({j});  // every field it reads is there and of its type
      summaries.push_back(std::move(j));
    } catch (const nlohmann::json::parse_error& e) {
      std::cerr << "hyservo table: " << file.string() << ": not a hyservo summary (not JSON at "
                << "byte " << e.byte << ")\n";
      return kExitBadInput;
    } catch (const std::invalid_argument& e) {
      std::cerr << "hyservo table: " << file.string() << ": not a hyservo summary (" << e.what()
                << ")\n";
      return kExitBadInput;
    } catch (const nlohmann::json::exception& e) {
      // The library's text after its "[json.exception...] " prefix: what is missing or mistyped.
      const std::string what = e.what();
      const auto at = what.find("] ");
      std::cerr << "hyservo table: " << file.string() << ": not a hyservo summary ("
                << (at == std::string::npos ? what : what.substr(at + 2)) << ")\n";
      return kExitBadInput;
    }
  }
  std::cout << hyservo::metrics_table(summaries);
  return kExitOk;
}

}  // namespace hyservo::cli
