#include "hyservo/core/fields.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace hyservo {

std::string format_number(double v) {
  std::ostringstream os;
  os.precision(10);
  os << v;
  return os.str();
}

bool Range::contains(double v) const noexcept {
  return std::isfinite(v) && (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
}

std::string Range::describe(std::string_view unit) const {
  const bool has_lo = std::isfinite(lo), has_hi = std::isfinite(hi);
  std::string s;
  if (has_lo && has_hi) {
    s = std::string(lo_open ? "(" : "[") + format_number(lo) + ", " + format_number(hi) +
        (hi_open ? ")" : "]");
  } else if (has_lo) {
    s = std::string(lo_open ? "> " : ">= ") + format_number(lo);
  } else if (has_hi) {
    s = std::string(hi_open ? "< " : "<= ") + format_number(hi);
  } else {
    s = "any finite number";
  }
  if (!unit.empty()) s.append(" ").append(unit);
  return s;
}

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t subst = prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1);
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, subst});
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

std::string nearest_name(std::string_view name, const std::vector<std::string>& candidates) {
  std::string best;
  std::size_t best_d = std::string::npos;
  for (const std::string& c : candidates) {
    const std::size_t d = edit_distance(name, c);
    if (d < best_d) {
      best_d = d;
      best = c;
    }
  }
  if (!best.empty() && best_d <= std::max<std::size_t>(2, name.size() / 3)) return best;
  return {};
}

std::optional<std::size_t> field_index(std::span<const FieldInfo> fields,
                                       std::string_view name) noexcept {
  for (std::size_t i = 0; i < fields.size(); ++i) {
    if (fields[i].name == name) return i;
  }
  return std::nullopt;
}

void validate_values(std::string_view what, std::span<const FieldInfo> fields,
                     std::span<const double> values) {
  if (values.size() != fields.size()) {
    throw std::invalid_argument(std::string(what) + ": " + std::to_string(values.size()) +
                                " values for " + std::to_string(fields.size()) + " fields");
  }
  for (std::size_t i = 0; i < fields.size(); ++i) {
    const FieldInfo& f = fields[i];
    if (!f.range.contains(values[i])) {
      throw std::invalid_argument(std::string(what) + " " + std::string(f.name) + " = " +
                                  format_number(values[i]) + " is out of range: expected " +
                                  f.range.describe(f.unit));
    }
  }
}

namespace {
// A table cell: '|' would end it.
std::string cell_text(std::string_view s) {
  std::string out;
  for (const char c : s) {
    if (c == '|') out += '\\';
    out += c;
  }
  return out;
}
}  // namespace

std::string field_text(const FieldInfo& f, double value) {
  if (f.kind == FieldKind::boolean) return value != 0.0 ? "true" : "false";
  if (f.kind == FieldKind::choice) {
    const auto i = static_cast<std::size_t>(value);
    if (i >= f.choices.size()) return format_number(value);
    std::string out(1, '"');
    out.append(f.choices[i]).push_back('"');
    return out;
  }
  return format_number(value);
}

std::string describe_range(const FieldInfo& f) {
  if (f.kind == FieldKind::boolean) return "true or false";
  if (f.kind == FieldKind::choice) {
    std::string out;
    for (std::size_t i = 0; i < f.choices.size(); ++i) {
      out += (i == 0 ? "" : i + 1 == f.choices.size() ? " or " : ", ");
      out += field_text(f, static_cast<double>(i));
    }
    return out;
  }
  if (f.kind != FieldKind::integer) return f.range.describe();
  auto as_int = [](double v) {
    return v >= 9.2233720368547e18 ? std::string("9223372036854775807")
                                   : std::to_string(static_cast<long long>(v));
  };
  const bool lo = std::isfinite(f.range.lo), hi = std::isfinite(f.range.hi);
  if (lo && hi) return "integer in [" + as_int(f.range.lo) + ", " + as_int(f.range.hi) + "]";
  if (lo) return "integer >= " + as_int(f.range.lo);
  return "integer";
}

std::string fields_markdown(std::span<const FieldInfo> fields) {
  std::string out = "| key | unit | range | default | meaning |\n|---|---|---|---|---|\n";
  for (const FieldInfo& f : fields) {
    out.append("| `").append(f.name).append("` | ");
    out.append(f.unit.empty() ? std::string("-") : std::string(f.unit)).append(" | ");
    out.append(describe_range(f)).append(" | ");
    out.append(f.default_value ? field_text(f, *f.default_value) : std::string("required"));
    out.append(" | ").append(cell_text(f.doc)).append(" |\n");
  }
  return out;
}

}  // namespace hyservo
