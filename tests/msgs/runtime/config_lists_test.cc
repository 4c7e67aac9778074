// Config::GetDoubleList and Config::Keys (lists of numbers, sections keyed by names).
#include <gtest/gtest.h>

#include "msgs/runtime/config.h"

namespace kinema::msgs {
namespace {

const char kYaml[] = R"(
offset: [0.1, 0, -2e-2]
one: 3.5
bad: [1, two, 3]
joints:
  knee: 20
  hip: -5
empty:
scalar: 4
)";

TEST(ConfigListsTest, DoubleListsAndSingleNumbers) {
  const Config c = Config::Parse(kYaml, "robot.yaml");
  EXPECT_EQ(c.GetDoubleList("offset", {}), (std::vector<double>{0.1, 0.0, -0.02}));
  EXPECT_EQ(c.GetDoubleList("one", {}), (std::vector<double>{3.5}));
  EXPECT_EQ(c.GetDoubleList("missing", {1.0, 2.0}), (std::vector<double>{1.0, 2.0}));
  try {
    c.GetDoubleList("bad", {});
    FAIL() << "accepted a word in a list of numbers";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("robot.yaml: bad[1]"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("expected a number, found \"two\""), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(c.GetDoubleList("joints", {}), ConfigError);
}

TEST(ConfigListsTest, KeysOfASectionInFileOrder) {
  const Config c = Config::Parse(kYaml, "robot.yaml");
  EXPECT_EQ(c.Keys("joints"), (std::vector<std::string>{"knee", "hip"}));
  EXPECT_TRUE(c.Keys("missing").empty());
  EXPECT_TRUE(c.Keys("empty").empty());
  EXPECT_EQ(c.Keys("").size(), 6u);
  EXPECT_THROW(c.Keys("scalar"), ConfigError);
  const Config overridden = Config::Load("", {"joints.ankle=3"});
  EXPECT_EQ(overridden.Keys("joints"), (std::vector<std::string>{"ankle"}));
}

}  // namespace
}  // namespace kinema::msgs
