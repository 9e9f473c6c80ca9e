// One declaration per parameter. Every parameter struct of the library (plant parameters,
// simulation settings, sensors, each controller's gains) has a field table: for every field its
// scenario-file name, the member it lives in, its unit, its admissible range, its default (or
// "required") and a one-line doc. The scenario reader, the validators, the JSON writers and
// readers, the dotted-name lookup of `batch --grid` and of the tuner, `hyservo controllers` and
// the key tables of docs/scenarios.md all read these tables; nothing else lists the fields.
//
// The model is Hopsan's addInputVariable(name, description, unit, default) and control_toolbox's
// gains struct with validate().
#pragma once

#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <variant>
#include <vector>

namespace hyservo {

/// A numeric range [lo, hi] with either end open or infinite. Values must also be finite.
struct Range {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false;
  bool hi_open = false;

  static constexpr Range positive() noexcept {
    return Range{0.0, std::numeric_limits<double>::infinity(), true, false};
  }
  static constexpr Range non_negative() noexcept { return Range{0.0}; }
  static constexpr Range any() noexcept { return Range{}; }
  static constexpr Range closed(double lo, double hi) noexcept { return Range{lo, hi}; }
  static constexpr Range left_open(double lo, double hi) noexcept {
    return Range{lo, hi, true, false};
  }

  bool contains(double v) const noexcept;
  /// "> 0 V", "[0, 1] s", "(0, 1] s", ">= 0 m", "any finite number".
  std::string describe(std::string_view unit = {}) const;
};

/// How the tuner searches a gain: not at all, in log10 (a factor of 100 either way of the start),
/// or linearly in [0.05 u_sat, u_sat] (a bound in volts such as SRISE's γ1).
enum class TuneScale : std::uint8_t { none, log, up_to_u_sat };

/// What a field holds. A boolean's value is 0 or 1; a choice's is the index of its text in
/// FieldInfo::choices (a scenario file writes the text).
enum class FieldKind : std::uint8_t { real, integer, boolean, choice };

/// A field's default: a value, none (the field is required), or, in a Field<S> table,
/// kStructDefault: the struct's own member initializer, read by Field<S> when the table is built,
/// so that a default is written once, in the struct. Reads like a std::optional<double>.
class FieldDefault {
 public:
  constexpr FieldDefault(std::nullopt_t) noexcept {}  // NOLINT(google-explicit-constructor)
  constexpr FieldDefault(double v) noexcept           // NOLINT(google-explicit-constructor)
      : kind_(Kind::value), value_(v) {}
  static constexpr FieldDefault of_struct() noexcept {
    FieldDefault d(std::nullopt);
    d.kind_ = Kind::of_struct;
    return d;
  }
  constexpr bool has_value() const noexcept { return kind_ == Kind::value; }
  constexpr explicit operator bool() const noexcept { return has_value(); }
  constexpr double operator*() const noexcept { return value_; }
  constexpr double value_or(double other) const noexcept { return has_value() ? value_ : other; }
  /// kStructDefault, not yet read from the struct (only inside a Field<S> being built).
  constexpr bool of_struct_pending() const noexcept { return kind_ == Kind::of_struct; }
  constexpr std::optional<double> optional() const noexcept {
    return has_value() ? std::optional<double>(value_) : std::nullopt;
  }

 private:
  enum class Kind : std::uint8_t { required, value, of_struct };
  Kind kind_ = Kind::required;
  double value_ = 0.0;
};
/// In a Field<S> table: "optional, with the default the struct gives this member". S{} is
/// then evaluated at compile time, so S must be a literal type under every standard library (no
/// std::vector or std::string member: libc++ 14 cannot make those constexpr).
inline constexpr FieldDefault kStructDefault = FieldDefault::of_struct();

/// Everything about a field but where it lives: what every generic reader, writer and listing
/// uses.
struct FieldInfo {
  std::string_view name;       ///< key in the scenario file and in JSON, e.g. "mass_kg"
  std::string_view unit;       ///< SI unit as text, e.g. "kg", "m^3/(s*V)"; empty: dimensionless
  Range range;                 ///< admissible values
  FieldDefault default_value;  ///< none (std::nullopt): required in the file
  std::string_view doc;        ///< one line: the symbol and what it is
  TuneScale tune = TuneScale::none;  ///< controllers: whether and how `hyservo tune` moves it
  /// controllers: a gain that turns an error into volts, multiplied by the scenario's volt-gain
  /// factor when run ([controllers] volt_gains_follow_flow_gain)
  bool volt_gain = false;
  FieldKind kind = FieldKind::real;
  std::span<const std::string_view> choices{};  ///< a choice's values as written
  bool required() const noexcept { return !default_value.has_value(); }
};

/// A member that is not a number or a bool (an enum), read and written as its choice index.
template <class S>
struct FieldAccess {
  double (*get)(const S&) noexcept;
  void (*set)(S&, double) noexcept;
};

/// A field of struct S: its description and its member (a double, or an integer read as one).
/// A default given as kStructDefault becomes the value of the member in S{}.
template <class S>
struct Field {
  using Member =
      std::variant<double S::*, int S::*, long S::*, std::uint64_t S::*, bool S::*, FieldAccess<S>>;
  constexpr Field(const FieldInfo& i, Member m) : info(i), member(m) {
    if (info.default_value.of_struct_pending()) info.default_value = get(S{});
  }
  FieldInfo info;
  Member member;
  /// The member of a real field (every gain and plant parameter is one).
  double S::*real() const { return std::get<double S::*>(member); }
  /// The field's value in `s` as a number (a bool 0 or 1, a choice its index), and back.
  constexpr double get(const S& s) const noexcept {
    return std::visit(
        [&](auto m) {
          if constexpr (std::is_same_v<decltype(m), FieldAccess<S>>) {
            return m.get(s);
          } else {
            return static_cast<double>(s.*m);
          }
        },
        member);
  }
  void set(S& s, double v) const noexcept {
    std::visit(
        [&](auto m) {
          if constexpr (std::is_same_v<decltype(m), FieldAccess<S>>) {
            m.set(s, v);
          } else if constexpr (std::is_same_v<decltype(m), bool S::*>) {
            s.*m = v != 0.0;
          } else {
            s.*m = static_cast<std::remove_reference_t<decltype(s.*m)>>(v);
          }
        },
        member);
  }
};

/// The index of the field named `name`, or nullopt.
std::optional<std::size_t> field_index(std::span<const FieldInfo> fields,
                                       std::string_view name) noexcept;
/// The nearest field name within a small edit distance (for "did you mean"), or empty.
std::string nearest_name(std::string_view name, const std::vector<std::string>& candidates);
std::size_t edit_distance(std::string_view a, std::string_view b);

/// Throws std::invalid_argument "<what> <name> = <value> is out of range: expected <range>" for
/// the first value outside its field's range. `values` has one entry per field.
void validate_values(std::string_view what, std::span<const FieldInfo> fields,
                     std::span<const double> values);

/// Number formatting shared by the messages: up to 10 significant digits.
std::string format_number(double v);

/// The field infos of a typed table, in order (for the generic code that needs no member).
template <class S, std::size_t N>
std::vector<FieldInfo> field_infos(const Field<S> (&table)[N]) {
  std::vector<FieldInfo> out;
  out.reserve(N);
  for (const Field<S>& f : table) out.push_back(f.info);
  return out;
}

/// The values of `s`'s fields in table order, and back.
template <class S, std::size_t N>
std::vector<double> field_values(const S& s, const Field<S> (&table)[N]) {
  std::vector<double> v;
  v.reserve(N);
  for (const Field<S>& f : table) v.push_back(f.get(s));
  return v;
}
template <class S, std::size_t N>
S from_field_values(std::span<const double> values, const Field<S> (&table)[N], S s = S{}) {
  if (values.size() != N) throw std::invalid_argument("field values: wrong count");
  for (std::size_t i = 0; i < N; ++i) table[i].set(s, values[i]);
  return s;
}
/// The member of the real field named `name`, or nullptr (none, or not a real).
template <class S, std::size_t N>
double S::*field_member(const Field<S> (&table)[N], std::string_view name) noexcept {
  for (const Field<S>& f : table) {
    if (f.info.name == name) {
      const auto* m = std::get_if<double S::*>(&f.member);
      return m ? *m : nullptr;
    }
  }
  return nullptr;
}
/// Every field of `s` checked against its range (validate_values with this table).
template <class S, std::size_t N>
void validate_fields(std::string_view what, const S& s, const Field<S> (&table)[N]) {
  const std::vector<FieldInfo> infos = field_infos(table);
  const std::vector<double> values = field_values(s, table);
  validate_values(what, infos, values);
}

/// The range of a field as text: Range::describe, "integer in [0, 10000]" for integers, "true or
/// false", or a choice's values ("\"true\" or \"from_pressure\"").
std::string describe_range(const FieldInfo& f);
/// A value of the field as a scenario file writes it: a number, true/false, or a choice's quoted
/// text.
std::string field_text(const FieldInfo& f, double value);

/// A Markdown table of the fields (key, unit, range, default, meaning): the key tables of
/// docs/scenarios.md are these, checked by a test.
std::string fields_markdown(std::span<const FieldInfo> fields);

}  // namespace hyservo
