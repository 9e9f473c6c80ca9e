// The scenarios of a tuning (tune.hpp): the gains it varies, a scenario with other gains, and the
// tuned scenario (the source file with the tuned controller's table rewritten).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "hyservo/studies/tune.hpp"

namespace hyservo {
namespace {

// A gain as the tuned scenario writes it (and reads it back to check).
std::string fmt(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

}  // namespace

GainSet tunable_gains(const Scenario& s, const std::string& controller) {
  (void)make_controller(s, controller);  // throws: not defined in this scenario
  const ControllerSpec& spec = controller_spec(controller);
  GainSet g;
  // Every tunable field that is on: a zero gain (a PID without integral) stays off.
  for (const FieldInfo& f : spec.fields) {
    if (f.tune == TuneScale::none) continue;
    const double v = gain_as_written(s, controller, f.name);
    if (v > 0.0) {
      g.names.emplace_back(f.name);
      g.values.push_back(v);
    }
  }
  if (g.names.empty()) {
    throw std::invalid_argument("no tunable gains for controller '" + controller + "'");
  }
  return g;
}

Scenario with_gains(const Scenario& s, const std::string& controller, const GainSet& gains) {
  Scenario out = s;
  for (std::size_t i = 0; i < gains.names.size(); ++i) {
    set_gain_as_written(out, controller, gains.names[i], gains.values[i]);
  }
  return out;
}

std::string tuned_scenario_name(const std::string& name) {
  const std::string suffix = "-tuned";
  const bool already = name.size() >= suffix.size() &&
                       name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0;
  return already ? name : name + suffix;
}

namespace {

std::string trim(const std::string& x) {
  const auto b = x.find_first_not_of(" \t");
  const auto e = x.find_last_not_of(" \t\r");
  return b == std::string::npos ? std::string() : x.substr(b, e - b + 1);
}

// The key of a `key = value` line; empty for a comment, a table header or a blank line.
std::string key_of(const std::string& line) {
  const std::string t = trim(line);
  const auto eq = t.find('=');
  if (t.empty() || t[0] == '#' || t[0] == '[' || eq == std::string::npos) return std::string();
  return trim(t.substr(0, eq));
}

// Replaces the value of `key = value  # comment`, keeping the comment and the alignment. With
// `note`, the comment says the value was tuned and what it was.
void set_value(std::string& line, const std::string& value, bool note) {
  const auto eq = line.find('=');
  const auto hash = line.find('#', eq);
  const std::string old_value =
      trim(line.substr(eq + 1, hash == std::string::npos ? std::string::npos : hash - eq - 1));
  std::string remark = hash == std::string::npos ? std::string() : trim(line.substr(hash + 1));
  if (note) remark = "tuned, was " + old_value + (remark.empty() ? "" : "; " + remark);
  std::string head = line.substr(0, eq + 1) + " " + value;
  if (!remark.empty()) {
    const std::size_t width =
        std::max<std::size_t>(hash == std::string::npos ? 40 : hash, head.size() + 1);
    head.resize(width, ' ');
    head += "# " + remark;
  }
  line = head;
}

// The controller's table in `lines` rewritten with the gains (a gain it lacks added at its top).
void write_gains(std::vector<std::string>& lines, const std::string& source,
                 const std::string& controller, const GainSet& gains) {
  const std::string section = "[controllers." + controller + "]";
  std::size_t begin = lines.size(), end = lines.size();
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const std::string t = trim(lines[i]);
    if (begin == lines.size() && t.rfind(section, 0) == 0) {
      begin = i;
    } else if (begin < lines.size() && i > begin && !t.empty() && t[0] == '[') {
      end = i;
      break;
    }
  }
  if (begin == lines.size()) {
    throw std::runtime_error(source + ": no " + section + " table to write the tuned gains into");
  }
  for (std::size_t g = 0; g < gains.names.size(); ++g) {
    const std::string value = fmt(gains.values[g]);
    bool done = false;
    for (std::size_t i = begin + 1; i < end && !done; ++i) {
      if (key_of(lines[i]) == gains.names[g]) {
        set_value(lines[i], value, true);
        done = true;
      }
    }
    if (!done) {
      lines.insert(lines.begin() + static_cast<long>(begin) + 1,
                   gains.names[g] + " = " + value + "  # added by hyservo tune");
      ++end;
    }
  }
}

// Read back: the file must give exactly the tuned gains (to the 10 digits written).
void check_read_back(const std::string& text, const std::string& source,
                     const std::string& controller, const GainSet& gains) {
  const Scenario back = parse_scenario(text, source + " (tuned)");
  const GainSet got = tunable_gains(back, controller);
  for (std::size_t g = 0; g < gains.names.size(); ++g) {
    const double want = std::stod(fmt(gains.values[g]));
    const auto it = std::find(got.names.begin(), got.names.end(), gains.names[g]);
    if (it == got.names.end() ||
        std::fabs(got.values[static_cast<std::size_t>(it - got.names.begin())] - want) >
            1e-12 * std::fabs(want)) {
      throw std::runtime_error("tuned scenario: gain " + gains.names[g] +
                               " did not read back as written");
    }
  }
}

}  // namespace

std::string tuned_scenario_text(const std::string& text, const std::string& source,
                                const Scenario& s, const std::string& controller,
                                const GainSet& gains, const std::string& comment) {
  std::vector<std::string> lines;
  std::stringstream ss(text);
  for (std::string l; std::getline(ss, l);) lines.push_back(l);
  write_gains(lines, source, controller, gains);
  for (std::string& line : lines) {
    if (key_of(line) == "name") {
      // Appended piece by piece: GCC 12 flags "\"" + std::string with a false -Wrestrict
      // (GCC bug 105329) once this is inlined.
      std::string quoted(1, '"');
      quoted += tuned_scenario_name(s.name);
      quoted += '"';
      set_value(line, quoted, false);
      break;
    }
  }
  std::string out;
  std::stringstream cs(comment);
  for (std::string l; std::getline(cs, l);) out += "# " + l + "\n";
  for (const std::string& l : lines) out += l + "\n";
  check_read_back(out, source, controller, gains);
  return out;
}

}  // namespace hyservo
