// kinema_web as a user runs it: a real process fed by real topics over ipc://, a page on its
// WebSocket, its commands answered by a real command server.
#include "web/web_node.h"

#include <gtest/gtest.h>
#include <signal.h>

#include <atomic>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "msgs/motion_command.h"
#include "msgs/node_status.h"
#include "msgs/topics.h"
#include "msgs/transport.h"
#include "tests/support/child_process.h"
#include "tests/support/temp_dir.h"
#include "tests/web/web_client.h"
#include "tests/web/web_test_support.h"

namespace kinema::web {
namespace {

using kinema::testing::ChildProcess;
using kinema::testing::TempDir;
using nlohmann::json;
using std::chrono::milliseconds;
using std::chrono::seconds;
using testing::WsClient;
using testing::WsMessage;
using Clock = std::chrono::steady_clock;

class WebNodeTest : public ::testing::Test {
 protected:
  WebNodeTest() : dir_("kinema-web-node") {}

  std::string Endpoint(const std::string& name) const {
    return "ipc://" + dir_.path() + "/" + name;
  }

  std::vector<std::string> Command(const std::vector<std::string>& extra = {}) const {
    std::vector<std::string> argv = {KINEMA_WEB_BIN,
                                     "--robot",
                                     testing::HumanoidDir(),
                                     "--set",
                                     "web.port=0",
                                     "--set",
                                     "network.generation_endpoint=" + Endpoint("generation.pub"),
                                     "--set",
                                     "network.retarget_endpoint=" + Endpoint("retarget.pub"),
                                     "--set",
                                     "network.sim_endpoint=" + Endpoint("sim.pub"),
                                     "--set",
                                     "network.command_endpoint=" + Endpoint("generation.cmd"),
                                     "--set",
                                     "network.command_timeout_s=2",
                                     "--set",
                                     "network.pub_endpoint=" + Endpoint("web.pub")};
    argv.insert(argv.end(), extra.begin(), extra.end());
    return argv;
  }

  // The port of the URL the node logs ("serving http://127.0.0.1:PORT/"); 0 if it did not.
  static int ServingPort(ChildProcess* node) {
    const std::string prefix = "serving http://127.0.0.1:";
    if (!node->WaitForStderr(prefix, seconds(20))) return 0;
    if (!node->WaitForStderr("/ for robot", seconds(5))) return 0;
    const std::string& log = node->stderr_text();
    return std::atoi(log.c_str() + log.find(prefix) + prefix.size());
  }

  TempDir dir_;
};

// Reads the page's messages until `accept` takes one (true), the page closes or `timeout`.
bool ReadUntil(WsClient* page, const std::function<bool(const WsMessage&)>& accept,
               milliseconds timeout = seconds(5)) {
  const Clock::time_point deadline = Clock::now() + timeout;
  while (Clock::now() < deadline) {
    const auto left = std::chrono::duration_cast<milliseconds>(deadline - Clock::now());
    const std::optional<WsMessage> m = page->Read(std::max(left, milliseconds(1)));
    if (!m) return false;
    if (accept(*m)) return true;
  }
  return false;
}

// Accepts the first text message of `type`, kept in `out`.
std::function<bool(const WsMessage&)> TextOfType(
    const std::string& type, json* out,
    const std::function<bool(const json&)>& also = [](const json&) { return true; }) {
  return [type, out, also](const WsMessage& m) {
    if (m.binary) return false;
    json j = json::parse(m.data);
    if (j["type"] != type || !also(j)) return false;
    *out = std::move(j);
    return true;
  };
}

TEST_F(WebNodeTest, APageSeesTheTopicsAndItsCommandsAreAnswered) {
  const retarget::RobotModel& robot = testing::Humanoid();
  zmq::context_t context;
  msgs::Publisher generation(context, {Endpoint("generation.pub")});
  msgs::Publisher retarget(context, {Endpoint("retarget.pub")});
  msgs::Publisher sim(context, {Endpoint("sim.pub")});
  msgs::CommandServer commands(context, Endpoint("generation.cmd"));

  ChildProcess node(Command());
  const int port = ServingPort(&node);
  ASSERT_GT(port, 0) << node.stderr_text();
  for (msgs::Publisher* p : {&generation, &retarget, &sim}) {
    ASSERT_TRUE(p->WaitForSubscribers("", 1, seconds(10))) << node.stderr_text();
  }

  WsClient page(port);
  ASSERT_TRUE(page.ok()) << page.error();
  std::optional<WsMessage> first = page.Read();
  ASSERT_TRUE(first.has_value()) << page.error();
  const json hello = json::parse(first->data);
  EXPECT_EQ(hello["type"], "hello");
  EXPECT_EQ(hello["version"], 1);
  EXPECT_EQ(hello["read_only"], false);
  EXPECT_EQ(hello["robot"], robot.name());
  json scene;
  ASSERT_TRUE(ReadUntil(&page, TextOfType("scene", &scene))) << page.error();
  EXPECT_TRUE(scene["matches"].is_null()) << "no description yet";
  EXPECT_EQ(scene["model_hash"], robot.hash());

  // The retarget node's description: the same model, so the scene matches.
  retarget.PublishLatched(msgs::kRobotDescriptionTopic, msgs::Encode(robot.Describe()));
  ASSERT_TRUE(ReadUntil(&page, TextOfType("scene", &scene))) << page.error();
  EXPECT_EQ(scene["matches"], true);
  const int root_body = scene["root_body"];
  EXPECT_EQ(scene["bodies"][root_body]["name"], robot.root_body());

  // Frames, a report and a status.
  std::vector<msgs::RobotFrame> frames;
  for (uint64_t f = 0; f < 5; ++f) {
    msgs::RobotFrame frame =
        testing::ZeroFrame(robot, "walk", f, {0.1f * f + 0.05f, -0.2f, 0.8f + 0.01f * f});
    frame.joint_positions[0] = 0.1f * f;
    frames.push_back(frame);
    retarget.Publish(msgs::kRobotFrameTopic, msgs::Encode(frame));
    retarget.ProcessSubscriptions();
  }
  msgs::SimReport report;
  report.stream = "walk";
  report.seq = 3;
  report.frames = 5;
  report.passed = true;
  report.metrics = {{"max_penetration_m", 0.001}};
  report.checks = {{"penetration", true}};
  report.rules = {{"penetration", {"max_penetration_m", 0.01, true, false}}};
  sim.Publish(msgs::kSimReportTopic, msgs::Encode(report));
  msgs::NodeStatus status;
  status.node = "generation";
  status.pid = 77;
  status.state = msgs::NodeState::kDegraded;
  status.incarnation = 5;
  status.counters.extra["underruns"] = 3;
  generation.Publish(msgs::StatusTopic("generation"), msgs::Encode(status));

  bool newest_pose = false, got_report = false, got_status = false;
  int poses = 0;
  ASSERT_TRUE(ReadUntil(&page,
                        [&](const WsMessage& m) {
                          if (m.binary) {
                            if (testing::KindOf(m.data) != 1) return false;
                            const testing::RobotPoseMessage pose = testing::ParseRobotPose(m.data);
                            if (pose.stream != "walk") return false;  // the rest pose
                            ++poses;
                            EXPECT_LT(pose.frame, frames.size());
                            EXPECT_EQ(pose.bodies, static_cast<uint32_t>(robot.model().nbody - 1));
                            const msgs::RobotFrame& frame = frames.at(pose.frame);
                            for (int k = 0; k < 3; ++k) {
                              EXPECT_FLOAT_EQ(pose.poses[root_body][k], frame.root_position[k])
                                  << pose.frame;
                            }
                            newest_pose = newest_pose || pose.frame == 4;
                          } else {
                            const json j = json::parse(m.data);
                            if (j["type"] == "report") {
                              got_report = true;
                              EXPECT_EQ(j["stream"], "walk");
                              EXPECT_EQ(j["seq"], 3);
                              EXPECT_EQ(j["limits"]["penetration"]["op"], "<=");
                              EXPECT_EQ(j["limits"]["penetration"]["metric"], "max_penetration_m");
                            } else if (j["type"] == "status" && j["node"] == "generation") {
                              got_status = true;
                              EXPECT_EQ(j["state"], "degraded");
                              EXPECT_EQ(j["alive"], true);
                              EXPECT_EQ(j["pid"], 77);
                              EXPECT_EQ(j["counters"]["underruns"], 3);
                            }
                          }
                          return newest_pose && got_report && got_status;
                        }))
      << page.error() << " pose " << newest_pose << " report " << got_report << " status "
      << got_status;
  EXPECT_GE(poses, 1);

  // A command from the page reaches the generation node's endpoint; its reply comes back.
  std::string received_text;
  std::thread serving([&] {
    commands.ServeOne(
        seconds(5),
        [&](std::string_view request) {
          const msgs::MotionCommand c = msgs::DecodeMotionCommand(request);
          received_text = c.text;
          return msgs::Encode(msgs::CommandReply{true, "", c.stream, {"zorp"}});
        },
        [](const std::string& reason) {
          return msgs::Encode(msgs::CommandReply{false, reason, "", {}});
        });
  });
  ASSERT_TRUE(page.SendText(
      R"({"type": "command", "id": 42, "action": "start", "stream": "walk_2", "text": "walk zorp"})"));
  json reply;
  const bool replied = ReadUntil(&page, TextOfType("reply", &reply));
  serving.join();
  ASSERT_TRUE(replied) << page.error() << node.stderr_text();
  EXPECT_EQ(received_text, "walk zorp");
  EXPECT_EQ(reply["id"], 42);
  EXPECT_EQ(reply["accepted"], true);
  EXPECT_EQ(reply["stream"], "walk_2");
  EXPECT_EQ(reply["unknown_words"], json({"zorp"}));

  // Requests it cannot read are answered with their id; pings with a pong.
  ASSERT_TRUE(page.SendText(R"({"type": "command", "id": 43, "action": "start", "stream": "bad id!",
                               "text": "walk"})"));
  json error;
  ASSERT_TRUE(ReadUntil(&page, TextOfType("error", &error))) << page.error();
  EXPECT_EQ(error["id"], 43);
  EXPECT_NE(error["reason"].get<std::string>().find("stream"), std::string::npos) << error;
  ASSERT_TRUE(page.SendText(R"({"type": "ping", "id": 44})"));
  json pong;
  ASSERT_TRUE(ReadUntil(&page, TextOfType("pong", &pong))) << page.error();
  EXPECT_EQ(pong["id"], 44);

  // The node's own heartbeat reaches the page too, with the page counted.
  json web_status;
  ASSERT_TRUE(ReadUntil(
      &page, TextOfType("status", &web_status, [](const json& j) { return j["node"] == "web"; }),
      seconds(3)))
      << page.error();
  EXPECT_EQ(web_status["counters"]["clients"], 1);

  node.Signal(SIGTERM);
  EXPECT_EQ(node.Wait(seconds(5)), 0) << node.stderr_text();
  EXPECT_NE(node.stderr_text().find("stopping"), std::string::npos) << node.stderr_text();
}

TEST_F(WebNodeTest, AReadOnlyConsoleSendsNoCommands) {
  zmq::context_t context;
  ChildProcess node(Command({"--set", "web.read_only=true"}));
  const int port = ServingPort(&node);
  ASSERT_GT(port, 0) << node.stderr_text();
  WsClient page(port);
  ASSERT_TRUE(page.ok()) << page.error();
  json hello;
  ASSERT_TRUE(ReadUntil(&page, TextOfType("hello", &hello))) << page.error();
  EXPECT_EQ(hello["read_only"], true);
  ASSERT_TRUE(page.SendText(
      R"({"type": "command", "id": 1, "action": "start", "stream": "s", "text": "walk"})"));
  json reply;
  ASSERT_TRUE(ReadUntil(&page, TextOfType("reply", &reply))) << page.error();
  EXPECT_EQ(reply["id"], 1);
  EXPECT_EQ(reply["accepted"], false);
  EXPECT_NE(reply["reason"].get<std::string>().find("read-only"), std::string::npos) << reply;
  node.Signal(SIGTERM);
  EXPECT_EQ(node.Wait(seconds(5)), 0) << node.stderr_text();
}

TEST_F(WebNodeTest, ACommandNobodyAnswersIsReportedAsSuch) {
  ChildProcess node(Command({"--set", "network.command_timeout_s=0.3"}));
  const int port = ServingPort(&node);
  ASSERT_GT(port, 0) << node.stderr_text();
  WsClient page(port);
  ASSERT_TRUE(page.ok()) << page.error();
  ASSERT_TRUE(page.SendText(R"({"type": "command", "id": 5, "action": "stop", "stream": "s"})"));
  json reply;
  ASSERT_TRUE(ReadUntil(&page, TextOfType("reply", &reply))) << page.error();
  EXPECT_EQ(reply["id"], 5);
  EXPECT_EQ(reply["accepted"], false);
  EXPECT_NE(reply["reason"].get<std::string>().find("did not answer"), std::string::npos) << reply;
  node.Signal(SIGTERM);
  EXPECT_EQ(node.Wait(seconds(5)), 0) << node.stderr_text();
}

TEST_F(WebNodeTest, ABadConfigurationIsABadCommandLine) {
  ChildProcess no_robot({KINEMA_WEB_BIN, "--set", "web.port=0"});
  EXPECT_EQ(no_robot.Wait(seconds(10)), 2);
  EXPECT_NE(no_robot.stderr_text().find("--robot"), std::string::npos) << no_robot.stderr_text();
  ChildProcess remote(Command({"--set", "web.bind=0.0.0.0"}));
  EXPECT_EQ(remote.Wait(seconds(10)), 2);
  EXPECT_NE(remote.stderr_text().find("web.bind"), std::string::npos) << remote.stderr_text();
}

}  // namespace
}  // namespace kinema::web
