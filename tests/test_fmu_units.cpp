// FMI 2.0 BaseUnits of the units hyservo's fields use (fmu_base_unit), and modelDescription.xml
// giving every Unit its BaseUnit.
#include <gtest/gtest.h>

#include <string>

#include "hyservo/bindings/fmu.hpp"
#include "hyservo/scenario/scenario.hpp"

namespace hyservo {
namespace {

TEST(FmuUnits, BaseUnitsOfDerivedUnits) {
  EXPECT_EQ(fmu_base_unit("m"), "<BaseUnit m=\"1\"/>");
  EXPECT_EQ(fmu_base_unit("1/s"), "<BaseUnit s=\"-1\"/>");
  EXPECT_EQ(fmu_base_unit("m/s^2"), "<BaseUnit m=\"1\" s=\"-2\"/>");
  EXPECT_EQ(fmu_base_unit("Pa"), "<BaseUnit kg=\"1\" m=\"-1\" s=\"-2\"/>");
  EXPECT_EQ(fmu_base_unit("V"), "<BaseUnit kg=\"1\" m=\"2\" s=\"-3\" A=\"-1\"/>");
  // V s / m = kg m s^-2 A^-1 (a force per ampere).
  EXPECT_EQ(fmu_base_unit("V*s/m"), "<BaseUnit kg=\"1\" m=\"1\" s=\"-2\" A=\"-1\"/>");
  // m^3/(s V) = m^3 s^-1 kg^-1 m^-2 s^3 A.
  EXPECT_EQ(fmu_base_unit("m^3/(s*V)"), "<BaseUnit kg=\"-1\" m=\"1\" s=\"2\" A=\"1\"/>");
  // m^5/(N s) = m^5 kg^-1 m^-1 s^2 s^-1.
  EXPECT_EQ(fmu_base_unit("m^5/(N*s)"), "<BaseUnit kg=\"-1\" m=\"4\" s=\"1\"/>");
  EXPECT_EQ(fmu_base_unit("rad/s"), "<BaseUnit s=\"-1\" rad=\"1\"/>");
  EXPECT_EQ(fmu_base_unit("-"), "");
  EXPECT_EQ(fmu_base_unit("(factor)"), "");
  EXPECT_EQ(fmu_base_unit("m^x"), "");
}

TEST(FmuUnits, EveryUnitOfTheModelDescriptionHasItsBaseUnit) {
  for (const bool plant : {false, true}) {
    FmuOptions o;
    o.kind = plant ? FmuKind::plant : FmuKind::controller;
    o.controller = plant ? "" : "srise";
    const std::string xml =
        fmu_model_description(std::string(default_scenario_text()), "<built-in>", o);
    const std::size_t begin = xml.find("<UnitDefinitions>");
    const std::size_t end = xml.find("</UnitDefinitions>");
    ASSERT_NE(begin, std::string::npos);
    const std::string units = xml.substr(begin, end - begin);
    std::size_t count = 0;
    for (std::size_t at = units.find("<Unit "); at != std::string::npos;
         at = units.find("<Unit ", at + 1)) {
      ++count;
      const std::size_t close = units.find("</Unit>", at);
      EXPECT_NE(units.substr(at, close - at).find("<BaseUnit "), std::string::npos)
          << units.substr(at, 60);
    }
    EXPECT_GT(count, 3u);
  }
}

}  // namespace
}  // namespace hyservo
