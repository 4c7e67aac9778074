// Config's list, map and required getters, and Config::Keys (sections keyed by names).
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

TEST(ConfigListsTest, RequiredValuesNameTheMissingKey) {
  const Config c = Config::Parse("tae: {width: 64, name: small}\n", "model.yaml");
  EXPECT_EQ(c.GetInt("tae.width"), 64);
  EXPECT_EQ(c.GetDouble("tae.width"), 64.0);
  EXPECT_EQ(c.GetString("tae.name"), "small");
  try {
    c.GetInt("tae.depth");
    FAIL() << "a missing required key was accepted";
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(), "model.yaml: tae.depth is required");
  }
  EXPECT_THROW(c.GetInt("tae.name"), ConfigError);
}

TEST(ConfigListsTest, MapsOfNumbersAndOfListsKeepWholeNames) {
  const Config c = Config::Parse(R"(
limits: {"*_knee_joint": 20, left.hip: 5}
gains: {knee: [150, 4], hip: [1, 2]}
short: {knee: [1]}
worded: {knee: [1, two]}
)",
                                 "sim.yaml");
  EXPECT_EQ(c.GetDoubleMap("limits"),
            (std::map<std::string, double>{{"*_knee_joint", 20.0}, {"left.hip", 5.0}}));
  EXPECT_TRUE(c.GetDoubleMap("missing").empty());
  const std::map<std::string, std::vector<double>> gains = c.GetDoubleListMap("gains", 2);
  EXPECT_EQ(gains.at("knee"), (std::vector<double>{150.0, 4.0}));
  EXPECT_EQ(gains.at("hip"), (std::vector<double>{1.0, 2.0}));
  try {
    c.GetDoubleListMap("short", 2);
    FAIL() << "a list of the wrong length was accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("short.knee"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("expected a list of 2 numbers"), std::string::npos)
        << e.what();
  }
  try {
    c.GetDoubleListMap("worded", 0);
    FAIL() << "a word in a list of numbers was accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("worded.knee[1]"), std::string::npos) << e.what();
  }
  EXPECT_THROW(c.GetDoubleMap("gains"), ConfigError);
}

TEST(ConfigListsTest, ListsOfStringLists) {
  const Config c =
      Config::Parse("pairs: [[a, b], [c, d]]\nodd: [[a, b], [c]]\nflat: [a, b]\n", "sim.yaml");
  EXPECT_EQ(c.GetStringListList("pairs", 2),
            (std::vector<std::vector<std::string>>{{"a", "b"}, {"c", "d"}}));
  EXPECT_TRUE(c.GetStringListList("missing", 2).empty());
  try {
    c.GetStringListList("odd", 2);
    FAIL() << "a pair of one was accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("odd[1]"), std::string::npos) << e.what();
  }
  EXPECT_THROW(c.GetStringListList("flat", 2), ConfigError);
  EXPECT_EQ(c.GetStringListList("odd", 0).size(), 2u);
}

}  // namespace
}  // namespace kinema::msgs
