// The text of a shipped scenario file, for tests that parse it with overrides.
#pragma once

#include <fstream>
#include <sstream>
#include <string>

namespace hyservo::test {

/// scenarios/<name>.toml of the source tree (HYSERVO_SOURCE_DIR is set per test target).
inline std::string scenario_text(const std::string& name) {
  std::ifstream in(std::string(HYSERVO_SOURCE_DIR) + "/scenarios/" + name + ".toml");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace hyservo::test
