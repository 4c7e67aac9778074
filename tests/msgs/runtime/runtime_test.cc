// The runtime library: Config, the logger, the shutdown signal and the heartbeat.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <fstream>
#include <stdexcept>

#include "msgs/runtime/config.h"
#include "msgs/runtime/heartbeat.h"
#include "msgs/runtime/logging.h"
#include "msgs/runtime/shutdown_signal.h"
#include "msgs/topics.h"

namespace kinema::msgs {
namespace {

const char kYaml[] = R"(
torch:
  threads: 2
network:
  pub_endpoint: ipc:///tmp/kinema/x.pub
  allow_remote: false
prompts: [walk, wave]
name: retarget
)";

TEST(ConfigTest, TypedGettersWithFallbacks) {
  const Config c = Config::Parse(kYaml, "node.yaml");
  EXPECT_EQ(c.GetInt("torch.threads", 0), 2);
  EXPECT_EQ(c.GetInt("torch.missing", 7), 7);
  EXPECT_EQ(c.GetString("network.pub_endpoint", ""), "ipc:///tmp/kinema/x.pub");
  EXPECT_FALSE(c.GetBool("network.allow_remote", true));
  EXPECT_EQ(c.GetStringList("prompts", {}), (std::vector<std::string>{"walk", "wave"}));
  EXPECT_EQ(c.GetStringList("name", {}), (std::vector<std::string>{"retarget"}));
  EXPECT_DOUBLE_EQ(c.GetDouble("torch.threads", 0.0), 2.0);
  EXPECT_TRUE(c.Has("network"));
  EXPECT_FALSE(c.Has("network.nothing.deeper"));
}

TEST(ConfigTest, WrongTypeNamesFileKeyLineAndValue) {
  const Config c = Config::Parse("torch:\n  threads: two\n", "node.yaml");
  try {
    c.GetInt("torch.threads", 0);
    ADD_FAILURE();
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(), "node.yaml: torch.threads (line 2): expected an integer, found \"two\"");
  }
  EXPECT_THROW(c.GetString("torch", ""), ConfigError);  // a mapping is not a string
}

TEST(ConfigTest, OverridesApplyAfterTheFileAndCreateKeys) {
  const std::string path = "/tmp/kinema-config-test-" + std::to_string(::getpid()) + ".yaml";
  std::ofstream(path) << kYaml;
  const Config c =
      Config::Load(path, {"torch.threads=1", "new.deep.key=[1, 2]", "network.allow_remote=true"});
  EXPECT_EQ(c.GetInt("torch.threads", 0), 1);
  EXPECT_TRUE(c.GetBool("network.allow_remote", false));
  EXPECT_EQ(c.GetStringList("new.deep.key", {}), (std::vector<std::string>{"1", "2"}));
  EXPECT_EQ(c.GetString("name", ""), "retarget");  // untouched
  std::remove(path.c_str());
  EXPECT_THROW(Config::Load("", {"no_equals_sign"}), ConfigError);
  EXPECT_THROW(Config::Load("", {"key=[unclosed"}), ConfigError);
}

TEST(ConfigTest, BadFilesAreClearErrors) {
  try {
    Config::Load("/nonexistent/node.yaml", {});
    ADD_FAILURE();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/node.yaml: cannot open"), std::string::npos);
  }
  EXPECT_THROW(Config::Parse("a: [1, 2", "bad.yaml"), ConfigError);
  EXPECT_THROW(Config::Parse("- just\n- a list\n", "list.yaml"), ConfigError);
  EXPECT_NO_THROW(Config::Parse("", "empty.yaml"));
}

TEST(ConfigTest, UnknownKeysAreErrorsListingTheValidOnes) {
  const Config c = Config::Parse("network:\n  pub_endpoitn: x\n  allow_remote: true\n", "n.yaml");
  try {
    c.CheckKnownKeys("network", {"pub_endpoint", "allow_remote"});
    ADD_FAILURE();
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(),
                 "n.yaml: unknown key network.pub_endpoitn (valid: pub_endpoint allow_remote)");
  }
  EXPECT_NO_THROW(c.CheckKnownKeys("", {"network"}));
  EXPECT_NO_THROW(c.CheckKnownKeys("absent", {}));
}

TEST(ConfigTest, CopiesAreIndependent) {
  Config a = Config::Parse("x: 1\n", "a");
  Config b = a;
  b = Config::Load("", {"x=2"});
  EXPECT_EQ(a.GetInt("x", 0), 1);
  EXPECT_EQ(b.GetInt("x", 0), 2);
}

TEST(LoggingTest, UnknownLevelIsAnError) {
  EXPECT_THROW(MakeLogger("n", "loud"), ConfigError);
  auto logger = MakeLogger("n", "warn");
  EXPECT_EQ(logger->level(), spdlog::level::warn);
  EXPECT_EQ(logger->name(), "n");
}

TEST(ShutdownSignalTest, SigtermBecomesReadableWithoutKillingTheProcess) {
  ShutdownSignal shutdown;
  EXPECT_FALSE(shutdown.Requested());
  ASSERT_EQ(raise(SIGTERM), 0);  // blocked: it stays pending for the signalfd
  EXPECT_TRUE(shutdown.Requested());
  EXPECT_EQ(shutdown.signal_number(), SIGTERM);
}

TEST(HeartbeatTest, PublishesNodeStatusAtMostOncePerPeriod) {
  zmq::context_t context;
  Publisher pub(context, {"tcp://127.0.0.1:*"});
  SubscriberOptions options;
  options.endpoints = {pub.endpoint()};
  options.topics = {StatusTopic("tester")};
  Subscriber sub(context, options);
  ASSERT_TRUE(pub.WaitForSubscribers(StatusTopic("tester"), 1, std::chrono::seconds(5)));

  Heartbeat heartbeat("tester", {"a/topic"}, 7, std::chrono::hours(1));
  NodeHealth health;
  health.counters.received = 5;
  health.RecordDecodeError("a/topic", "bad bytes");
  EXPECT_TRUE(heartbeat.MaybePublish(pub, NodeState::kRunning, health));
  EXPECT_FALSE(heartbeat.MaybePublish(pub, NodeState::kRunning, health));  // within the period
  heartbeat.PublishNow(pub, NodeState::kStopping, health);

  const NodeStatus first = DecodeNodeStatus(sub.Receive(std::chrono::seconds(5))->body);
  EXPECT_EQ(first.node, "tester");
  EXPECT_EQ(first.pid, static_cast<uint32_t>(::getpid()));
  EXPECT_EQ(first.state, NodeState::kRunning);
  EXPECT_EQ(first.counters.received, 5u);
  EXPECT_EQ(first.counters.decode_errors, 1u);
  EXPECT_EQ(first.last_errors.at("decode"), "a/topic: bad bytes");
  EXPECT_EQ(first.endpoint, pub.endpoint());
  EXPECT_EQ(first.topics, (std::vector<std::string>{"a/topic", "tester/status"}));
  const NodeStatus second = DecodeNodeStatus(sub.Receive(std::chrono::seconds(5))->body);
  EXPECT_EQ(second.state, NodeState::kStopping);
  EXPECT_EQ(second.seq, first.seq + 1);
}

TEST(HeartbeatTest, ListsEachTopicOnceAndRefusesARepeatedOne) {
  const Heartbeat heartbeat("tester", {"a/topic", "b/topic"}, 7);
  EXPECT_EQ(heartbeat.topics(), (std::vector<std::string>{"a/topic", "b/topic", "tester/status"}));
  // The status topic is the heartbeat's to add; a node passing it too is a mistake named at
  // construction, not a status listing it twice.
  try {
    Heartbeat twice("tester", {"a/topic", "tester/status"}, 7);
    ADD_FAILURE() << "a repeated status topic was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("\"tester/status\" listed twice"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(Heartbeat("tester", {"a/topic", "a/topic"}, 7), std::invalid_argument);
}

}  // namespace
}  // namespace kinema::msgs
