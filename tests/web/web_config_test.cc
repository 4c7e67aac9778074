// The web node's configuration (web/README.md, "Configuration"): defaults, who may reach the
// console (loopback only, or a token), token files, unknown keys, and --robot folders.
#include "web/web_config.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "msgs/topics.h"
#include "msgs/transport.h"
#include "tests/support/temp_dir.h"
#include "tests/web/web_test_support.h"

namespace kinema::web {
namespace {

using kinema::testing::TempDir;
namespace fs = std::filesystem;

constexpr char kToken[] = "0123456789abcdef-long-enough";

WebConfig Parse(const std::string& yaml, const std::string& config_path = "") {
  return ParseWebConfig(msgs::Config::Parse(yaml, "web.yaml"), config_path, "/default/root");
}

// The message of the ConfigError that parsing `yaml` throws ("" when it does not throw).
std::string ErrorOf(const std::string& yaml, const std::string& config_path = "") {
  try {
    Parse(yaml, config_path);
  } catch (const msgs::ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(WebConfigTest, DefaultsAreTheReadmesAndLoopbackOnly) {
  const WebConfig c = Parse("{}");
  EXPECT_EQ(c.robot_mjcf, "");
  EXPECT_EQ(c.bind, "127.0.0.1");
  EXPECT_EQ(c.port, 8470);
  EXPECT_FALSE(c.allow_remote);
  EXPECT_EQ(c.token, "");
  EXPECT_FALSE(c.read_only);
  EXPECT_EQ(c.root, "/default/root");
  EXPECT_EQ(c.max_clients, 32);
  EXPECT_EQ(c.client_queue_bytes, size_t{33554432});
  EXPECT_EQ(c.generation_endpoint, msgs::kGenerationPubEndpoint);
  EXPECT_EQ(c.retarget_endpoint, msgs::kRetargetPubEndpoint);
  EXPECT_EQ(c.sim_endpoint, msgs::kSimPubEndpoint);
  EXPECT_EQ(c.command_endpoint, msgs::kGenerationCommandEndpoint);
  EXPECT_EQ(c.pub_endpoint, "ipc:///tmp/kinema/web.pub");
  EXPECT_DOUBLE_EQ(c.command_timeout_s, 30.0);
  EXPECT_DOUBLE_EQ(c.node_timeout_s, 3.0);
}

TEST(WebConfigTest, EveryKeyIsRead) {
  const WebConfig c = Parse(
      "web: {bind: 127.0.0.2, port: 0, read_only: true, root: /srv/page, max_clients: 3, "
      "client_queue_bytes: 2097152}\n"
      "network: {command_endpoint: ipc:///tmp/x.cmd, command_timeout_s: 0.5, node_timeout_s: 7}\n");
  EXPECT_EQ(c.bind, "127.0.0.2");
  EXPECT_EQ(c.port, 0);
  EXPECT_TRUE(c.read_only);
  EXPECT_EQ(c.root, "/srv/page");
  EXPECT_EQ(c.max_clients, 3);
  EXPECT_EQ(c.client_queue_bytes, size_t{2097152});
  EXPECT_EQ(c.command_endpoint, "ipc:///tmp/x.cmd");
  EXPECT_DOUBLE_EQ(c.command_timeout_s, 0.5);
  EXPECT_DOUBLE_EQ(c.node_timeout_s, 7.0);
}

TEST(WebConfigTest, AnotherAddressNeedsAllowRemoteAndAToken) {
  const std::string without_allow = ErrorOf("web: {bind: 0.0.0.0}");
  EXPECT_NE(without_allow.find("web.bind"), std::string::npos) << without_allow;
  EXPECT_NE(without_allow.find("web.allow_remote"), std::string::npos) << without_allow;
  // Allowed, but still without a token.
  const std::string without_token = ErrorOf("web: {bind: 0.0.0.0, allow_remote: true}");
  EXPECT_NE(without_token.find("token"), std::string::npos) << without_token;
  EXPECT_NE(without_token.find("web.token"), std::string::npos) << without_token;
  // Both: accepted.
  const WebConfig c =
      Parse(std::string("web: {bind: 0.0.0.0, allow_remote: true, token: ") + kToken + "}");
  EXPECT_EQ(c.bind, "0.0.0.0");
  EXPECT_EQ(c.token, kToken);
  // Loopback addresses need neither.
  EXPECT_EQ(Parse("web: {bind: 127.0.0.1}").bind, "127.0.0.1");
  EXPECT_EQ(Parse("web: {bind: '::1'}").bind, "::1");
}

TEST(WebConfigTest, ShortOrOddTokensAreRefused) {
  const std::string short_token = ErrorOf("web: {token: abc123}");
  EXPECT_NE(short_token.find("web.token"), std::string::npos) << short_token;
  EXPECT_NE(short_token.find("at least 16"), std::string::npos) << short_token;
  EXPECT_EQ(Parse("web: {token: 0123456789abcdef}").token, "0123456789abcdef");  // 16: enough
  // Characters a cookie cannot carry as they are.
  EXPECT_NE(ErrorOf("web: {token: '0123456789abcdef;x'}").find("web.token"), std::string::npos);
  EXPECT_NE(ErrorOf("web: {token: '0123456789 abcdefx'}").find("web.token"), std::string::npos);
}

TEST(WebConfigTest, TheTokenFileIsReadBesideTheConfigFile) {
  TempDir dir("kinema-web-config");
  fs::create_directories(dir.path() + "/secrets");
  dir.Write("secrets/token", std::string(kToken) + "\r\nsecond line\n");
  const std::string config_path = dir.Write(
      "web.yaml", "web: {bind: 0.0.0.0, allow_remote: true, token_file: secrets/token}\n");
  const WebConfig c = ParseWebConfig(msgs::Config::Load(config_path, {}), config_path, "/r");
  EXPECT_EQ(c.token, kToken) << "the first line, without its line end";

  // Missing: named.
  const std::string missing = ErrorOf("web: {token_file: nothing/here}", config_path);
  EXPECT_NE(missing.find("web.token_file"), std::string::npos) << missing;
  EXPECT_NE(missing.find(dir.path() + "/nothing/here"), std::string::npos) << missing;
  // Its token is held to the same rules.
  dir.Write("short", "abc\n");
  EXPECT_NE(ErrorOf("web: {token_file: short}", config_path).find("at least 16"),
            std::string::npos);
}

TEST(WebConfigTest, TokenAndTokenFileTogetherAreRefused) {
  TempDir dir("kinema-web-config");
  const std::string config_path = dir.Write("web.yaml", "");
  dir.Write("token", std::string(kToken) + "\n");
  const std::string both =
      ErrorOf(std::string("web: {token: ") + kToken + ", token_file: token}", config_path);
  EXPECT_NE(both.find("web.token"), std::string::npos) << both;
  EXPECT_NE(both.find("web.token_file"), std::string::npos) << both;
}

TEST(WebConfigTest, UnknownKeysAndBadValuesAreRefused) {
  const std::string typo = ErrorOf("web: {prot: 8000}");
  EXPECT_NE(typo.find("prot"), std::string::npos) << typo;
  EXPECT_NE(ErrorOf("webb: {port: 8000}").find("webb"), std::string::npos);
  EXPECT_NE(ErrorOf("network: {generation: ipc:///x}").find("generation"), std::string::npos);
  EXPECT_NE(ErrorOf("web: {port: 70000}").find("web.port"), std::string::npos);
  EXPECT_NE(ErrorOf("web: {max_clients: 0}").find("web.max_clients"), std::string::npos);
  EXPECT_NE(ErrorOf("web: {client_queue_bytes: 1000}").find("web.client_queue_bytes"),
            std::string::npos);
  EXPECT_NE(ErrorOf("network: {command_timeout_s: 0}").find("command_timeout_s"),
            std::string::npos);
  EXPECT_NE(ErrorOf("web: {port: eighty}").find("web.port"), std::string::npos);
}

TEST(WebConfigTest, RobotMjcfIsBesideTheConfigFile) {
  TempDir dir("kinema-web-config");
  const std::string config_path = dir.Write("web.yaml", "robot: {mjcf: robots/r.xml}\n");
  const WebConfig c = ParseWebConfig(msgs::Config::Load(config_path, {}), config_path, "/r");
  EXPECT_EQ(c.robot_mjcf, dir.path() + "/robots/r.xml");
  EXPECT_EQ(Parse("robot: {mjcf: /abs/r.xml}", config_path).robot_mjcf, "/abs/r.xml");
}

TEST(WebConfigTest, RobotMjcfOfAFolderIsTheModelItsRetargetConfigNames) {
  const std::string g1 = RobotMjcf(testing::G1Dir());
  EXPECT_TRUE(fs::equivalent(g1, testing::G1Mjcf())) << g1;
  EXPECT_TRUE(fs::equivalent(RobotMjcf(testing::HumanoidDir()), testing::HumanoidMjcf()));
  EXPECT_EQ(RobotMjcf(testing::G1Mjcf()), testing::G1Mjcf()) << "a file is itself";

  try {
    RobotMjcf("/nonexistent/robot");
    ADD_FAILURE() << "no error";
  } catch (const msgs::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/robot"), std::string::npos) << e.what();
  }
  TempDir empty("kinema-web-config");
  try {
    RobotMjcf(empty.path());
    ADD_FAILURE() << "no error";
  } catch (const msgs::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("retarget.yaml"), std::string::npos) << e.what();
  }
}

TEST(WebConfigTest, LoopbackAddresses) {
  EXPECT_TRUE(msgs::IsLoopbackHost("127.0.0.1"));
  EXPECT_TRUE(msgs::IsLoopbackHost("127.1.2.3"));
  EXPECT_TRUE(msgs::IsLoopbackHost("::1"));
  EXPECT_TRUE(msgs::IsLoopbackHost("localhost"));
  EXPECT_FALSE(msgs::IsLoopbackHost("0.0.0.0"));
  EXPECT_FALSE(msgs::IsLoopbackHost("192.168.1.2"));
  EXPECT_FALSE(msgs::IsLoopbackHost("::"));
  EXPECT_FALSE(msgs::IsLoopbackHost(""));
}

}  // namespace
}  // namespace kinema::web
