// The Python client printed in msgs/README.md, run as it stands (Debian's python3-msgpack and
// python3-zmq, nothing of ours), decodes a message of every type published by our transport.
#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>
#include <sstream>

#include "msgs/motion_command.h"
#include "msgs/node_status.h"
#include "msgs/robot_description.h"
#include "msgs/smpl_frame.h"
#include "msgs/transport.h"
#include "tests/support/child_process.h"

namespace kinema::msgs {
namespace {

std::string FirstPythonBlock(const std::string& markdown_path) {
  std::ifstream in(markdown_path);
  std::stringstream text;
  text << in.rdbuf();
  const std::string s = text.str();
  const size_t start = s.find("```python\n");
  const size_t end = s.find("```", start + 10);
  if (start == std::string::npos || end == std::string::npos) return "";
  return s.substr(start + 10, end - start - 10);
}

TEST(PythonClientTest, ReadmeClientDecodesEveryTopic) {
  const std::string script = FirstPythonBlock(std::string(KINEMA_SOURCE_DIR) + "/msgs/README.md");
  ASSERT_NE(script.find("import msgpack"), std::string::npos);
  const std::string path = "/tmp/kinema-python-client-" + std::to_string(::getpid()) + ".py";
  std::ofstream(path) << script;

  zmq::context_t context;
  Publisher pub(context, {"tcp://127.0.0.1:*"});
  kinema::testing::ChildProcess client({"/usr/bin/python3", path, "7", pub.endpoint()});
  ASSERT_TRUE(pub.WaitForSubscribers("", 1, std::chrono::seconds(20))) << client.stderr_text();

  SmplFrame frame;
  frame.stream = "py";
  frame.frame = 12;
  frame.segment = 1;
  for (int j = 0; j < kSmplJointCount; ++j) frame.local_rotations[4 * j] = 1.0f;
  frame.joint_positions[1] = 0.95f;
  RobotDescription description;
  description.robot = "kinema_humanoid";
  description.joint_names = {"left_hip_pitch", "left_knee"};
  description.lower_limits = {-2.5f, 0.0f};
  description.upper_limits = {2.5f, 2.8f};
  RobotFrame robot;
  robot.stream = "py";
  robot.frame = 12;
  robot.joint_positions = {0.1f, 0.2f};
  robot.joint_velocities = {0.0f, 0.0f};
  robot.root_position = {0.0f, 0.0f, 0.75f};
  SimReport report;
  report.stream = "py";
  report.frames = 90;
  report.passed = true;
  report.metrics = {{"max_penetration_m", 0.004}};
  NodeStatus status;
  status.node = "sim";
  status.state = NodeState::kRunning;
  MotionCommand command;
  command.stream = "py";
  command.text = "a person waves";
  pub.Publish("motion/smpl", Encode(frame));
  pub.Publish("robot/description", Encode(description));
  pub.Publish("robot/frame", Encode(robot));
  pub.Publish("sim/report", Encode(report));
  pub.Publish("sim/status", Encode(status));
  pub.Publish("x/command", Encode(command));
  pub.Publish("x/reply", Encode(CommandReply{true, "", "py", {}}));

  ASSERT_EQ(client.Wait(std::chrono::seconds(20)), 0) << client.stderr_text();
  const std::string out = client.stdout_text();
  EXPECT_NE(out.find("smpl_frame stream=py frame=12 segment=1 pelvis=[0.0, 0.949999988079071, "
                     "0.0] joints=22 eos=False"),
            std::string::npos)
      << out;
  EXPECT_NE(out.find("robot_description robot=kinema_humanoid joints=2 first=left_hip_pitch "
                     "limits=-2.5..2.5"),
            std::string::npos)
      << out;
  EXPECT_NE(out.find("robot_frame stream=py frame=12 joints=2 root=[0.0, 0.0, 0.75]"),
            std::string::npos)
      << out;
  EXPECT_NE(out.find("sim_report stream=py frames=90 passed=True metrics={'max_penetration_m': "
                     "0.004}"),
            std::string::npos)
      << out;
  EXPECT_NE(out.find("node_status node=sim state=running counters={'decode_errors': 0, "
                     "'dropped': 0, 'published': 0, 'received': 0}"),
            std::string::npos)
      << out;
  EXPECT_NE(out.find("x/command: motion_command"), std::string::npos) << out;
  EXPECT_NE(out.find("x/reply: command_reply"), std::string::npos) << out;
}

}  // namespace
}  // namespace kinema::msgs
