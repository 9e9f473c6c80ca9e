#include "toml_reader.hpp"

namespace hyservo::detail {

/// The value of a node as written, with its TOML type, for messages.
std::string describe(const toml::node& n) {
  if (auto v = n.value_exact<std::string>()) return "\"" + *v + "\" (a string)";
  if (auto v = n.value_exact<bool>()) return std::string(*v ? "true" : "false") + " (a boolean)";
  if (auto v = n.value_exact<int64_t>()) return std::to_string(*v) + " (an integer)";
  if (auto v = n.value_exact<double>()) return fmt_number(*v) + " (a float)";
  if (n.is_table()) return "a table";
  if (n.is_array()) return "an array";
  return "a date or time";
}

void read_fields(Reader& r, std::span<const FieldInfo> fields, std::vector<double>& values,
                 bool keep_current) {
  values.resize(fields.size());
  for (std::size_t i = 0; i < fields.size(); ++i) {
    const FieldInfo& f = fields[i];
    const std::optional<double> def =
        keep_current ? std::optional<double>(values[i]) : f.default_value;
    if (f.kind == FieldKind::integer) {
      values[i] = static_cast<double>(r.integer_field(f, def));
    } else {
      values[i] = r.number(f.name, bounds_of(f), def);
    }
  }
}

}  // namespace hyservo::detail
