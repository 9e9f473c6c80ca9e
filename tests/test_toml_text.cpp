// Characters beyond ASCII in a scenario's TOML: toml++ 3.3 reaches __builtin_unreachable() when it
// asks whether a code point of [U+00A1, U+0499], [U+2C5E, U+3057] or [U+FB26, U+FEFE] is
// whitespace; the reader moves those code points out of its way and back
// (src/scenario/toml_code_points.cpp). Under the sanitizers each case below that reaches the
// whitespace test failed before that (fuzz_scenario found the first one).
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "hyservo/scenario/scenario.hpp"
#include "scenario_files.hpp"

using namespace hyservo;

namespace {

const std::string kMass = "mass_kg = 30.0";

// consistent-case1.toml with `with` in place of its `mass_kg = 30.0`.
std::string case1_with(const std::string& with) {
  std::string t = hyservo::test::scenario_text("consistent-case1");
  t.replace(t.find(kMass), kMass.size(), with);
  return t;
}

// parse_scenario's error message, or "" where it accepts the text.
std::string error_of(const std::string& text, const std::vector<ScenarioOverride>& overrides = {}) {
  try {
    (void)parse_scenario(text, "s.toml", overrides);
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "";
}

TEST(TomlText, AQuoteInsideABareValueIsNoStringToToml) {
  // toml++ reads `30.0"…"` as one bare value to its terminator, the quote included; the
  // reader's own scan takes the quote for a string. U+FDBF, then U+00B1 and U+2D00.
  for (const char* c : {"\xEF\xB6\xBF", "\xC2\xB1", "\xE2\xB4\x80"}) {
    const std::string e = error_of(case1_with(kMass + "\"" + c + "\""));
    EXPECT_NE(e.find("s.toml:14:"), std::string::npos) << e;
    EXPECT_NE(e.find("TOML syntax error"), std::string::npos) << e;
  }
  const std::string e = error_of(case1_with(kMass), {{"plant.mass_kg", "30\"\xC2\xB1\""}});
  EXPECT_NE(e.find("override plant.mass_kg="), std::string::npos) << e;
}

TEST(TomlText, LineEndingBackslashBeforeSuchACharacterKeepsTheString) {
  // After a line-ending backslash toml++ asks whether the next line's first character is
  // whitespace (upstream issue 190's case).
  std::string t = hyservo::test::scenario_text("consistent-case1");
  const std::string at = "description = \"";
  const std::size_t begin = t.find(at);
  const std::size_t end = t.find('\n', begin);
  t.replace(begin, end - begin,
            "description = \"\"\"\\\n   \xC2\xA7 1, \xC2\xB1 20 %, \xC3\x97 2\"\"\"");
  EXPECT_EQ(parse_scenario(t, "s.toml").description, "\xC2\xA7 1, \xC2\xB1 20 %, \xC3\x97 2");
}

TEST(TomlText, KeysAndMessagesKeepTheirCharacters) {
  // A quoted key of such characters is refused as unknown, by its own name; its line and column
  // are the text's.
  const std::string e = error_of(case1_with(kMass + "\n\"\xC2\xB1k\xCF\x89\" = 1"));
  EXPECT_NE(e.find("\xC2\xB1k\xCF\x89"), std::string::npos) << e;
  EXPECT_NE(e.find("s.toml:15:"), std::string::npos) << e;
  // The same key written raw and as escapes is one key twice.
  const std::string twice = error_of(case1_with(kMass + "\n\"\\u00B1\" = 1\n\"\xC2\xB1\" = 2"));
  EXPECT_NE(twice.find("s.toml:16:1: TOML syntax error: key '\xC2\xB1' is defined twice"),
            std::string::npos)
      << twice;
}

TEST(TomlText, PlaneFifteenBesideSuchCharactersIsRefused) {
  // The moved code points live in plane 15; a document with its own there cannot be read back.
  const std::string e = error_of(case1_with(kMass + "  # \xC2\xB1\nname2 = \"\xF3\xB0\x82\xB1\""));
  EXPECT_NE(e.find("s.toml: a private-use character of Unicode plane 15"), std::string::npos) << e;
  EXPECT_NE(error_of(case1_with(kMass + "  # \xC2\xB1\nx = \"\\U000F00B1\"")).find("plane 15"),
            std::string::npos);
  // Without such characters plane 15 is text like any other (the key is then refused as unknown).
  EXPECT_EQ(error_of(case1_with(kMass + "\nx = \"\xF3\xB0\x82\xB1\"")).find("plane 15"),
            std::string::npos);
}

// toml++ nests a table for each part of a dotted key and walks and frees the tree recursively: a
// key of 2·10^5 parts overflowed the stack (exit 139). More than 128 parts on a line are refused.
TEST(TomlText, DeepDottedKeysAreRefusedBeforeTheyNest) {
  std::string deep = "a";
  for (int i = 0; i < 200000; ++i) deep += ".a";
  std::string e = error_of(case1_with(kMass + "\n" + deep + " = 1"));
  EXPECT_NE(e.find("s.toml:15:256: more than 128 dotted-key parts on one line"), std::string::npos)
      << e.substr(0, 300);
  e = error_of(case1_with(kMass + "\n[" + deep + "]"));
  EXPECT_NE(e.find("s.toml:15:257: more than 128"), std::string::npos) << e.substr(0, 300);
  e = error_of(case1_with(kMass), {{"plant.mass_kg", "{ " + deep + " = 1 }"}});
  EXPECT_NE(e.find("more than 128 dotted-key parts"), std::string::npos) << e.substr(0, 300);
  // An override's key is split into parts and nested by the reader itself (Python's
  // load_scenario with such a key crashed, exit 139).
  e = error_of(case1_with(kMass), {{deep, "1"}});
  EXPECT_NE(e.find("s.toml: override key of 200001 parts: more than 128 dotted-key parts"),
            std::string::npos)
      << e.substr(0, 300);
  EXPECT_NE(error_of(case1_with(kMass), {{deep.substr(0, 255), "1"}}).find("unknown key"),
            std::string::npos);
  // Inline tables on one line add up; 128 parts are read (and the key refused as unknown).
  e = error_of(case1_with(kMass + "\nx = { " + deep.substr(0, 200) + " = { " + deep.substr(0, 200) +
                          " = 1 } }"));
  EXPECT_NE(e.find("more than 128"), std::string::npos) << e.substr(0, 300);
  e = error_of(case1_with(kMass + "\n" + deep.substr(0, 255) + " = 1"));
  EXPECT_EQ(e.find("more than 128"), std::string::npos) << e.substr(0, 300);
  EXPECT_NE(e.find("unknown key"), std::string::npos) << e.substr(0, 300);
  // The dots of values are not key parts: 10^4 numbers on one line.
  std::string numbers = "x = [0.5";
  for (int i = 0; i < 10000; ++i) numbers += ", 1.5";
  e = error_of(case1_with(kMass + "\n" + numbers + "]"));
  EXPECT_EQ(e.find("more than 128"), std::string::npos) << e.substr(0, 300);
  EXPECT_NE(e.find("unknown key"), std::string::npos) << e.substr(0, 300);
}

}  // namespace
