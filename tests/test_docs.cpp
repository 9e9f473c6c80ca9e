// docs/scenarios.md's key tables are the field tables: each generated block must be exactly
// what `hyservo keys` prints for the registered built-ins (regenerate with it when a field
// changes).
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "hyservo/hyservo.hpp"

using namespace hyservo;

TEST(Docs, ScenarioKeyTablesAreTheFieldTables) {
  std::ifstream in(std::string(HYSERVO_SOURCE_DIR) + "/docs/scenarios.md");
  std::stringstream buf;
  buf << in.rdbuf();
  const std::string doc = buf.str();
  for (const auto& [section, markdown] : scenario_key_tables()) {
    const std::string open = "<!-- keys:" + section + ":";
    const auto at = doc.find(open);
    ASSERT_NE(at, std::string::npos) << "docs/scenarios.md has no block for [" << section << "]";
    const auto body = doc.find('\n', at) + 1;
    const auto end = doc.find("<!-- /keys -->", body);
    ASSERT_NE(end, std::string::npos) << section;
    EXPECT_EQ(doc.substr(body, end - body), markdown)
        << "docs/scenarios.md [" << section << "] differs from `hyservo keys`";
  }
}
