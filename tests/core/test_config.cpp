#include <gtest/gtest.h>

#include "endoservo/core/config.hpp"

using endoservo::core::ConfigDocument;
using endoservo::core::ConfigError;

namespace {
const char* kText =
    "tracker:\n"
    "  epsilon: 0.1\n"
    "  max_iter: 15\n"
    "  kernel: epanechnikov\n";
}

TEST(Config, ReadsTypedValues) {
  auto doc = ConfigDocument::parse(kText, "t.yaml");
  auto t = doc.section("tracker");
  EXPECT_DOUBLE_EQ(t.get<double>("epsilon"), 0.1);
  EXPECT_EQ(t.get<int>("max_iter"), 15);
  EXPECT_EQ(t.get<std::string>("kernel"), "epanechnikov");
}

TEST(Config, MissingKeyNamesFileAndKey) {
  auto doc = ConfigDocument::parse(kText, "t.yaml");
  try {
    doc.section("tracker").get<double>("gamma");
    FAIL() << "no throw";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "tracker.gamma");
    EXPECT_NE(std::string(e.what()).find("t.yaml"), std::string::npos);
  }
}

TEST(Config, WrongTypeNamesLine) {
  auto doc = ConfigDocument::parse("a:\n  x: 1\n  y: fast\n", "c.yaml");
  try {
    doc.section("a").get<double>("y");
    FAIL() << "no throw";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.line(), 3);
    EXPECT_EQ(e.key(), "a.y");
  }
}

TEST(Config, UnknownKeyIsATypo) {
  auto doc = ConfigDocument::parse("a:\n  epsilom: 1\n", "c.yaml");
  try {
    doc.section("a").checkOnlyKeys({"epsilon"});
    FAIL() << "no throw";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "a.epsilom");
    EXPECT_EQ(e.line(), 2);
  }
}

TEST(Config, RangeChecked) {
  auto doc = ConfigDocument::parse("a:\n  g: 1.5\n", "c.yaml");
  EXPECT_THROW(doc.section("a").getInRange("g", 0.0, 1.0), ConfigError);
  EXPECT_DOUBLE_EQ(doc.section("a").getInRange("g", 0.0, 2.0), 1.5);
}

TEST(Config, OverrideExistingKeyOnly) {
  auto doc = ConfigDocument::parse(kText, "t.yaml");
  doc.applyOverride("tracker.epsilon=0.25");
  EXPECT_DOUBLE_EQ(doc.section("tracker").get<double>("epsilon"), 0.25);
  EXPECT_THROW(doc.applyOverride("tracker.epsilom=0.25"), ConfigError);
  EXPECT_THROW(doc.applyOverride("tracker.epsilon"), ConfigError);
}

TEST(Config, SyntaxErrorHasLine) {
  try {
    ConfigDocument::parse("a:\n  b: [1, 2\n", "bad.yaml");
    FAIL() << "no throw";
  } catch (const ConfigError& e) {
    EXPECT_GT(e.line(), 0);
  }
}

TEST(Config, MissingFile) {
  EXPECT_THROW(ConfigDocument::load("/nonexistent/endoservo.yaml"), ConfigError);
}

TEST(Config, CopiesAreIndependent) {
  auto doc = ConfigDocument::parse(kText, "t.yaml");
  ConfigDocument copy = doc;
  copy.applyOverride("tracker.epsilon=0.5");
  EXPECT_DOUBLE_EQ(doc.section("tracker").get<double>("epsilon"), 0.1);
  EXPECT_DOUBLE_EQ(copy.section("tracker").get<double>("epsilon"), 0.5);
}
