#include "toml_reader.hpp"

#include <algorithm>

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
        keep_current ? std::optional<double>(values[i]) : f.default_value.optional();
    values[i] = r.field(f, def);
  }
}

toml::table parse_document(std::string_view text, const std::string& source_name) {
  try {
    return parse_toml(text, source_name);
  } catch (const toml::parse_error& e) {
    std::ostringstream os;
    os << source_name << ":" << e.source().begin.line << ":" << e.source().begin.column
       << ": TOML syntax error: " << e.description();
    throw ScenarioError(os.str());
  }
}

// Sets the dotted key `o.key` to the TOML value `o.value`, creating tables on the way.
void apply_override(toml::table& root, const ScenarioOverride& o, const std::string& source) {
  // Before anything quotes the key: a table is nested for each part (toml_prescan.cpp).
  const auto dots = static_cast<std::size_t>(std::count(o.key.begin(), o.key.end(), '.'));
  if (dots >= static_cast<std::size_t>(kMaxKeyPartsOnALine)) {
    throw ScenarioError(source + ": override key of " + std::to_string(dots + 1) +
                        " parts: more than " + std::to_string(kMaxKeyPartsOnALine) +
                        " dotted-key parts; the TOML reader nests a table for each part");
  }
  const std::string where = source + ": override " + o.key + "=" + o.value;
  toml::table value_doc;
  const std::string document = "v = " + o.value;
  try {
    value_doc = parse_toml(document, where);
  } catch (const toml::parse_error& e) {
    throw ScenarioError(where + ": the value is not a TOML value (" + std::string(e.description()) +
                        "); strings need quotes");
  }
  std::vector<std::string> parts;
  std::stringstream ks(o.key);
  for (std::string part; std::getline(ks, part, '.');) {
    if (part.empty()) throw ScenarioError(where + ": empty part in the key");
    parts.push_back(part);
  }
  if (parts.empty()) throw ScenarioError(where + ": no key");
  toml::table* t = &root;
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
    toml::node* n = t->get(parts[i]);
    if (!n) {
      t->insert(parts[i], toml::table{});
      n = t->get(parts[i]);
    }
    if (!n->is_table()) throw ScenarioError(where + ": '" + parts[i] + "' is not a table");
    t = n->as_table();
  }
  t->insert_or_assign(parts.back(), *value_doc.get("v"));
}

}  // namespace hyservo::detail
