// A benchmark suite file read into its steps (benchmark.hpp), with the scenario reader's messages.
#include <fstream>
#include <set>
#include <sstream>

#include "hyservo/scenario/scenario.hpp"
#include "hyservo/studies/batch.hpp"
#include "hyservo/studies/benchmark.hpp"
#include "scenario/toml_reader.hpp"

namespace hyservo {
namespace {

constexpr const char* kTunedPrefix = "tuned:";

std::optional<BenchmarkStepKind> step_kind(const std::string& k) {
  if (k == "run") return BenchmarkStepKind::run;
  if (k == "batch") return BenchmarkStepKind::batch;
  if (k == "montecarlo") return BenchmarkStepKind::montecarlo;
  if (k == "tune") return BenchmarkStepKind::tune;
  if (k == "freqresp") return BenchmarkStepKind::freqresp;
  return std::nullopt;
}

const char* kind_name(BenchmarkStepKind k) {
  switch (k) {
    case BenchmarkStepKind::batch:
      return "batch";
    case BenchmarkStepKind::montecarlo:
      return "montecarlo";
    case BenchmarkStepKind::tune:
      return "tune";
    case BenchmarkStepKind::freqresp:
      return "freqresp";
    case BenchmarkStepKind::run:
      break;
  }
  return "run";
}

// A step or score name: a file name and a column title, so letters, digits, '-' and '_'.
void check_name(detail::Reader& r, const std::string& name) {
  const bool ok = !name.empty() && name.find_first_not_of(
                                       "abcdefghijklmnopqrstuvwxyz"
                                       "ABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                       "0123456789-_") == std::string::npos;
  if (!ok) {
    r.fail_at(r.node("name")->source(), "name",
              " = \"" + name + "\": expected letters, digits, '-' and '_' only");
  }
}

// An array of strings (`form` says what each is), each passed to `check`, which throws what is
// wrong with it; empty when the key is absent.
template <class Check>
std::vector<std::string> checked_strings(detail::Reader& r, std::string_view key,
                                         const std::string& form, Check check) {
  std::vector<std::string> out;
  const toml::node* n = r.node(key);
  if (!n) return out;
  const toml::array* a = n->as_array();
  if (!a) r.fail_at(n->source(), key, ": expected an array of " + form + " strings");
  for (const toml::node& e : *a) {
    const auto v = e.value_exact<std::string>();
    if (!v)
      r.fail_at(e.source(), key, ": expected " + form + " strings, got " + detail::describe(e));
    try {
      check(*v);
    } catch (const std::exception& ex) {
      r.fail_at(e.source(), key, ": \"" + *v + "\": " + ex.what());
    }
    out.push_back(*v);
  }
  return out;
}

BenchmarkScore read_score(const toml::table& t, const std::string& path, const std::string& file) {
  detail::Reader r(t, path, file);
  BenchmarkScore s;
  s.name = r.string("name", std::nullopt);
  check_name(r, s.name);
  s.value = r.string("value", std::nullopt);
  s.scale = r.number("scale", detail::kPositive, 1.0);
  s.unit = r.string("unit", std::string());
  s.lower_is_better = r.string("better", std::string("lower"), {"lower", "higher"}) == "lower";
  s.doc = r.string("doc", std::string());
  r.finish();
  return s;
}

BenchmarkStep read_step(const toml::table& t, const std::string& path, const std::string& file,
                        const std::vector<BenchmarkStep>& before,
                        const std::vector<std::string>& suite_controllers) {
  detail::Reader r(t, path, file);
  BenchmarkStep s;
  s.name = r.string("name", std::nullopt);
  check_name(r, s.name);
  for (const BenchmarkStep& b : before) {
    if (b.name == s.name)
      r.fail_at(r.node("name")->source(), "name",
                " = \"" + s.name + "\": a second step of that name");
  }
  s.kind = *step_kind(
      r.string("kind", std::nullopt, {"run", "batch", "montecarlo", "tune", "freqresp"}));
  s.scenario = r.string("scenario", std::nullopt);
  if (s.scenario.rfind(kTunedPrefix, 0) == 0) {
    const std::string from = s.scenario.substr(std::string(kTunedPrefix).size());
    bool found = false;
    for (const BenchmarkStep& b : before)
      found |= b.name == from && b.kind == BenchmarkStepKind::tune;
    if (!found) {
      r.fail_at(r.node("scenario")->source(), "scenario",
                " = \"" + s.scenario + "\": no tune step of that name before this one");
    }
  }
  s.set = checked_strings(r, "set", "\"key=value\"",
                          [](const std::string& v) { (void)parse_override(v); });
  if (s.kind == BenchmarkStepKind::batch) {
    const toml::node* n = r.node("grid");
    if (!n || !n->as_array() || n->as_array()->empty()) {
      r.fail_table(": a batch step needs grid = [\"KEY=V1,V2\", ...] (as --grid)");
    }
    std::vector<GridAxis> axes;
    s.grid = checked_strings(r, "grid", "\"KEY=V1,V2\"", [&axes](const std::string& v) {
      axes.push_back(parse_grid_axis(v));
      check_grid(axes);
    });
  }
  s.controllers = r.strings("controllers", suite_controllers);
  if (r.has("controllers") && s.controllers.empty()) {
    r.fail_at(r.node("controllers")->source(), "controllers",
              ": empty; leave the key out for every controller of the suite");
  }
  if (s.kind == BenchmarkStepKind::run) s.series_every = r.integer("series_every", 0, 1000000, 0);
  const bool study = s.kind == BenchmarkStepKind::montecarlo || s.kind == BenchmarkStepKind::tune;
  if (study) {
    s.samples = r.integer64("samples", s.kind == BenchmarkStepKind::montecarlo ? 1 : 0, 100000000,
                            s.kind == BenchmarkStepKind::montecarlo ? 100 : 0);
    s.seed = static_cast<std::uint64_t>(r.integer64("seed", 0, detail::kMaxSeed, 1));
  }
  if (s.kind == BenchmarkStepKind::tune) {
    s.objective = r.string("objective", std::string("max"), {"max", "rms"});
    s.max_evaluations = r.integer("max_evaluations", 1, 100000, 300);
    s.max_variation_per_u_sat = r.number("max_variation_per_u_sat", detail::kPositive, 20.0);
    s.lambda_report_only = r.boolean("lambda_report_only", false);
    s.allow_saturation = r.boolean("allow_saturation", false);
  }
  if (const toml::node* n = r.node("score")) {
    const toml::array* a = n->as_array();
    if (!a) r.fail_at(n->source(), "score", ": expected [[" + path + ".score]] tables");
    for (std::size_t i = 0; i < a->size(); ++i) {
      const toml::table* st = (*a)[i].as_table();
      if (!st) r.fail_at((*a)[i].source(), "score", ": expected a table");
      s.scores.push_back(read_score(*st, path + ".score[" + std::to_string(i) + "]", file));
    }
  }
  r.finish();
  return s;
}

}  // namespace

nlohmann::json BenchmarkStep::declaration() const {
  nlohmann::json j = {{"name", name},
                      {"kind", kind_name(kind)},
                      {"scenario", scenario},
                      {"set", set},
                      {"grid", grid},
                      {"controllers", controllers},
                      {"series_every", series_every},
                      {"samples", samples},
                      {"seed", seed},
                      {"objective", objective},
                      {"max_evaluations", max_evaluations},
                      {"max_variation_per_u_sat", max_variation_per_u_sat},
                      {"lambda_report_only", lambda_report_only},
                      {"allow_saturation", allow_saturation}};
  return j;
}

BenchmarkSuite parse_benchmark_suite(const std::string& text, const std::string& source,
                                     const std::filesystem::path& folder) {
  const toml::table root = detail::parse_document(text, source);
  detail::Reader r(root, "", source);
  BenchmarkSuite suite;
  suite.source = source;
  suite.folder = folder;
  suite.name = r.string("name", std::nullopt);
  suite.description = r.string("description", std::string());
  const toml::node* c = r.node("controllers");
  const toml::array* ca = c ? c->as_array() : nullptr;
  if (!ca || ca->empty()) {
    r.fail_table(": 'controllers' must be a non-empty array of controller names");
  }
  for (const toml::node& e : *ca) {
    const auto v = e.value_exact<std::string>();
    if (!v || std::find(suite.controllers.begin(), suite.controllers.end(), *v) !=
                  suite.controllers.end()) {
      r.fail_at(e.source(), "controllers",
                ": element " + detail::describe(e) + ": expected controller names, each once");
    }
    suite.controllers.push_back(*v);
  }
  const toml::node* st = r.node("step");
  const toml::array* sa = st ? st->as_array() : nullptr;
  if (!sa || sa->empty()) r.fail_table(": a suite needs at least one [[step]]");
  std::set<std::string> scores;
  for (std::size_t i = 0; i < sa->size(); ++i) {
    const toml::table* t = (*sa)[i].as_table();
    if (!t) r.fail_at((*sa)[i].source(), "step", ": expected [[step]] tables");
    BenchmarkStep step =
        read_step(*t, "step[" + std::to_string(i) + "]", source, suite.steps, suite.controllers);
    for (const BenchmarkScore& sc : step.scores) {
      if (!scores.insert(sc.name).second) {
        r.fail_at(t->source(), "step[" + std::to_string(i) + "]",
                  ": score '" + sc.name + "' is declared by an earlier step too");
      }
    }
    suite.steps.push_back(std::move(step));
  }
  r.finish();
  return suite;
}

BenchmarkSuite load_benchmark_suite(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw ScenarioError(path.string() + ": cannot read the suite file");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_benchmark_suite(text.str(), path.string(), path.parent_path());
}

}  // namespace hyservo
