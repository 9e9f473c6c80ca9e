// parse_toml(): toml::parse without toml++ 3.3's undefined behaviour on some code points.
//
// toml++ 3.3 (Debian 12) asks is_non_ascii_horizontal_whitespace() about the character after a
// bare value, after a backslash in a multi-line basic string and at every place where
// whitespace may stand. That function splits [U+00A0, U+FEFF] into 64 blocks of 0x3FA code
// points and has no case for three of them, so for a code point in [U+00A1, U+0499],
// [U+2C5E, U+3057] or [U+FB26, U+FEFE] (U+3000 aside, which it answers first) it reaches
// TOML_UNREACHABLE: __builtin_unreachable() in an optimised build, anything may follow
// (upstream marzer/tomlplusplus issues 190 and 295, fixed after 3.3). Which places toml++ asks
// about depends on its parser's state (a quote inside a bare value is not a string there), so
// no scan of ours can tell them apart reliably. Instead such code points are moved to plane 15
// (U+F0000 + c, private use, which toml++ classifies without that path) before toml++ reads the
// text, and moved back in every key, string and error message after: the same document, the same
// values, the same line and column numbers (a code point for a code point).
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "toml_reader.hpp"

namespace hyservo::detail {
namespace {

constexpr char32_t kPlane15 = 0xF0000;

bool unreachable_in_toml_whitespace(char32_t c) noexcept {
  return c != 0x3000 && ((c >= 0xA1 && c <= 0x499) || (c >= 0x2C5E && c <= 0x3057) ||
                         (c >= 0xFB26 && c <= 0xFEFE));
}

bool continuation(std::string_view s, std::size_t i) noexcept {
  return i < s.size() && (static_cast<unsigned char>(s[i]) & 0xC0) == 0x80;
}

// The code point of the well-formed UTF-8 sequence at s[0] and its length (overlong forms and
// surrogates are not well-formed, as toml++'s decoder has it); length 0 where there is none.
std::pair<char32_t, std::size_t> decode(std::string_view s) noexcept {
  const auto b = [&](std::size_t i) { return static_cast<unsigned char>(s[i]); };
  const unsigned char lead = b(0);
  if (lead < 0x80) return {lead, 1};
  std::size_t n = 0;
  char32_t c = 0, min = 0;
  if (lead >= 0xC2 && lead <= 0xDF) {
    n = 2, c = lead & 0x1F, min = 0x80;
  } else if (lead >= 0xE0 && lead <= 0xEF) {
    n = 3, c = lead & 0x0F, min = 0x800;
  } else if (lead >= 0xF0 && lead <= 0xF4) {
    n = 4, c = lead & 0x07, min = 0x10000;
  } else {
    return {0, 0};
  }
  for (std::size_t i = 1; i < n; ++i) {
    if (!continuation(s, i)) return {0, 0};
    c = (c << 6) | (b(i) & 0x3F);
  }
  if (c < min || c > 0x10FFFF || (c >= 0xD800 && c <= 0xDFFF)) return {0, 0};
  return {c, n};
}

void append_utf8(std::string& out, char32_t c) {
  if (c < 0x80) {
    out += static_cast<char>(c);
  } else if (c < 0x800) {
    out += static_cast<char>(0xC0 | (c >> 6));
    out += static_cast<char>(0x80 | (c & 0x3F));
  } else if (c < 0x10000) {
    out += static_cast<char>(0xE0 | (c >> 12));
    out += static_cast<char>(0x80 | ((c >> 6) & 0x3F));
    out += static_cast<char>(0x80 | (c & 0x3F));
  } else {
    out += static_cast<char>(0xF0 | (c >> 18));
    out += static_cast<char>(0x80 | ((c >> 12) & 0x3F));
    out += static_cast<char>(0x80 | ((c >> 6) & 0x3F));
    out += static_cast<char>(0x80 | (c & 0x3F));
  }
}

// `s` with every code point for which `move(c)` holds replaced by `to(c)`; bytes that are not
// well-formed UTF-8 copied as they are (toml++ refuses them).
template <class Move, class To>
std::string replaced(std::string_view s, Move&& move, To&& to) {
  std::string out;
  out.reserve(s.size() + 8);
  while (!s.empty()) {
    const auto [c, n] = decode(s);
    if (n != 0 && move(c)) {
      append_utf8(out, to(c));
    } else {
      out.append(s.substr(0, n == 0 ? 1 : n));
    }
    s.remove_prefix(n == 0 ? 1 : n);
  }
  return out;
}

bool moved_here(char32_t c) noexcept {
  return c >= kPlane15 && unreachable_in_toml_whitespace(c - kPlane15);
}
std::string moved_back(std::string_view s) {
  return replaced(s, moved_here, [](char32_t c) { return c - kPlane15; });
}

// Whether `s` holds a well-formed code point for which `pred` holds.
template <class Pred>
bool any_code_point(std::string_view s, Pred&& pred) {
  while (!s.empty()) {
    const auto [c, n] = decode(s);
    if (n != 0 && pred(c)) return true;
    s.remove_prefix(n == 0 ? 1 : n);
  }
  return false;
}

// A document's own plane-15 characters could not be told from moved ones.
bool in_plane_15(char32_t c) noexcept {
  return c >= kPlane15 && c <= 0xFFFFF;
}

void move_back(toml::node& n, const std::string& source);

void move_back_keys(toml::table& t, const std::string& source) {
  std::vector<std::pair<toml::key, std::string>> moved;  // a key and its name moved back
  for (auto&& [k, v] : t) {
    move_back(v, source);
    std::string name = moved_back(k.str());
    if (name != k.str()) moved.emplace_back(k, std::move(name));
  }
  for (const auto& [k, name] : moved) {
    if (t.contains(name)) {
      std::ostringstream os;
      os << source << ":" << k.source().begin.line << ":" << k.source().begin.column
         << ": TOML syntax error: key '" << name << "' is defined twice";
      throw ScenarioError(os.str());
    }
    toml::key renamed(name, toml::source_region(k.source()));
    t.get(k.str())->visit([&](auto& node) { t.insert(renamed, std::move(node)); });
    t.erase(k.str());
  }
}

void move_back(toml::node& n, const std::string& source) {
  if (toml::table* t = n.as_table()) {
    move_back_keys(*t, source);
  } else if (toml::array* a = n.as_array()) {
    for (toml::node& e : *a) move_back(e, source);
  } else if (toml::value<std::string>* s = n.as_string()) {
    s->get() = moved_back(s->get());
  }
}

}  // namespace

toml::table parse_toml(std::string_view text, const std::string& source_name) {
  check_toml_text(text, source_name);
  if (!any_code_point(text, unreachable_in_toml_whitespace)) return toml::parse(text, source_name);
  if (any_code_point(text, in_plane_15) || text.find("\\U000F") != std::string_view::npos ||
      text.find("\\U000f") != std::string_view::npos) {  // raw, or as an escape
    throw ScenarioError(source_name +
                        ": a private-use character of Unicode plane 15 (U+F0000 to U+FFFFF) "
                        "cannot stand beside characters of [U+00A1, U+0499], [U+2C5E, U+3057] or "
                        "[U+FB26, U+FEFE]: the reader moves those to plane 15 around a defect of "
                        "toml++ 3.3");
  }
  const std::string moved =
      replaced(text, unreachable_in_toml_whitespace, [](char32_t c) { return c + kPlane15; });
  toml::table t;
  try {
    t = toml::parse(moved, source_name);
  } catch (const toml::parse_error& e) {
    const std::string description = moved_back(e.description());
    throw toml::parse_error(description.c_str(), e.source());  // the text is copied
  }
  move_back_keys(t, source_name);
  return t;
}

}  // namespace hyservo::detail
