#include "toml_reader.hpp"

#include <cstdio>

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

namespace {

// TOML allows characters beyond ASCII only in strings and comments: one elsewhere is refused
// here, naming its line, column and byte. (What keeps toml++ 3.3 from its undefined behaviour
// on some of them, wherever they stand, is parse_toml(): this scan cannot always tell where
// toml++ sees a string, e.g. a quote inside a bare value.)
void refuse_non_ascii_outside_strings(std::string_view t, const std::string& source) {
  std::size_t line = 1, column = 1;
  auto advance = [&](std::size_t n) {
    for (std::size_t k = 0; k < n; ++k) {
      if (t[k] == '\n') {
        ++line;
        column = 1;
      } else {
        ++column;
      }
    }
    t.remove_prefix(n);
  };
  // Skips a string opened by `quote` (1 or 3 characters) to its end; basic strings have escapes.
  // An unterminated string ends the scan's interest in it: toml++ reports it.
  auto skip_string = [&](std::string_view quote, bool basic, bool multiline) {
    advance(quote.size());
    while (!t.empty() && !t.starts_with(quote)) {
      if (!multiline && t.front() == '\n') return;
      advance(basic && t.front() == '\\' && t.size() > 1 ? 2 : 1);
    }
    if (!t.empty()) advance(quote.size());
  };
  while (!t.empty()) {
    const char c = t.front();
    if (c == '#') {
      const std::size_t end = t.find('\n');
      advance(end == std::string_view::npos ? t.size() : end);
    } else if (t.starts_with(R"(""")")) {
      skip_string(R"(""")", true, true);
    } else if (c == '"') {
      skip_string("\"", true, false);
    } else if (t.starts_with("'''")) {
      skip_string("'''", false, true);
    } else if (c == '\'') {
      skip_string("'", false, false);
    } else if (static_cast<unsigned char>(c) >= 0x80) {
      char byte[8];
      std::snprintf(byte, sizeof byte, "0x%02X",
                    static_cast<unsigned>(static_cast<unsigned char>(c)));
      throw ScenarioError(source + ":" + std::to_string(line) + ":" + std::to_string(column) +
                          ": TOML syntax error: a character beyond ASCII (byte " + byte +
                          ") outside a string or comment; TOML allows those only in strings and "
                          "comments");
    } else {
      advance(1);
    }
  }
}

}  // namespace

toml::table parse_document(std::string_view text, const std::string& source_name) {
  refuse_non_ascii_outside_strings(text, source_name);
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
  const std::string where = source + ": override " + o.key + "=" + o.value;
  toml::table value_doc;
  const std::string document = "v = " + o.value;
  refuse_non_ascii_outside_strings(document, where);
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
