#include "hyservo/io/json_input.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace hyservo {

int json_nesting(std::string_view text) noexcept {
  int depth = 0, deepest = 0;
  bool in_string = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (c == '\\') {
        ++i;  // the escaped character, a quote or a backslash included
      } else if (c == '"') {
        in_string = false;
      }
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      deepest = std::max(deepest, ++depth);
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
  return deepest;
}

void check_json_depth(int depth) {
  if (depth > kMaxJsonDepth) {
    throw std::invalid_argument("nested deeper than " + std::to_string(kMaxJsonDepth) + " levels");
  }
}

nlohmann::json parse_json_input(std::string_view text) {
  check_json_depth(json_nesting(text));
  return nlohmann::json::parse(text);
}

nlohmann::json parse_json_input_or_discarded(std::string_view text) {
  if (json_nesting(text) > kMaxJsonDepth) return nlohmann::json(nlohmann::json::value_t::discarded);
  return nlohmann::json::parse(text, nullptr, false);
}

}  // namespace hyservo
