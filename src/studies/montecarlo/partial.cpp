// A Monte Carlo shard's partial result (partial-I-of-N.json): written element by element and
// read back element by element, so that neither side holds the whole document as JSON values
// (≈ 6 kB a run as nlohmann::json against ≈ 0.8 kB of text; a shard of 250 000 samples × 3
// controllers would need ≈ 4.5 GB of them).
#include <cmath>
#include <filesystem>
#include <istream>
#include <memory>
#include <optional>
#include <ostream>
#include <stdexcept>

#include "core/input_file.hpp"
#include "hyservo/io/json_input.hpp"
#include "hyservo/io/output.hpp"
#include "hyservo/studies/montecarlo.hpp"
#include "run.hpp"

namespace hyservo {

using nlohmann::json;

namespace detail {

json draw_json(const SampleDraw& d) {
  return json{{"index", d.index},
              {"truth", plant_json(d.truth)},
              {"theta", theta_json(d.theta)},
              {"amplitude_scale", d.amplitude_scale},
              {"frequency_scale", d.frequency_scale},
              {"start_shift_s", d.start_shift_s},
              {"noise_seed", d.noise_seed}};
}

}  // namespace detail

namespace {

json run_json(const SampleRun& r) {
  return json{{"sample", r.sample},
              {"controller", r.controller},
              {"completed", r.completed},
              {"failure", r.failure},
              {"metrics", metrics_json(r.metrics)}};
}

}  // namespace

json partial_json(const MonteCarloRows& rows) {
  json j;
  j["format"] = "hyservo-montecarlo-partial-1";
  j["study"] = rows.header;
  j["shard"] = shard_json(rows.shard);
  json draws = json::array();
  for (const SampleDraw& d : rows.draws) draws.push_back(detail::draw_json(d));
  j["draws"] = draws;
  json runs = json::array();
  for (const SampleRun& r : rows.runs) runs.push_back(run_json(r));
  j["runs"] = runs;
  return j;
}

// The text of partial_json(rows).dump(): its keys in their sorted order, each draw and run
// dumped on its own (compact output does not depend on where a value sits).
void write_partial_json(std::ostream& out, const MonteCarloRows& rows) {
  auto elements = [&out](const auto& items, auto to_json) {
    out << '[';
    bool first = true;
    for (const auto& item : items) {
      if (!first) out << ',';
      first = false;
      out << to_json(item).dump();
    }
    out << ']';
  };
  out << R"({"draws":)";
  elements(rows.draws, detail::draw_json);
  out << R"(,"format":"hyservo-montecarlo-partial-1","runs":)";
  elements(rows.runs, run_json);
  out << R"(,"shard":)" << shard_json(rows.shard).dump() << R"(,"study":)" << rows.header.dump()
      << '}';
}

namespace {

// A field of the partial's JSON, present and of the type expected, or a message naming it.
const json& field(const json& j, const char* key, const char* name, json::value_t type) {
  if (!j.is_object() || !j.contains(key)) {
    throw std::invalid_argument(std::string(name) + ": missing");
  }
  const json& v = j.at(key);
  if (v.type() != type) throw std::invalid_argument(std::string(name) + ": of the wrong type");
  return v;
}

long integer(const json& j, const char* key, const char* name, long min) {
  if (!j.is_object() || !j.contains(key)) {
    throw std::invalid_argument(std::string(name) + ": missing");
  }
  const json& v = j.at(key);
  if (!v.is_number_integer() || v.get<long long>() < min) {
    throw std::invalid_argument(std::string(name) + " = " + v.dump() +
                                ": expected an integer >= " + std::to_string(min));
  }
  return v.get<long>();
}

// A 64-bit unsigned integer (an index, a seed, a digest) as written, or a message naming it: a
// number that is not one (2.5, −1, 1e30) is refused, never converted.
std::uint64_t unsigned_integer(const json& j, const char* key, const std::string& name) {
  if (!j.is_object() || !j.contains(key)) throw std::invalid_argument(name + ": missing");
  const json& v = j.at(key);
  if (!v.is_number_unsigned() && !(v.is_number_integer() && v.get<long long>() >= 0)) {
    throw std::invalid_argument(name + " = " + v.dump() +
                                ": expected an integer in [0, 18446744073709551615]");
  }
  return v.get<std::uint64_t>();
}

// What a run can have measured: finite, non-negative, max >= rms, shares in [0, 1].
void check_metrics(const SampleRun& r) {
  const std::string where = "the run of " + r.controller + " on sample " + std::to_string(r.sample);
  const Metrics& m = r.metrics;
  for (const MetricInfo& info : kMetrics) {
    const std::optional<double> v = metric_value(m, info);
    if (v && (!std::isfinite(*v) || *v < 0.0)) {
      throw std::invalid_argument(where + ": " + std::string(info.name) + " = " +
                                  std::to_string(*v) + ": not a value a run gives");
    }
  }
  auto share = [&](const char* name, std::optional<double> v) {
    if (v && *v > 1.0) {
      throw std::invalid_argument(where + ": " + name + " = " + std::to_string(*v) +
                                  " is beyond 1");
    }
  };
  share("saturated_fraction", m.saturated_fraction);
  share("saturated_fraction_disturbance", m.saturated_fraction_disturbance);
  share("saturated_fraction_before_disturbance", m.saturated_fraction_before_disturbance);
  if (m.rms_error_m > m.max_abs_error_m || m.max_abs_u_V > m.max_abs_u_cmd_V) {
    throw std::invalid_argument(where +
                                ": inconsistent metrics (rms above max, or the applied "
                                "input above the command)");
  }
}

SampleDraw draw_from_json(const json& d) {
  SampleDraw x;
  x.index = unsigned_integer(d, "index", "a draw's index");
  x.truth = plant_from_json(d.at("truth"));
  const json& t = d.at("theta");
  x.theta = Theta{t.at("theta1_V_s3_per_m").get<double>(), t.at("theta2_V_s_per_m").get<double>(),
                  t.at("theta3_V_s2_per_m").get<double>()};
  x.amplitude_scale = d.at("amplitude_scale").get<double>();
  x.frequency_scale = d.at("frequency_scale").get<double>();
  x.start_shift_s = d.at("start_shift_s").get<double>();
  x.noise_seed = unsigned_integer(d, "noise_seed", "a draw's noise_seed");
  return x;
}

SampleRun run_from_json(const json& r) {
  SampleRun x;
  x.sample = unsigned_integer(r, "sample", "a run's sample");
  x.controller = r.at("controller").get<std::string>();
  x.completed = r.at("completed").get<bool>();
  x.failure = r.at("failure").get<std::string>();
  try {
    x.metrics = metrics_from_json(r.at("metrics"));
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument("the run of " + x.controller + " on sample " +
                                std::to_string(x.sample) + ": metrics." + e.what());
  }
  check_metrics(x);
  return x;
}

// A partial's rows as its draws and runs are met (while it is parsed, or from a whole document),
// then its header checked. The first draw and the first run that do not convert are kept and
// reported after the header's checks, the draw's first, so both ways of reading give the same
// message whatever order the members come in.
class PartialRows {
 public:
  void add(bool is_draw, const json& element) {
    std::optional<std::string>& error = is_draw ? draw_error_ : run_error_;
    if (error) return;
    try {
      if (is_draw) {
        rows_.draws.push_back(draw_from_json(element));
      } else {
        rows_.runs.push_back(run_from_json(element));
      }
    } catch (const json::exception& e) {
      error = std::string("malformed partial result: ") + e.what();
    } catch (const std::invalid_argument& e) {
      error = e.what();
    }
  }

  // draws or runs met again (a key given twice): what came before is dropped, as a document
  // keeps the last value of a key.
  void restart(bool is_draw) {
    if (is_draw) {
      rows_.draws.clear();
      draw_error_.reset();
    } else {
      rows_.runs.clear();
      run_error_.reset();
    }
  }

  // `j`: the document, with the draws and runs already added taken out of it.
  MonteCarloRows finish(const json& j) {
    if (j.value("format", std::string()) != "hyservo-montecarlo-partial-1") {
      throw std::invalid_argument(
          "not a partial result of `hyservo montecarlo --shard` (format is not "
          "hyservo-montecarlo-partial-1)");
    }
    rows_.header = field(j, "study", "study", json::value_t::object);
    const long samples = integer(rows_.header, "samples", "study.samples", 1);
    (void)unsigned_integer(rows_.header, "seed", "study.seed");
    (void)unsigned_integer(rows_.header, "digest", "study.digest");
    for (const json& c :
         field(rows_.header, "controllers", "study.controllers", json::value_t::array)) {
      if (!c.is_string()) throw std::invalid_argument("study.controllers: not a list of names");
    }
    const json& shard = field(j, "shard", "shard", json::value_t::object);
    rows_.shard =
        Shard{integer(shard, "index", "shard.index", 1), integer(shard, "count", "shard.count", 1)};
    if (rows_.shard.index > rows_.shard.count || rows_.shard.count > samples) {
      throw std::invalid_argument("shard " + std::to_string(rows_.shard.index) + "/" +
                                  std::to_string(rows_.shard.count) + " of a study of " +
                                  std::to_string(samples) +
                                  " samples: expected 1 <= index <= count <= samples");
    }
    for (const json& d : j.at("draws")) add(true, d);
    for (const json& r : j.at("runs")) add(false, r);
    if (draw_error_) throw std::invalid_argument(*draw_error_);
    if (run_error_) throw std::invalid_argument(*run_error_);
    return std::move(rows_);
  }

 private:
  MonteCarloRows rows_;
  std::optional<std::string> draw_error_, run_error_;
};

template <class Read>
MonteCarloRows with_source(const std::string& source, Read read) {
  try {
    return read();
  } catch (const json::parse_error&) {
    throw;  // not JSON at all: the caller says so
  } catch (const json::exception& e) {
    throw std::invalid_argument(source + ": malformed partial result: " + e.what());
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(source + ": " + e.what());
  }
}

}  // namespace

MonteCarloRows rows_from_partial(const json& j, const std::string& source) {
  return with_source(source, [&j] { return PartialRows().finish(j); });
}

namespace {

// read_partial() on any input nlohmann::json::parse takes (a text, a stream).
template <class Input>
MonteCarloRows read_partial_from(Input&& input, const std::string& source) {
  return with_source(source, [&input] {
    PartialRows rows;
    using Event = json::parse_event_t;
    std::string top_key;   // the key of the top-level member being parsed
    bool in_list = false;  // that member is an array (draws and runs are)
    const json::parser_callback_t take = [&](int depth, Event event, json& parsed) {
      check_json_depth(depth);  // as parse_json_input() for a whole text
      if (depth == 1 && event == Event::key) {
        top_key = parsed.get<std::string>();
        if (top_key == "draws" || top_key == "runs") rows.restart(top_key == "draws");
      }
      if (depth == 1 && (event == Event::array_start || event == Event::object_start)) {
        in_list = event == Event::array_start;
      }
      // An element of draws or runs, whole (an object, an array or a value): converted in the
      // document's order and not kept in it.
      const bool element_done =
          event == Event::object_end || event == Event::array_end || event == Event::value;
      if (depth == 2 && element_done && in_list && (top_key == "draws" || top_key == "runs")) {
        rows.add(top_key == "draws", parsed);
        return false;
      }
      return true;
    };
    return rows.finish(json::parse(std::forward<Input>(input), take));
  });
}

}  // namespace

MonteCarloRows read_partial(std::string_view text, const std::string& source) {
  return read_partial_from(text, source);
}

MonteCarloRows read_partial(std::istream& in, const std::string& source) {
  return read_partial_from(in, source);
}

MonteCarloRows read_partial_file(const std::filesystem::path& path, std::uintmax_t limit) {
  const std::string source = path.string();
  std::string why;
  const std::unique_ptr<detail::CappedFileBuffer> buffer =
      detail::CappedFileBuffer::open(path, limit, "partial result", "cannot open the file", why);
  if (!buffer) throw std::invalid_argument(source + ": " + why);
  std::istream in(buffer.get());
  try {
    return read_partial(in, source);
  } catch (const json::parse_error&) {
    if (buffer->capped()) throw std::invalid_argument(source + ": " + detail::larger_than(limit));
    if (buffer->interrupted()) {
      throw std::invalid_argument(source + ": interrupted while waiting for its contents");
    }
    throw;
  }
}

}  // namespace hyservo
