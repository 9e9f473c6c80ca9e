// The scenario reader's building blocks (not installed): a TOML table reader that remembers
// which keys were read, so that the rest are rejected with "did you mean", and messages that
// name file, line, column, key, value and the expected range; and the generic readers of field
// tables (fields.hpp).
#pragma once

#include <toml++/toml.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <set>
#include <span>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "hyservo/core/fields.hpp"
#include "hyservo/scenario/scenario.hpp"

namespace hyservo::detail {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr std::int64_t kMaxSeed = std::numeric_limits<std::int64_t>::max();

inline std::string fmt_number(double v) {
  return format_number(v);
}

/// The most dotted-key parts on one line of a TOML text, and in an override's key: toml++ nests a
/// table for each part and walks and frees the tree recursively (10^5 parts overflow the stack).
inline constexpr int kMaxKeyPartsOnALine = 128;
/// Refuses, with line and column, what toml++ must not read (toml_prescan.cpp): a character
/// beyond ASCII outside strings and comments, and more than 128 dotted-key parts on one line.
void check_toml_text(std::string_view text, const std::string& source_name);
/// check_toml_text(), then toml::parse(text, source_name) without toml++ 3.3's undefined
/// behaviour on some code points beyond ASCII (toml_code_points.cpp): the same table, keys,
/// strings and messages. Throws toml::parse_error, or ScenarioError for what it cannot read
/// safely.
toml::table parse_toml(std::string_view text, const std::string& source_name);
/// Parses a scenario file's text; a syntax error becomes a ScenarioError naming file, line and
/// column.
toml::table parse_document(std::string_view text, const std::string& source_name);
/// Sets the dotted key `o.key` to the TOML value `o.value`, creating tables on the way.
void apply_override(toml::table& root, const ScenarioOverride& o, const std::string& source);

/// The value of a node as written, with its TOML type, for messages.
std::string describe(const toml::node& n);

/// A numeric range with its unit, for checks and messages.
struct Bounds {
  double lo = -kInf;
  double hi = kInf;
  bool lo_open = false;  // lo excluded
  std::string_view unit;
  bool hi_open = false;  // hi excluded
  Range range() const { return Range{lo, hi, lo_open, hi_open}; }
  std::string describe() const { return range().describe(unit); }
  bool contains(double v) const { return range().contains(v); }
};

inline const Bounds kPositive{0.0, kInf, true, {}};
inline Bounds positive(const char* unit) {
  return Bounds{0.0, kInf, true, unit, false};
}
inline Bounds non_negative(const char* unit) {
  return Bounds{0.0, kInf, false, unit, false};
}

/// The bounds of a field, for the reader's messages.
inline Bounds bounds_of(const FieldInfo& f) {
  return Bounds{f.range.lo, f.range.hi, f.range.lo_open, f.unit, f.range.hi_open};
}

/// Reads one TOML table, remembering which keys were used so that the rest can be rejected.
class Reader {
 public:
  Reader(const toml::table& table, std::string path, const std::string& file)
      : table_(table), path_(std::move(path)), file_(file) {}

  std::string key_path(std::string_view key) const {
    return path_.empty() ? std::string(key) : path_ + "." + std::string(key);
  }

  [[noreturn]] void fail_at(const toml::source_region& where, std::string_view key,
                            const std::string& what) const {
    std::ostringstream os;
    os << file_;
    if (where.begin.line > 0) os << ":" << where.begin.line << ":" << where.begin.column;
    os << ": " << key_path(key) << what;
    throw ScenarioError(os.str());
  }
  [[noreturn]] void fail_table(const std::string& what) const {
    std::ostringstream os;
    os << file_;
    if (table_.source().begin.line > 0) {
      os << ":" << table_.source().begin.line << ":" << table_.source().begin.column;
    }
    os << ": " << (path_.empty() ? std::string("top level") : "[" + path_ + "]") << what;
    throw ScenarioError(os.str());
  }

  const toml::node* node(std::string_view key) {
    used_.insert(std::string(key));
    return table_.get(key);
  }

  bool has(std::string_view key) const { return table_.contains(key); }
  /// The scenario's source name: its file's path when read from a file.
  const std::string& file() const noexcept { return file_; }

  /// A required key is missing: if an unread key is spelt nearly like it, that is the likelier
  /// mistake, so report it as unknown with the suggestion.
  [[noreturn]] void fail_missing(std::string_view key, const std::string& expected) const {
    for (const auto& [k, v] : table_) {
      const std::string other(k.str());
      if (!used_.count(other) && edit_distance(other, key) <= 2) {
        fail_at(k.source(), other, ": unknown key; did you mean '" + std::string(key) + "'?");
      }
    }
    fail_table(": required key '" + std::string(key) + "' is missing" + expected);
  }

  double number(std::string_view key, const Bounds& range, std::optional<double> def = {}) {
    const toml::node* n = node(key);
    if (!n) {
      if (def) return *def;
      fail_missing(key, " (expected " + range.describe() + ")");
    }
    const std::optional<double> v = n->value<double>();
    if (!v || !(n->is_floating_point() || n->is_integer())) {
      fail_at(n->source(), key, " = " + describe(*n) + ": expected a number, " + range.describe());
    }
    if (!range.contains(*v)) {
      fail_at(n->source(), key,
              " = " + fmt_number(*v) + ": out of range, expected " + range.describe());
    }
    return *v;
  }

  int integer(std::string_view key, long lo, long hi, long def) {
    const toml::node* n = node(key);
    if (!n) return static_cast<int>(def);
    const auto v = n->value_exact<int64_t>();
    if (!v) {
      fail_at(n->source(), key, " = " + describe(*n) + ": expected an integer");
    }
    if (*v < lo || *v > hi) {
      fail_at(n->source(), key,
              " = " + std::to_string(*v) + ": out of range, expected an integer in [" +
                  std::to_string(lo) + ", " + std::to_string(hi) + "]");
    }
    return static_cast<int>(*v);
  }

  std::int64_t integer64(std::string_view key, std::int64_t lo, std::int64_t hi, std::int64_t def) {
    const toml::node* n = node(key);
    if (!n) return def;
    const auto v = n->value_exact<int64_t>();
    if (!v) fail_at(n->source(), key, " = " + describe(*n) + ": expected an integer");
    if (*v < lo || *v > hi) {
      fail_at(n->source(), key,
              " = " + std::to_string(*v) + ": out of range, expected an integer in [" +
                  std::to_string(lo) + ", " + std::to_string(hi) + "]");
    }
    return *v;
  }

  /// An integer field of a table: `def` when absent (required when there is none).
  std::int64_t integer_field(const FieldInfo& f, std::optional<double> def) {
    const toml::node* n = node(f.name);
    auto as_int = [](double v) {
      return v >= 9.2233720368547e18 ? std::numeric_limits<std::int64_t>::max()
                                     : static_cast<std::int64_t>(v);
    };
    const std::int64_t lo = as_int(f.range.lo), hi = as_int(f.range.hi);
    if (!n) {
      if (def) return as_int(*def);
      fail_missing(f.name, " (expected an integer in [" + std::to_string(lo) + ", " +
                               std::to_string(hi) + "])");
    }
    return integer64(f.name, lo, hi, 0);
  }

  /// Any field by its kind, as the number FieldInfo describes (a bool 0 or 1, a choice the
  /// index of its text): `def` when absent (required when there is none).
  double field(const FieldInfo& f, std::optional<double> def) {
    switch (f.kind) {
      case FieldKind::integer:
        return static_cast<double>(integer_field(f, def));
      case FieldKind::boolean:
        if (!def && !node(f.name)) fail_missing(f.name, " (expected true or false)");
        return boolean(f.name, def && *def != 0.0) ? 1.0 : 0.0;
      case FieldKind::choice: {
        const std::vector<std::string> allowed(f.choices.begin(), f.choices.end());
        std::optional<std::string> text;
        if (def) text = allowed.at(static_cast<std::size_t>(*def));
        const std::string v = string(f.name, text, allowed);
        return static_cast<double>(std::find(allowed.begin(), allowed.end(), v) - allowed.begin());
      }
      case FieldKind::real:
        break;
    }
    return number(f.name, bounds_of(f), def);
  }

  bool boolean(std::string_view key, bool def) {
    const toml::node* n = node(key);
    if (!n) return def;
    const auto v = n->value_exact<bool>();
    if (!v) fail_at(n->source(), key, " = " + describe(*n) + ": expected true or false");
    return *v;
  }

  std::string string(std::string_view key, std::optional<std::string> def,
                     const std::vector<std::string>& allowed = {}) {
    const toml::node* n = node(key);
    if (!n) {
      if (def) return *def;
      fail_missing(key, "");
    }
    const auto v = n->value_exact<std::string>();
    if (!v) fail_at(n->source(), key, " = " + describe(*n) + ": expected a string");
    if (!allowed.empty() && std::find(allowed.begin(), allowed.end(), *v) == allowed.end()) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + ("\"" + a + "\"");
      fail_at(n->source(), key, " = \"" + *v + "\": expected one of " + list);
    }
    return *v;
  }

  /// An array of strings, each one of `allowed`, without repeats; empty when the key is absent.
  std::vector<std::string> strings(std::string_view key, const std::vector<std::string>& allowed) {
    const toml::node* n = node(key);
    if (!n) return {};
    const toml::array* a = n->as_array();
    std::string list;
    for (const auto& s : allowed) list += (list.empty() ? "" : ", ") + ("\"" + s + "\"");
    if (!a) fail_at(n->source(), key, " = " + describe(*n) + ": expected an array of " + list);
    std::vector<std::string> out;
    for (const toml::node& e : *a) {
      const auto v = e.value_exact<std::string>();
      if (!v || std::find(allowed.begin(), allowed.end(), *v) == allowed.end() ||
          std::find(out.begin(), out.end(), *v) != out.end()) {
        fail_at(e.source(), key,
                ": element " + describe(e) + ": expected each of " + list + " at most once");
      }
      out.push_back(*v);
    }
    return out;
  }

  const toml::table* table(std::string_view key, bool required) {
    const toml::node* n = node(key);
    if (!n) {
      if (required) fail_table(": required table [" + key_path(key) + "] is missing");
      return nullptr;
    }
    if (!n->is_table()) fail_at(n->source(), key, ": expected a table");
    return n->as_table();
  }

  /// Rejects every key that was not read, suggesting the nearest known one.
  void finish(const std::vector<std::string>& also_known = {}) const {
    for (const auto& [k, v] : table_) {
      const std::string key(k.str());
      if (used_.count(key)) continue;
      std::string best;
      std::size_t best_d = 1000;
      std::vector<std::string> known(used_.begin(), used_.end());
      known.insert(known.end(), also_known.begin(), also_known.end());
      for (const auto& cand : known) {
        const std::size_t d = edit_distance(key, cand);
        if (d < best_d) {
          best_d = d;
          best = cand;
        }
      }
      // A key written without its unit (mass for mass_kg) is as likely as a typo.
      for (const auto& cand : known) {
        if (best_d > 2 && cand.size() > key.size() + 1 && cand.rfind(key + "_", 0) == 0) {
          best = cand;
          best_d = 0;
        }
      }
      std::string hint;
      if (!best.empty() && best_d <= std::max<std::size_t>(2, key.size() / 3)) {
        hint = "; did you mean '" + best + "'?";
      }
      fail_at(k.source(), key, ": unknown key" + hint);
    }
  }

 private:
  const toml::table& table_;
  std::string path_;
  const std::string& file_;
  std::set<std::string> used_;
};

/// Reads the fields of a table into `values` (one per field, in table order): a missing
/// optional key keeps its current value when `keep_current` (a [nominal] table over the
/// plant's values), else takes its default; a missing required key is an error unless
/// `keep_current`. Integer fields must be written as integers.
void read_fields(Reader& r, std::span<const FieldInfo> fields, std::vector<double>& values,
                 bool keep_current);

/// The same into a struct through its typed table (integer members read as integers).
template <class S, std::size_t N>
void read_struct(Reader& r, S& s, const Field<S> (&table)[N], bool keep_current) {
  for (const Field<S>& f : table) {
    const std::optional<double> def =
        keep_current ? std::optional<double>(f.get(s)) : f.info.default_value.optional();
    f.set(s, r.field(f.info, def));
  }
}

}  // namespace hyservo::detail

namespace hyservo {
struct PlantSpec;
}
namespace hyservo::detail {
// The tables that are not a flat field list (scenario_tables.cpp).
Trajectory read_trajectory(Reader& r);  // trajectory_table.cpp
DisturbanceComponent read_disturbance(Reader& r);
/// A [[disturbance]] of type "file" or "samples" (trajectory_table.cpp).
SampledForceDisturbance read_force_file(Reader& r);
SampledForceDisturbance read_force_samples(Reader& r);
Interval read_interval(Reader& r, std::string_view key, const Bounds& range);
/// An array of numbers, each in `range` (exactly `size` of them when given).
std::vector<double> read_numbers(Reader& r, std::string_view key, const Bounds& range,
                                 std::optional<std::size_t> size);
UncertaintySet read_uncertainty(const toml::table& t, const Scenario& s, const std::string& file);
/// [plant] or [nominal]: the shared plant keys (keep_current: missing keys keep their values).
void read_plant_values(Reader& r, PlantParameters& p, bool keep_current);
/// [plant.spool], [plant.friction], [plant.end_stops] (each optional) into `o`; refused for a
/// model without make_actuated.
void read_actuator_options(Reader& plant, const std::string& file, const PlantSpec& model,
                           ActuatorOptions& o);
/// [controllers.<name>]: the spec's fields, the volt gains scaled, then the spec's own rules.
ControllerSetup read_controller(Reader& g, const ControllerSpec& spec,
                                const ControllerContext& context, double volt_gain_scale);
}  // namespace hyservo::detail
