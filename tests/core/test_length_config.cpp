// Lengths given in px or mm (core::readPxOrMm): exactly one key, its range, and the conversion
// at a pixel spacing, with errors naming the key.
#include <gtest/gtest.h>

#include "endoservo/core/length_config.hpp"

using endoservo::core::ConfigDocument;
using endoservo::core::ConfigError;
using endoservo::core::readPxOrMm;

namespace {

endoservo::core::PxOrMm read(const std::string& yaml) {
  const auto doc = ConfigDocument::parse(yaml, "test.yaml");
  return readPxOrMm(doc.section("app"), "tolerance", 0.1, 100, 0.01, 20);
}

std::string errorOf(const std::string& yaml) {
  try {
    read(yaml);
  } catch (const ConfigError& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected a ConfigError";
  return {};
}

}  // namespace

TEST(LengthConfig, PixelsStayPixelsAtAnySpacing) {
  const auto l = read("app:\n  tolerance_px: 3.0\n");
  EXPECT_FALSE(l.in_mm);
  EXPECT_DOUBLE_EQ(l.px(0.0), 3.0);
  EXPECT_DOUBLE_EQ(l.px(0.25), 3.0);
  EXPECT_EQ(l.key, "app.tolerance_px");
}

TEST(LengthConfig, MillimetresBecomePixelsAtTheSpacing) {
  const auto l = read("app:\n  tolerance_mm: 0.5\n");
  EXPECT_TRUE(l.in_mm);
  EXPECT_DOUBLE_EQ(l.px(0.25), 2.0);
  EXPECT_DOUBLE_EQ(l.px(0.1), 5.0);
  EXPECT_EQ(l.text(), "0.5 mm");
}

TEST(LengthConfig, MillimetresWithoutASpacingNameTheKey) {
  const auto l = read("app:\n  other: 1\n  tolerance_mm: 0.5\n");
  try {
    l.px(0.0);
    FAIL() << "expected a ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "app.tolerance_mm");
    EXPECT_EQ(e.line(), 3);
    EXPECT_NE(std::string(e.what()).find("pixel spacing"), std::string::npos) << e.what();
  }
}

TEST(LengthConfig, BothNeitherOrOutOfRangeAreErrors) {
  EXPECT_NE(errorOf("app:\n  tolerance_px: 2\n  tolerance_mm: 0.5\n").find("not both"), std::string::npos);
  EXPECT_NE(errorOf("app:\n  other: 1\n").find("app.tolerance_px"), std::string::npos);
  EXPECT_NE(errorOf("app:\n  tolerance_mm: 50\n").find("app.tolerance_mm"), std::string::npos);
  EXPECT_NE(errorOf("app:\n  tolerance_px: 0\n").find("app.tolerance_px"), std::string::npos);
}
