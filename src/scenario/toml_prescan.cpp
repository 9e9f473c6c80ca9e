// check_toml_text(): what the reader refuses in a TOML text before toml++ reads it, each with
// its line and column:
//  - a character beyond ASCII outside strings and comments (TOML allows them only there);
//  - more than kMaxKeyPartsOnALine dotted-key parts on one line (table headers included):
//    toml++ 3.3 nests a table for each part and walks and frees the tree recursively, so a key
//    of 10^5 parts (a 400 kB line) overflows the stack.
// The scan follows TOML's lexical structure (strings with their escapes, comments, keys before
// `=`, values after it, arrays, inline tables, headers). Where it and toml++ could part (a quote
// inside a bare value is no string to toml++), toml++ reports a syntax error at that point and
// reads no further, so nothing after it is nested. (The code points toml++ must not classify
// are refused here only outside strings, for the message; parse_toml() keeps toml++ from them.)
#include <cstdio>
#include <string>
#include <string_view>
#include <vector>

#include "toml_reader.hpp"

namespace hyservo::detail {
namespace {

class PreScan {
 public:
  PreScan(std::string_view text, const std::string& source) : t_(text), source_(source) {}

  void run() {
    while (!t_.empty()) step();
  }

 private:
  void step() {
    const char c = t_.front();
    if (c == '#') {
      const std::size_t end = t_.find('\n');
      advance(end == std::string_view::npos ? t_.size() : end);
    } else if (t_.starts_with(R"(""")")) {
      skip_string(R"(""")", true, true);
    } else if (c == '"') {
      skip_string("\"", true, false);
    } else if (t_.starts_with("'''")) {
      skip_string("'''", false, true);
    } else if (c == '\'') {
      skip_string("'", false, false);
    } else if (static_cast<unsigned char>(c) >= 0x80) {
      refuse_beyond_ascii(c);
    } else {
      structure(c);
      advance(1);
    }
  }

  // Where a key is read (key_) and which containers are open: a key at a line's start outside
  // any container, after `{` and after `,` in an inline table, and in a header `[a.b]`.
  void structure(char c) {
    switch (c) {
      case '\n':
        key_dots_on_line_ = 0;
        if (open_.empty()) key_ = true;
        break;
      case '=':
        key_ = false;
        break;
      case '{':
        open_.push_back('{');
        key_ = true;
        break;
      case '[':
        open_.push_back(key_ ? 'h' : '[');  // a header where a key would stand, else an array
        break;
      case ']':
      case '}':
        if (!open_.empty()) open_.pop_back();
        if (c == '}') key_ = false;
        break;
      case ',':
        key_ = !open_.empty() && open_.back() == '{';
        break;
      case '.':
        if (key_ && ++key_dots_on_line_ >= kMaxKeyPartsOnALine) refuse_depth();  // parts = dots + 1
        break;
      default:
        break;
    }
  }

  void advance(std::size_t n) {
    for (std::size_t k = 0; k < n; ++k) {
      if (t_[k] == '\n') {
        ++line_;
        column_ = 1;
      } else {
        ++column_;
      }
    }
    t_.remove_prefix(n);
  }

  // Skips a string opened by `quote` (1 or 3 characters) to its end; basic strings have escapes.
  // An unterminated string ends the scan's interest in it: toml++ reports it.
  void skip_string(std::string_view quote, bool basic, bool multiline) {
    advance(quote.size());
    while (!t_.empty() && !t_.starts_with(quote)) {
      if (!multiline && t_.front() == '\n') return;
      advance(basic && t_.front() == '\\' && t_.size() > 1 ? 2 : 1);
    }
    if (!t_.empty()) advance(quote.size());
  }

  std::string where() const {
    return source_ + ":" + std::to_string(line_) + ":" + std::to_string(column_);
  }

  [[noreturn]] void refuse_beyond_ascii(char c) const {
    char byte[8];
    std::snprintf(byte, sizeof byte, "0x%02X",
                  static_cast<unsigned>(static_cast<unsigned char>(c)));
    throw ScenarioError(where() + ": TOML syntax error: a character beyond ASCII (byte " + byte +
                        ") outside a string or comment; TOML allows those only in strings and "
                        "comments");
  }

  [[noreturn]] void refuse_depth() const {
    throw ScenarioError(where() + ": more than " + std::to_string(kMaxKeyPartsOnALine) +
                        " dotted-key parts on one line: the TOML reader nests a table for each "
                        "part and refuses such depth");
  }

  std::string_view t_;
  const std::string& source_;
  std::size_t line_ = 1, column_ = 1;
  bool key_ = true;         // a key is being read
  std::vector<char> open_;  // the open containers: '{' inline table, '[' array, 'h' header
  int key_dots_on_line_ = 0;
};

}  // namespace

void check_toml_text(std::string_view text, const std::string& source_name) {
  PreScan(text, source_name).run();
}

}  // namespace hyservo::detail
