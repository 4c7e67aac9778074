#include "msgs/runtime/dependency_check.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <string>

namespace kinema::msgs {
namespace {

std::string IpcEndpoint(const std::string& name) {
  return "ipc:///tmp/kinema-test-" + std::to_string(::getpid()) + "-" + name;
}

TEST(PubSubRoundTripTest, IpcDeliversEveryMessageInOrderAfterHandshake) {
  zmq::context_t context;
  const PubSubResult r =
      RunPubSubRoundTrip(context, IpcEndpoint("pubsub"), 2000, std::chrono::seconds(10));
  EXPECT_EQ(r.error, "");
  EXPECT_EQ(r.sent, 2000);
  EXPECT_EQ(r.received, 2000);
  EXPECT_TRUE(r.in_order);
  EXPECT_TRUE(r.payload_intact);
}

TEST(PubSubRoundTripTest, TcpLoopbackOnEphemeralPort) {
  zmq::context_t context;
  const PubSubResult r =
      RunPubSubRoundTrip(context, "tcp://127.0.0.1:*", 500, std::chrono::seconds(10));
  EXPECT_EQ(r.error, "");
  EXPECT_EQ(r.received, 500);
  EXPECT_TRUE(r.in_order);
}

TEST(PubSubRoundTripTest, UnbindableEndpointIsReportedNotThrown) {
  zmq::context_t context;
  const PubSubResult r = RunPubSubRoundTrip(context, "ipc:///nonexistent-kinema-dir/socket", 1,
                                            std::chrono::milliseconds(200));
  EXPECT_NE(r.error.find("publisher"), std::string::npos) << r.error;
  EXPECT_EQ(r.received, 0);
}

TEST(MsgsDependencyCheckTest, EveryCheckPasses) {
  zmq::context_t context;
  const std::vector<DependencyCheck> checks = CheckDependencies(context);
  ASSERT_EQ(checks.size(), 6u);
  for (const DependencyCheck& c : checks) {
    EXPECT_TRUE(c.ok) << c.name << " " << c.version << ": " << c.detail;
    EXPECT_FALSE(c.version.empty()) << c.name;
  }
}

}  // namespace
}  // namespace kinema::msgs
