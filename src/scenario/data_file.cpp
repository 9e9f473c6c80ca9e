#include "hyservo/scenario/data_file.hpp"

#include <algorithm>
#include <cmath>
#include <locale>
#include <sstream>
#include <stdexcept>
#include <string_view>

#include "hyservo/core/fields.hpp"
#include "hyservo/scenario/scenario.hpp"

namespace hyservo {
namespace {

std::string trim(std::string_view s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string_view::npos) return {};
  return std::string(s.substr(b, s.find_last_not_of(" \t\r") - b + 1));
}

std::vector<std::string> split(std::string_view line) {
  std::vector<std::string> out;
  for (std::size_t from = 0;;) {
    const std::size_t comma = line.find(',', from);
    out.push_back(trim(line.substr(from, comma - from)));
    if (comma == std::string_view::npos) return out;
    from = comma + 1;
  }
}

}  // namespace

const std::vector<double>* DataColumns::find(const std::string& name) const {
  const auto it = std::find(names.begin(), names.end(), name);
  return it == names.end() ? nullptr : &values[static_cast<std::size_t>(it - names.begin())];
}

DataColumns read_data_columns(const std::filesystem::path& path) {
  DataColumns c;
  c.path = path.string();
  auto fail = [&](std::size_t line, const std::string& what) {
    throw std::invalid_argument(c.path + (line ? ":" + std::to_string(line) : "") + ": " + what);
  };
  std::string why, text;
  if (!read_input_file(path, text, why, kMaxDataFileBytes, "data file")) fail(0, why);
  // Numbers in the C locale whatever the process's (std::from_chars has no floating-point
  // overloads in libc++ 14).
  std::istringstream number;
  number.imbue(std::locale::classic());
  std::size_t line_no = 0;
  for (std::size_t from = 0; from < text.size();) {
    const std::size_t end = std::min(text.find('\n', from), text.size());
    const std::string_view line(text.data() + from, end - from);
    from = end + 1;
    ++line_no;
    if (trim(line).empty() || trim(line)[0] == '#') continue;
    std::vector<std::string> cells = split(line);
    if (c.names.empty()) {
      c.names = cells;
      c.values.resize(cells.size());
      continue;
    }
    if (cells.size() != c.names.size()) {
      fail(line_no, std::to_string(cells.size()) + " values, expected " +
                        std::to_string(c.names.size()) + " (one per header column)");
    }
    for (std::size_t j = 0; j < cells.size(); ++j) {
      double v = 0.0;
      number.clear();
      number.str(cells[j]);
      number >> v;
      if (cells[j].empty() || number.fail() || number.peek() != EOF || !std::isfinite(v)) {
        fail(line_no, c.names[j] + " = '" + cells[j] + "': expected a finite number");
      }
      c.values[j].push_back(v);
    }
  }
  if (c.names.empty() || c.values.front().size() < 2)
    fail(0, "expected a header and two rows or more");
  return c;
}

namespace {

// A dropped or repeated sample moves the mean step, so that the first row off it can be far from
// the cause: throws naming the first interval unlike the first one, where there is one.
void refuse_uneven_interval(const std::vector<double>& t) {
  const double first = t[1] - t[0];
  for (std::size_t j = 2; j < t.size(); ++j) {
    if (std::fabs((t[j] - t[j - 1]) - first) > 1e-6 * std::fabs(first)) {
      throw std::invalid_argument(
          "time_s = " + format_number(t[j]) + " at row " + std::to_string(j + 1) +
          ": the samples must be uniformly spaced (a step of " + format_number(t[j] - t[j - 1]) +
          " s after " + std::to_string(j - 1) + " steps of " + format_number(first) + " s)");
    }
  }
}

}  // namespace

double uniform_step(const std::vector<double>& t) {
  const double step = (t.back() - t.front()) / static_cast<double>(t.size() - 1);
  if (!(step > 0.0)) throw std::invalid_argument("time_s must increase");
  for (std::size_t i = 0; i < t.size(); ++i) {
    const double expected = t.front() + static_cast<double>(i) * step;
    if (std::fabs(t[i] - expected) > 1e-6 * step) {
      refuse_uneven_interval(t);
      throw std::invalid_argument(
          "time_s = " + format_number(t[i]) + " at row " + std::to_string(i + 1) +
          ": the samples must be uniformly spaced (expected " + format_number(expected) +
          " s for a step of " + format_number(step) + " s)");
    }
  }
  return step;
}

}  // namespace hyservo
