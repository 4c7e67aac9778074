// kinema_sim as a user runs it: real processes, real sockets, real files.
#include "sim/node/sim_node.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "msgs/node_status.h"
#include "msgs/topics.h"
#include "msgs/transport.h"
#include "tests/sim/g1_motions.h"
#include "tests/support/child_process.h"

namespace kinema::sim {
namespace {

using kinema::testing::ChildProcess;
using std::chrono::milliseconds;
using std::chrono::seconds;

class SimNodeTest : public ::testing::Test {
 protected:
  SimNodeTest()
      : dir_("/tmp/kinema-sim-node-test-" + std::to_string(getpid())), robot_(testing::LoadG1()) {
    mkdir(dir_.c_str(), 0755);
  }
  ~SimNodeTest() override { std::system(("rm -rf " + dir_).c_str()); }

  std::vector<std::string> Command(const std::vector<std::string>& extra) {
    std::vector<std::string> argv = {KINEMA_SIM_BIN,     "--config",        testing::G1Config(),
                                     "--robot",          testing::G1Mjcf(), "--scene",
                                     testing::G1Scene(), "--set",           "render.enabled=false"};
    argv.insert(argv.end(), extra.begin(), extra.end());
    return argv;
  }
  std::string Csv(const std::string& name, const std::vector<MotionFrame>& frames) {
    const std::string path = dir_ + "/" + name;
    WriteMotionCsv(path, testing::JointNames(robot_), frames);
    return path;
  }
  static std::string ReadAll(const std::string& path) {
    std::ifstream in(path);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  }

  std::string dir_;
  SimRobot robot_;
};

TEST_F(SimNodeTest, ValidateReportsThePassingMotionAndExitsWithZero) {
  ChildProcess run(Command(
      {"validate", Csv("stand.csv", testing::StandMotion(robot_, 1.0)), "--out", dir_ + "/r"}));
  ASSERT_EQ(run.Wait(seconds(120)), 0) << run.stdout_text() << run.stderr_text();
  EXPECT_NE(run.stdout_text().find("stand: PASS, 31 frames"), std::string::npos)
      << run.stdout_text();
  const nlohmann::json j = nlohmann::json::parse(ReadAll(dir_ + "/r/report.json"));
  EXPECT_EQ(j["passed"], true);
  EXPECT_EQ(j["stream"], "stand");
}

TEST_F(SimNodeTest, ValidateExitsWithThreeWhenTheVerdictIsFail) {
  ChildProcess run(Command({"validate", Csv("fall.csv", testing::FloatingMotion(robot_))}));
  ASSERT_EQ(run.Wait(seconds(120)), kExitVerdictFailed) << run.stderr_text();
  EXPECT_NE(run.stdout_text().find("FAIL support_force"), std::string::npos) << run.stdout_text();
  EXPECT_NE(run.stdout_text().find("fail (advisory) no_fall"), std::string::npos)
      << run.stdout_text();
}

TEST_F(SimNodeTest, ValidateRefusesAFileForAnotherRobotWithAClearMessage) {
  const std::string path = dir_ + "/other.csv";
  std::ofstream(path) << "time,root_x,root_y,root_z,root_qw,root_qx,root_qy,root_qz,elbow\n";
  ChildProcess run(Command({"validate", path}));
  ASSERT_EQ(run.Wait(seconds(60)), 1);
  EXPECT_NE(run.stderr_text().find("not its joints: elbow"), std::string::npos)
      << run.stderr_text();
  ChildProcess bad_robot({KINEMA_SIM_BIN, "--robot", "/nonexistent.xml", "validate", path});
  EXPECT_EQ(bad_robot.Wait(seconds(30)), 2);  // a bad command line
}

TEST_F(SimNodeTest, WithoutEglThePicturesFailClearlyAndTheReportSaysWhy) {
  // GLVND finds no EGL vendor library: as on a machine without an EGL driver.
  std::vector<std::string> argv = {"/usr/bin/env",
                                   "__EGL_VENDOR_LIBRARY_FILENAMES=/nonexistent.json"};
  for (const std::string& a :
       Command({"--set", "render.enabled=true", "validate",
                Csv("stand.csv", testing::StandMotion(robot_, 0.3)), "--out", dir_ + "/no_egl"})) {
    argv.push_back(a);
  }
  ChildProcess run(argv);
  ASSERT_EQ(run.Wait(seconds(120)), 1) << run.stdout_text();
  EXPECT_NE(run.stderr_text().find("EGL"), std::string::npos) << run.stderr_text();
  EXPECT_NE(run.stderr_text().find("render.enabled: false"), std::string::npos)
      << run.stderr_text();
  EXPECT_NE(ReadAll(dir_ + "/no_egl/report.md").find("pictures not rendered"), std::string::npos);
}

TEST_F(SimNodeTest, StreamsReportsPerStreamAndCountsWhatItCannotUse) {
  const std::string retarget_endpoint = "ipc://" + dir_ + "/retarget.pub";
  const std::string sim_endpoint = "ipc://" + dir_ + "/sim.pub";
  zmq::context_t context;
  msgs::Publisher retarget(context, {retarget_endpoint});
  msgs::Subscriber sim(context, {{sim_endpoint}, {"sim/"}});
  ChildProcess node(Command({"--set", "network.retarget_endpoint=" + retarget_endpoint, "--set",
                             "network.pub_endpoint=" + sim_endpoint, "--set",
                             "stream.realtime=false", "--set", "physics.assisted=false", "run"}));
  // Handshakes, no sleeps: the node subscribes to us, and its heartbeat reaches us.
  ASSERT_TRUE(retarget.WaitForSubscribers(msgs::kRobotFrameTopic, 1, seconds(60)))
      << node.stderr_text();
  const auto receive = [&](const std::string& topic, auto&& accept) {
    const auto deadline = std::chrono::steady_clock::now() + seconds(60);
    while (std::chrono::steady_clock::now() < deadline) {
      retarget.ProcessSubscriptions();
      std::optional<msgs::ReceivedMessage> m = sim.Receive(milliseconds(20));
      if (m && m->topic == topic && accept(m->body)) return true;
    }
    return false;
  };
  std::vector<std::string> topics;
  ASSERT_TRUE(receive("sim/status", [&](const std::string& body) {
    topics = msgs::DecodeNodeStatus(body).topics;
    return true;
  })) << node.stderr_text();
  EXPECT_EQ(topics, (std::vector<std::string>{"sim/report", "sim/status"})) << "each once";
  retarget.PublishLatched(msgs::kRobotDescriptionTopic, msgs::Encode(robot_.robot().Describe()));

  const auto publish_stream = [&](const std::string& stream, int count, bool faults) {
    const std::vector<MotionFrame> frames = testing::StandMotion(robot_, (count - 1) / 30.0);
    for (int i = 0; i < count; ++i) {
      msgs::RobotFrame f = testing::ToRobotFrame(robot_, frames[i], i, stream);
      if (faults && (i == 5 || i == 6)) f.model_hash = "0123456789abcdef";
      if (faults && i == 7) f.joint_positions[3] = std::nanf("");  // the decoder refuses it
      if (faults && i == 8) {                                      // one joint short
        f.joint_positions.pop_back();
        f.joint_velocities.pop_back();
      }
      f.end_of_stream = i + 1 == count;
      if (faults && i == 10) retarget.Publish(msgs::kRobotFrameTopic, "\x81\xa1x\x01");
      retarget.Publish(msgs::kRobotFrameTopic, msgs::Encode(f));
      retarget.ProcessSubscriptions();
    }
  };
  const auto final_report = [&](const std::string& stream, msgs::SimReport* out) {
    return receive("sim/report", [&](const std::string& body) {
      const msgs::SimReport r = msgs::DecodeSimReport(body);
      if (r.stream != stream || !r.final) return false;
      *out = r;
      return true;
    });
  };

  publish_stream("one", 30, true);
  msgs::SimReport one;
  ASSERT_TRUE(final_report("one", &one)) << node.stderr_text();
  // 30 frames: 2 for another robot, 1 NaN, 1 one joint short; and one undecodable message.
  EXPECT_EQ(one.frames, 26u);
  EXPECT_FALSE(one.passed);
  EXPECT_FALSE(one.checks.at("input_valid"));
  EXPECT_TRUE(one.checks.at("penetration"));  // the frames it used are still checked
  EXPECT_EQ(one.metrics.at("input_hash_mismatch"), 2);
  EXPECT_EQ(one.metrics.at("input_joint_count"), 1);
  EXPECT_EQ(one.metrics.at("input_decode_errors"), 2);  // the garbage and the NaN frame

  // A description for another robot is reported in the node's status, not fatal.
  msgs::RobotDescription other = robot_.robot().Describe();
  other.model_hash = "0123456789abcdef";
  retarget.PublishLatched(msgs::kRobotDescriptionTopic, msgs::Encode(other));
  EXPECT_TRUE(receive("sim/status", [](const std::string& body) {
    return msgs::DecodeNodeStatus(body).last_errors.count("description") == 1;
  })) << node.stderr_text();

  const auto steady_ns = [] {
    return static_cast<uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                     std::chrono::steady_clock::now().time_since_epoch())
                                     .count());
  };
  const uint64_t before_two = steady_ns();
  publish_stream("two", 30, false);
  msgs::SimReport two;
  ASSERT_TRUE(final_report("two", &two)) << node.stderr_text();
  EXPECT_EQ(two.frames, 30u);
  EXPECT_TRUE(two.passed);
  // The status says when stream two's first frame was applied (what the end-to-end benchmark
  // measures prompt latency with), on this host's steady clock.
  uint64_t applied = 0;
  EXPECT_TRUE(receive("sim/status", [&](const std::string& body) {
    const auto extra = msgs::DecodeNodeStatus(body).counters.extra;
    if (!extra.count("streams_applied") || extra.at("streams_applied") != 2) return false;
    applied = extra.at("first_frame_applied_t_mono_ns");
    return true;
  })) << node.stderr_text();
  EXPECT_GE(applied, before_two);
  EXPECT_LE(applied, steady_ns());

  node.Signal(SIGTERM);
  EXPECT_EQ(node.Wait(seconds(30)), 0) << node.stderr_text();
}

// Real motion capture (the shared hopping clip), retargeted onto the project's humanoid by
// kinema_retarget, passes the whole verdict: the dynamic feasibility checks are calibrated so
// that real motion does, while the open-loop physics checks it fails are advisory.
TEST(SimRealClipTest, TheRetargetedRealClipPassesOnKinemaHumanoid) {
  const std::string dir = "/tmp/kinema-sim-real-clip-" + std::to_string(getpid());
  mkdir(dir.c_str(), 0755);
  const std::string robot = std::string(KINEMA_SOURCE_DIR) + "/assets/robots/kinema_humanoid/";
  ChildProcess retarget({KINEMA_RETARGET_BIN, "--config", robot + "retarget.yaml", "batch",
                         std::string(KINEMA_SHARED_DIR) + "/data/clip_000000_272.npy",
                         dir + "/clip.csv"});
  ASSERT_EQ(retarget.Wait(seconds(120)), 0) << retarget.stderr_text();
  ChildProcess sim({KINEMA_SIM_BIN, "--config", robot + "sim.yaml", "--robot",
                    robot + "kinema_humanoid.xml", "--scene", robot + "scene.xml", "--set",
                    "render.enabled=false", "validate", dir + "/clip.csv", "--out", dir + "/r"});
  const int status = sim.Wait(seconds(120));
  std::ifstream in(dir + "/r/report.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  std::system(("rm -rf " + dir).c_str());
  ASSERT_EQ(status, 0) << sim.stdout_text() << sim.stderr_text();
  std::map<std::string, nlohmann::json> checks;
  for (const auto& c : j["checks"]) checks[c["name"]] = c;
  EXPECT_TRUE(checks.at("support_force")["passed"].get<bool>());
  EXPECT_TRUE(checks.at("zmp")["passed"].get<bool>());
  EXPECT_GT(j["metrics"]["dynamics_flight_frames"].get<double>(), 50) << "it hops: real flight";
  EXPECT_FALSE(checks.at("no_fall")["passed"].get<bool>()) << "open loop, it falls";
  EXPECT_TRUE(checks.at("no_fall")["advisory"].get<bool>());
}

}  // namespace
}  // namespace kinema::sim
