// The one --set mechanism (core::applyOverrides): an override goes to the document that has
// its section, an unknown section or key is an error naming the assignment and the files.
#include <gtest/gtest.h>

#include "endoservo/core/config.hpp"

namespace endoservo::core {
namespace {

TEST(Overrides, EachGoesToTheDocumentWithItsSection) {
  ConfigDocument a = ConfigDocument::parse("servo:\n  gain: 1.0\n", "a.yaml");
  ConfigDocument b = ConfigDocument::parse("supervisor:\n  limit: 2.0\n", "b.yaml");
  applyOverrides({&a, &b}, {"supervisor.limit=3.5", "servo.gain=0.5"});
  EXPECT_DOUBLE_EQ(a.section("servo").get<double>("gain"), 0.5);
  EXPECT_DOUBLE_EQ(b.section("supervisor").get<double>("limit"), 3.5);
}

TEST(Overrides, UnknownSectionOrKeyIsNamed) {
  ConfigDocument a = ConfigDocument::parse("servo:\n  gain: 1.0\n", "a.yaml");
  ConfigDocument b = ConfigDocument::parse("supervisor:\n  limit: 2.0\n", "b.yaml");
  try {
    applyOverrides({&a, &b}, {"tracker.epsilon=0.2"});
    FAIL() << "no throw";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "tracker.epsilon=0.2");
    EXPECT_NE(std::string(e.what()).find("a.yaml, b.yaml"), std::string::npos) << e.what();
  }
  EXPECT_THROW(applyOverrides({&a, &b}, {"servo.gian=0.5"}), ConfigError);
  EXPECT_THROW(applyOverrides({&a, &b}, {"servo.gain"}), ConfigError);
  EXPECT_THROW(applyOverrides({&a, &b}, {"=1"}), ConfigError);
  EXPECT_DOUBLE_EQ(a.section("servo").get<double>("gain"), 1.0);  // nothing half-applied
}

}  // namespace
}  // namespace endoservo::core

namespace endoservo::core {
namespace {

// Found by fuzz_config: a list or map as a key escaped as YAML::TypedBadConversion.
TEST(ConfigKeys, AListOrMapAsKeyIsAConfigErrorWithItsLine) {
  const ConfigDocument doc = ConfigDocument::parse("supervisor:\n  master_timeout_ms: 100\n  [a, b]: 1\n", "k.yaml");
  try {
    doc.section("supervisor").checkOnlyKeys({"master_timeout_ms"});
    FAIL() << "no throw";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.file(), "k.yaml");
    EXPECT_EQ(e.line(), 3);
  }
  EXPECT_THROW(doc.section("supervisor").keys(), ConfigError);
}

}  // namespace
}  // namespace endoservo::core
