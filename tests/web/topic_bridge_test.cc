// The bridge from the topics to the pages, fed with real encoded messages: what each message
// becomes for the pages, what bad input is counted as, and what a late page is sent.
#include "web/topic_bridge.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "msgs/node_status.h"
#include "msgs/topics.h"
#include "tests/web/web_test_support.h"

namespace kinema::web {
namespace {

using nlohmann::json;
using Clock = TopicBridge::Clock;
using std::chrono::milliseconds;

msgs::ReceivedMessage Message(std::string_view topic, std::string body) {
  msgs::ReceivedMessage m;
  m.topic = std::string(topic);
  m.body = std::move(body);
  return m;
}

// The text messages of `out` as JSON, binary ones left out.
std::vector<json> Texts(const std::vector<PageMessage>& out) {
  std::vector<json> texts;
  for (const PageMessage& m : out) {
    if (!m.binary) texts.push_back(json::parse(*m.data));
  }
  return texts;
}

std::vector<json> OfType(const std::vector<PageMessage>& out, const std::string& type) {
  std::vector<json> found;
  for (const json& j : Texts(out)) {
    if (j["type"] == type) found.push_back(j);
  }
  return found;
}

msgs::NodeStatus Status(const std::string& node, uint64_t incarnation, uint64_t seq = 0) {
  msgs::NodeStatus s;
  s.node = node;
  s.pid = 4321;
  s.state = msgs::NodeState::kRunning;
  s.seq = seq;
  s.incarnation = incarnation;
  s.counters.received = 10;
  return s;
}

msgs::MotionCommand Prompt(msgs::CommandAction action, const std::string& stream,
                           const std::string& text) {
  msgs::MotionCommand c;
  c.action = action;
  c.stream = stream;
  c.text = text;
  return c;
}

class WebBridgeTest : public ::testing::Test {
 protected:
  void Handle(std::string_view topic, std::string body) {
    bridge_.Handle(Message(topic, std::move(body)), now_, &out_);
  }
  // Frames as their publishers send them: seq counts up per topic.
  void Smpl(msgs::SmplFrame frame) {
    frame.seq = smpl_seq_++;
    Handle(msgs::kSmplFrameTopic, Encode(frame));
  }
  void Robot(msgs::RobotFrame frame) {
    frame.seq = robot_seq_++;
    Handle(msgs::kRobotFrameTopic, Encode(frame));
  }
  std::vector<PageMessage> Take() { return std::exchange(out_, {}); }

  const retarget::RobotModel& robot_ = testing::Humanoid();
  TopicBridge bridge_{robot_, false, 3.0};
  Clock::time_point now_ = Clock::now();
  std::vector<PageMessage> out_;
  uint64_t smpl_seq_ = 0, robot_seq_ = 0;
};

TEST(WebBridgeSceneTest, ADescriptionOfTheRobotSendsTheSceneItsMeshesAndTheRestPose) {
  const retarget::RobotModel& g1 = testing::G1();
  TopicBridge bridge(g1, false, 3.0);
  std::vector<PageMessage> out;
  bridge.Handle(Message(msgs::kRobotDescriptionTopic, msgs::Encode(g1.Describe())), Clock::now(),
                &out);
  const int meshes = g1.model().nmesh;
  ASSERT_GT(meshes, 0);
  ASSERT_EQ(out.size(), static_cast<size_t>(1 + meshes + 1));
  ASSERT_FALSE(out[0].binary);
  const json scene = json::parse(*out[0].data);
  EXPECT_EQ(scene["type"], "scene");
  EXPECT_EQ(scene["matches"], true);
  EXPECT_EQ(scene["model_hash"], g1.hash());
  for (int k = 0; k < meshes; ++k) {
    ASSERT_TRUE(out[1 + k].binary);
    EXPECT_EQ(testing::ParseMesh(*out[1 + k].data).index, static_cast<uint32_t>(k));
    EXPECT_EQ(out[1 + k].latest_key, "") << "meshes are never skipped";
  }
  const testing::RobotPoseMessage rest = testing::ParseRobotPose(*out.back().data);
  EXPECT_EQ(rest.stream, "");
  EXPECT_EQ(rest.bodies, static_cast<uint32_t>(g1.model().nbody - 1));
  EXPECT_EQ(out.back().latest_key, "");

  // The same description again (latched re-publication): nothing new.
  out.clear();
  bridge.Handle(Message(msgs::kRobotDescriptionTopic, msgs::Encode(g1.Describe())), Clock::now(),
                &out);
  EXPECT_TRUE(out.empty());
  EXPECT_EQ(bridge.health().counters.received, 2u);
  EXPECT_EQ(bridge.health().counters.dropped, 0u);
}

TEST_F(WebBridgeTest, ADescriptionOfAnotherModelSendsAnErrorNotice) {
  msgs::RobotDescription other = robot_.Describe();
  other.robot = "someone_else";
  other.model_hash = "0123456789abcdef";
  Handle(msgs::kRobotDescriptionTopic, msgs::Encode(other));
  const std::vector<json> notices = OfType(out_, "notice");
  ASSERT_EQ(notices.size(), 1u);
  EXPECT_EQ(notices[0]["level"], "error");
  const std::string text = notices[0]["text"];
  EXPECT_NE(text.find("0123456789abcdef"), std::string::npos) << text;
  EXPECT_NE(text.find(robot_.hash()), std::string::npos) << text;
  EXPECT_NE(text.find("someone_else"), std::string::npos) << text;
  const std::vector<json> scenes = OfType(out_, "scene");
  ASSERT_EQ(scenes.size(), 1u);
  EXPECT_EQ(scenes[0]["matches"], false);

  // The right one after it: a scene that matches, no notice.
  Take();
  Handle(msgs::kRobotDescriptionTopic, msgs::Encode(robot_.Describe()));
  EXPECT_TRUE(OfType(out_, "notice").empty());
  ASSERT_EQ(OfType(out_, "scene").size(), 1u);
  EXPECT_EQ(OfType(out_, "scene")[0]["matches"], true);
}

TEST_F(WebBridgeTest, SegmentsCarryTheTextsOfThePromptsSentThroughThisNode) {
  bridge_.NotePrompt(Prompt(msgs::CommandAction::kStart, "walk", "walk forward"));
  for (uint64_t f = 0; f < 5; ++f) Smpl(testing::SmplFrameAt("walk", f, 0));
  bridge_.NotePrompt(Prompt(msgs::CommandAction::kAppend, "walk", "turn left"));
  for (uint64_t f = 5; f < 9; ++f) Smpl(testing::SmplFrameAt("walk", f, 1));
  // Another client's stream: its segments have no text here.
  for (uint64_t f = 0; f < 3; ++f) Smpl(testing::SmplFrameAt("other", f, 0));

  const std::vector<json> segments = OfType(out_, "segment");
  ASSERT_EQ(segments.size(), 3u);
  EXPECT_EQ(segments[0], json({{"type", "segment"},
                               {"stream", "walk"},
                               {"segment", 0},
                               {"first_frame", 0},
                               {"text", "walk forward"}}));
  EXPECT_EQ(segments[1], json({{"type", "segment"},
                               {"stream", "walk"},
                               {"segment", 1},
                               {"first_frame", 5},
                               {"text", "turn left"}}));
  EXPECT_EQ(segments[2]["stream"], "other");
  EXPECT_EQ(segments[2]["text"], "");

  // One smpl_pose per frame, newest-per-stream keyed.
  int poses = 0;
  for (const PageMessage& m : out_) {
    if (!m.binary) continue;
    const testing::SmplPoseMessage pose = testing::ParseSmplPose(*m.data);
    EXPECT_EQ(m.latest_key, "smpl:" + pose.stream);
    ++poses;
  }
  EXPECT_EQ(poses, 12);
  EXPECT_EQ(bridge_.streams(), 2u);
  EXPECT_EQ(bridge_.health().counters.dropped, 0u);
}

TEST_F(WebBridgeTest, ARefusedPromptIsForgotten) {
  bridge_.NotePrompt(Prompt(msgs::CommandAction::kStart, "walk", "walk forward"));
  Smpl(testing::SmplFrameAt("walk", 0, 0));
  const msgs::MotionCommand refused = Prompt(msgs::CommandAction::kAppend, "walk", "fly away");
  bridge_.NotePrompt(refused);
  bridge_.ForgetPrompt(refused);
  bridge_.NotePrompt(Prompt(msgs::CommandAction::kAppend, "walk", "sit down"));
  Smpl(testing::SmplFrameAt("walk", 1, 1));
  const std::vector<json> segments = OfType(out_, "segment");
  ASSERT_EQ(segments.size(), 2u);
  EXPECT_EQ(segments[1]["text"], "sit down");
}

TEST_F(WebBridgeTest, AFrameIndexJumpIsAGapWithTheMissingFrames) {
  // The messages of the missing frames were lost on the way: the seqs jump with the frames.
  for (uint64_t f : {0, 1, 2, 6}) {
    smpl_seq_ = f;
    Smpl(testing::SmplFrameAt("s", f, 0));
  }
  for (uint64_t f : {0, 1, 4}) {
    robot_seq_ = f;
    Robot(testing::ZeroFrame(robot_, "s", f));
  }
  const std::vector<json> gaps = OfType(out_, "gap");
  ASSERT_EQ(gaps.size(), 2u);
  EXPECT_EQ(gaps[0], json({{"type", "gap"},
                           {"topic", "motion/smpl"},
                           {"stream", "s"},
                           {"from_frame", 3},
                           {"to_frame", 5}}));
  EXPECT_EQ(gaps[1], json({{"type", "gap"},
                           {"topic", "robot/frame"},
                           {"stream", "s"},
                           {"from_frame", 2},
                           {"to_frame", 3}}));
  // The messages lost on the way are dropped (msgs/README.md).
  EXPECT_EQ(bridge_.health().counters.dropped, 3u + 2u);
  EXPECT_EQ(bridge_.health().counters.decode_errors, 0u);
  EXPECT_EQ(bridge_.health().counters.received, 7u);

  // A new stream of the same id from frame 0 is no gap.
  Take();
  Smpl(testing::SmplFrameAt("s", 0, 0));
  EXPECT_TRUE(OfType(out_, "gap").empty());
}

TEST_F(WebBridgeTest, RobotFramesArePosedAndTheEndOfStreamIsSent) {
  msgs::RobotFrame first = testing::ZeroFrame(robot_, "walk", 0, {1.0f, 2.0f, 0.75f});
  Robot(first);
  ASSERT_EQ(out_.size(), 1u);
  ASSERT_TRUE(out_[0].binary);
  EXPECT_EQ(out_[0].latest_key, "pose:walk");
  const testing::RobotPoseMessage pose = testing::ParseRobotPose(*out_[0].data);
  const std::array<float, 7>& root = pose.poses[robot_.root_body_id() - 1];
  EXPECT_FLOAT_EQ(root[0], 1.0f);
  EXPECT_FLOAT_EQ(root[1], 2.0f);
  EXPECT_FLOAT_EQ(root[2], 0.75f);

  Take();
  msgs::RobotFrame last = testing::ZeroFrame(robot_, "walk", 1);
  last.end_of_stream = true;
  last.end_reason = "replaced";
  Robot(last);
  const std::vector<json> ends = OfType(out_, "stream_end");
  ASSERT_EQ(ends.size(), 1u);
  EXPECT_EQ(
      ends[0],
      json({{"type", "stream_end"}, {"stream", "walk"}, {"frame", 1}, {"reason", "replaced"}}));
  EXPECT_EQ(out_.size(), 2u) << "and the last pose";
}

TEST_F(WebBridgeTest, RobotFramesOfAnotherModelAreDroppedWithOneNotice) {
  for (uint64_t f = 0; f < 3; ++f) {
    msgs::RobotFrame frame = testing::ZeroFrame(robot_, "s", f);
    frame.model_hash = "0123456789abcdef";
    Robot(frame);
  }
  ASSERT_EQ(out_.size(), 1u) << "one notice, no poses";
  EXPECT_EQ(OfType(out_, "notice").size(), 1u);
  EXPECT_EQ(bridge_.health().counters.dropped, 3u);
  EXPECT_EQ(bridge_.health().last_errors.count("robot_frame"), 1u);
}

TEST_F(WebBridgeTest, ANodeWhoseStatusStopsIsLostOnce) {
  Handle("generation/status", Encode(Status("generation", 5)));
  const std::vector<json> first = OfType(Take(), "status");
  ASSERT_EQ(first.size(), 1u);
  EXPECT_EQ(first[0]["node"], "generation");
  EXPECT_EQ(first[0]["state"], "running");
  EXPECT_EQ(first[0]["alive"], true);
  EXPECT_EQ(first[0]["restarts"], 0);
  EXPECT_EQ(first[0]["counters"]["received"], 10);

  bridge_.Tick(now_ + milliseconds(2900), &out_);
  EXPECT_TRUE(out_.empty()) << "not yet";
  bridge_.Tick(now_ + milliseconds(3100), &out_);
  const std::vector<json> lost = OfType(Take(), "status");
  ASSERT_EQ(lost.size(), 1u);
  EXPECT_EQ(lost[0]["node"], "generation");
  EXPECT_EQ(lost[0]["state"], "lost");
  EXPECT_EQ(lost[0]["alive"], false);
  EXPECT_NEAR(lost[0]["age_s"].get<double>(), 3.1, 1e-6);
  bridge_.Tick(now_ + milliseconds(9000), &out_);
  EXPECT_TRUE(out_.empty()) << "lost once";

  // It comes back.
  now_ += milliseconds(10000);
  Handle("generation/status", Encode(Status("generation", 5, 1)));
  EXPECT_EQ(OfType(Take(), "status")[0]["alive"], true);
}

TEST_F(WebBridgeTest, ANewIncarnationIsARestart) {
  Handle("sim/status", Encode(Status("sim", 11, 0)));
  Handle("sim/status", Encode(Status("sim", 11, 1)));
  Handle("sim/status", Encode(Status("sim", 12, 0)));
  Handle("sim/status", Encode(Status("sim", 12, 1)));
  Handle("sim/status", Encode(Status("sim", 0, 2)));  // one that does not say: no restart
  const std::vector<json> statuses = OfType(out_, "status");
  ASSERT_EQ(statuses.size(), 5u);
  EXPECT_EQ(statuses[0]["restarts"], 0);
  EXPECT_EQ(statuses[1]["restarts"], 0);
  EXPECT_EQ(statuses[2]["restarts"], 1);
  EXPECT_EQ(statuses[3]["restarts"], 1);
  EXPECT_EQ(statuses[4]["restarts"], 1);
}

TEST_F(WebBridgeTest, AnUndecodableBodyIsCountedAndNothingIsSent) {
  Handle(msgs::kRobotFrameTopic, "\x81\xa1x\x01");
  Handle(msgs::kSmplFrameTopic, "");
  Handle("retarget/status", "garbage");
  msgs::SimReport report;
  report.stream = "s";
  Handle(msgs::kSimReportTopic, Encode(report).substr(0, 10));  // cut short
  EXPECT_TRUE(out_.empty());
  const msgs::NodeHealth& h = bridge_.health();
  EXPECT_EQ(h.counters.received, 4u);
  EXPECT_EQ(h.counters.decode_errors, 4u);
  EXPECT_EQ(h.counters.dropped, 4u) << "each once (msgs/README.md: dropped, and decode_errors too)";
  ASSERT_EQ(h.last_errors.count("decode"), 1u);
  EXPECT_NE(h.last_errors.at("decode").find("sim/report"), std::string::npos)
      << h.last_errors.at("decode");
  // Topics the bridge does not show are ignored, not errors.
  Handle("robot/other", "whatever");
  EXPECT_TRUE(out_.empty());
  EXPECT_EQ(bridge_.health().counters.decode_errors, 4u);
}

TEST_F(WebBridgeTest, AReportIsSentAsItCame) {
  msgs::SimReport report;
  report.stream = "walk";
  report.seq = 2;
  report.frames = 30;
  report.metrics = {{"max_penetration_m", 0.002}};
  report.checks = {{"penetration", true}};
  report.rules = {{"penetration", {"max_penetration_m", 0.01, true, false}}};
  report.passed = true;
  Handle(msgs::kSimReportTopic, Encode(report));
  const std::vector<json> reports = OfType(out_, "report");
  ASSERT_EQ(reports.size(), 1u);
  EXPECT_EQ(reports[0]["stream"], "walk");
  EXPECT_EQ(reports[0]["limits"]["penetration"]["op"], "<=");
}

TEST_F(WebBridgeTest, ALatePageIsWelcomedWithEverythingItNeeds) {
  Handle(msgs::kRobotDescriptionTopic, msgs::Encode(robot_.Describe()));
  Handle("generation/status", Encode(Status("generation", 1)));
  Handle("sim/status", Encode(Status("sim", 2)));
  bridge_.NotePrompt(Prompt(msgs::CommandAction::kStart, "walk", "walk forward"));
  for (uint64_t f = 0; f < 4; ++f) {
    Smpl(testing::SmplFrameAt("walk", f, f < 2 ? 0 : 1));
    Robot(testing::ZeroFrame(robot_, "walk", f, {0.1f * f, 0.0f, 0.8f}));
  }
  msgs::SimReport first;
  first.stream = "walk";
  first.seq = 0;
  Handle(msgs::kSimReportTopic, Encode(first));
  msgs::SimReport latest = first;
  latest.seq = 1;
  latest.frames = 4;
  Handle(msgs::kSimReportTopic, Encode(latest));

  const std::vector<PageMessage> welcome = bridge_.Welcome(now_ + milliseconds(500));
  std::vector<std::string> kinds;  // "type" of each text, "bin<kind>" of each binary
  for (const PageMessage& m : welcome) {
    if (m.binary) {
      kinds.push_back("bin" + std::to_string(testing::KindOf(*m.data)));
    } else {
      kinds.push_back(json::parse(*m.data)["type"]);
    }
  }
  const int meshes = robot_.model().nmesh;
  std::vector<std::string> expected = {"hello", "scene"};
  for (int k = 0; k < meshes; ++k) expected.push_back("bin2");
  for (const char* kind :
       {"bin1", "status", "status", "segment", "segment", "report", "bin3", "bin1"}) {
    expected.push_back(kind);
  }
  EXPECT_EQ(kinds, expected);

  const json hello = json::parse(*welcome[0].data);
  EXPECT_EQ(hello["version"], 1);
  EXPECT_EQ(hello["read_only"], false);
  EXPECT_EQ(hello["robot"], robot_.name());
  EXPECT_EQ(json::parse(*welcome[1].data)["matches"], true);
  const std::vector<json> texts = Texts(welcome);
  const json& status = texts[2];
  EXPECT_EQ(status["node"], "generation");
  EXPECT_EQ(status["alive"], true);
  EXPECT_NEAR(status["age_s"].get<double>(), 0.5, 1e-6);
  EXPECT_EQ(texts[4]["text"], "walk forward");
  EXPECT_EQ(texts[5]["segment"], 1);
  EXPECT_EQ(texts[5]["first_frame"], 2);
  EXPECT_EQ(texts[6]["seq"], 1) << "the latest report";
  const testing::SmplPoseMessage smpl = testing::ParseSmplPose(*welcome[welcome.size() - 2].data);
  EXPECT_EQ(smpl.frame, 3u);
  EXPECT_EQ(welcome[welcome.size() - 2].latest_key, "smpl:walk");
  const testing::RobotPoseMessage pose = testing::ParseRobotPose(*welcome.back().data);
  EXPECT_EQ(pose.frame, 3u) << "the latest pose";
  EXPECT_FLOAT_EQ(pose.poses[robot_.root_body_id() - 1][0], 0.3f);
  EXPECT_EQ(welcome.back().latest_key, "pose:walk");

  // A read-only console says so.
  TopicBridge read_only(robot_, true, 3.0);
  EXPECT_EQ(json::parse(*read_only.Welcome(now_)[0].data)["read_only"], true);
}

TEST_F(WebBridgeTest, AnEndedStreamIsInTheWelcome) {
  msgs::RobotFrame last = testing::ZeroFrame(robot_, "done", 0);
  last.end_of_stream = true;
  Robot(last);
  const std::vector<json> texts = Texts(bridge_.Welcome(now_));
  ASSERT_FALSE(texts.empty());
  EXPECT_EQ(texts.back()["type"], "stream_end");
  EXPECT_EQ(texts.back()["stream"], "done");
}

}  // namespace
}  // namespace kinema::web
