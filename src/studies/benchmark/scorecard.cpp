// The benchmark's scorecard: the headline numbers of every step for every controller
// (benchmark.hpp).
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "hyservo/studies/benchmark.hpp"

namespace hyservo {
namespace {

using nlohmann::json;

// The number at a dotted path inside `entry`, or nullopt.
std::optional<double> number_at(const json& entry, const std::string& path) {
  const json* node = &entry;
  std::stringstream parts(path);
  for (std::string part; std::getline(parts, part, '.');) {
    if (node->is_array()) {  // an index: variants.3
      std::size_t i = 0;
      const auto [end, ec] = std::from_chars(part.data(), part.data() + part.size(), i);
      if (ec != std::errc() || end != part.data() + part.size() || i >= node->size())
        return std::nullopt;
      node = &(*node)[i];
      continue;
    }
    if (!node->is_object() || !node->contains(part)) return std::nullopt;
    node = &(*node)[part];
  }
  if (!node->is_number()) return std::nullopt;
  return node->get<double>();
}

std::string cell_text(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

}  // namespace

json benchmark_scorecard(const BenchmarkSuite& suite, const std::vector<std::string>& controllers,
                         const json& results) {
  json scores = json::array();
  json table = json::object();
  json stopped = json::object();  // {controller: [steps whose run stopped]}
  json not_run = json::object();  // {controller: [steps that do not run it]}
  for (const std::string& c : controllers) table[c] = json::object();
  for (const BenchmarkStep& step : suite.steps) {
    for (const BenchmarkScore& sc : step.scores) {
      scores.push_back({{"name", sc.name},
                        {"step", step.name},
                        {"value", sc.value},
                        {"scale", sc.scale},
                        {"unit", sc.unit},
                        {"better", sc.lower_is_better ? "lower" : "higher"},
                        {"doc", sc.doc}});
      for (const std::string& c : controllers) {
        std::optional<double> v;
        if (results.contains(step.name)) {
          const json& entries = results[step.name]["controllers"];
          if (!entries.contains(c)) {
            json& steps = not_run[c];
            if (std::find(steps.begin(), steps.end(), step.name) == steps.end())
              steps.push_back(step.name);
          } else {
            // A run that stopped (it left the plant's envelope) has numbers up to the stop only:
            // no score, and said so.
            const json& completed = entries[c].value("completed", json(true));
            if (completed.is_boolean() && !completed.get<bool>()) {
              json& steps = stopped[c];
              if (std::find(steps.begin(), steps.end(), step.name) == steps.end())
                steps.push_back(step.name);
            } else {
              v = number_at(entries[c], sc.value);
            }
          }
        }
        table[c][sc.name] = v && std::isfinite(*v * sc.scale) ? json(*v * sc.scale) : json(nullptr);
      }
    }
  }
  return {{"suite", suite.name},
          {"description", suite.description},
          {"controllers", controllers},
          {"scores", scores},
          {"table", table},
          {"stopped", stopped},
          {"not_run", not_run}};
}

std::string scorecard_markdown(const json& card) {
  std::ostringstream md;
  md << "# Scorecard: " << card.value("suite", "") << "\n\n";
  if (!card.value("description", "").empty())
    md << card["description"].get<std::string>() << "\n\n";
  const json& scores = card["scores"];
  md << "| controller |";
  for (const json& s : scores) {
    md << " " << s["name"].get<std::string>();
    if (!s["unit"].get<std::string>().empty()) md << " [" << s["unit"].get<std::string>() << "]";
    md << " |";
  }
  md << "\n|---|";
  for (std::size_t i = 0; i < scores.size(); ++i) md << "---:|";
  md << "\n";
  for (const json& c : card["controllers"]) {
    const std::string name = c.get<std::string>();
    md << "| " << name << " |";
    for (const json& s : scores) {
      const json& v = card["table"][name][s["name"].get<std::string>()];
      // The best of the column in bold.
      bool best = v.is_number();
      for (const json& other : card["controllers"]) {
        const json& w = card["table"][other.get<std::string>()][s["name"].get<std::string>()];
        if (best && w.is_number()) {
          best = s["better"] == "lower" ? v.get<double>() <= w.get<double>()
                                        : v.get<double>() >= w.get<double>();
        }
      }
      auto listed = [&](const char* what) {
        const json& steps = card.value(what, json::object()).value(name, json::array());
        return std::find(steps.begin(), steps.end(), s["step"]) != steps.end();
      };
      const std::string text = v.is_number()       ? cell_text(v.get<double>())
                               : listed("not_run") ? "–"
                               : listed("stopped") ? "stopped"
                                                   : "n/a";
      md << " [" << (best ? "**" + text + "**" : text) << "](steps/" << s["step"].get<std::string>()
         << "/) |";
    }
    md << "\n";
  }
  md << "\nBold: the best of the column; –: the step does not run the controller; stopped: its "
        "run stopped (the step's summary.json says why); n/a: the step gives no such number (a "
        "gain margin where the phase never crosses -180°). Each cell links to the step that "
        "produced it.\n\n";
  for (const json& s : scores) {
    md << "- **" << s["name"].get<std::string>() << "** (step `" << s["step"].get<std::string>()
       << "`, " << s["better"].get<std::string>() << " is better; `"
       << s["value"].get<std::string>() << "`";
    if (s["scale"].get<double>() != 1.0) md << " × " << cell_text(s["scale"].get<double>());
    md << ")";
    if (!s["doc"].get<std::string>().empty()) md << ": " << s["doc"].get<std::string>();
    md << "\n";
  }
  return md.str();
}

}  // namespace hyservo
