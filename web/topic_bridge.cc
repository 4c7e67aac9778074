#include "web/topic_bridge.h"

#include <algorithm>

#include "msgs/decode_error.h"
#include "msgs/robot_description.h"
#include "msgs/smpl_frame.h"
#include "msgs/topics.h"
#include "web/page_messages.h"

namespace kinema::web {
namespace {

bool EndsWith(const std::string& s, std::string_view suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix.data(), suffix.size()) == 0;
}

double Seconds(TopicBridge::Clock::duration d) { return std::chrono::duration<double>(d).count(); }

}  // namespace

PageMessage Text(std::string json) {
  PageMessage m;
  m.data = std::make_shared<const std::string>(std::move(json));
  return m;
}

PageMessage Binary(std::string bytes, std::string latest_key) {
  PageMessage m;
  m.binary = true;
  m.latest_key = std::move(latest_key);
  m.data = std::make_shared<const std::string>(std::move(bytes));
  return m;
}

TopicBridge::TopicBridge(const retarget::RobotModel& robot, bool read_only, double node_timeout_s)
    : robot_(robot), read_only_(read_only), node_timeout_s_(node_timeout_s), poses_(robot) {
  SetScene(MakeSceneMessages(robot, std::nullopt));
}

void TopicBridge::SetScene(SceneMessages scene) {
  scene_.clear();
  scene_.push_back(Text(std::move(scene.scene)));
  for (std::string& mesh : scene.meshes) scene_.push_back(Binary(std::move(mesh)));
  scene_.push_back(Binary(poses_.RestPose()));
}

void TopicBridge::Handle(const msgs::ReceivedMessage& message, Clock::time_point now,
                         std::vector<PageMessage>* out) {
  ++health_.counters.received;
  const std::string& topic = message.topic;
  const uint64_t lost_before = losses_.lost();
  try {
    if (topic == msgs::kSmplFrameTopic) {
      const msgs::SmplFrame frame = msgs::DecodeSmplFrame(message.body);
      const msgs::LossTracker::StreamPosition position{frame.stream, frame.frame,
                                                       frame.end_of_stream};
      losses_.Observe(topic, frame.incarnation, frame.seq, &position);
      HandleSmpl(frame, out);
    } else if (topic == msgs::kRobotFrameTopic) {
      const msgs::RobotFrame frame = msgs::DecodeRobotFrame(message.body);
      const msgs::LossTracker::StreamPosition position{frame.stream, frame.frame,
                                                       frame.end_of_stream};
      losses_.Observe(topic, frame.incarnation, frame.seq, &position);
      HandleRobotFrame(frame, out);
    } else if (topic == msgs::kRobotDescriptionTopic) {
      HandleDescription(msgs::DecodeRobotDescription(message.body), out);
    } else if (topic == msgs::kSimReportTopic) {
      const msgs::SimReport report = msgs::DecodeSimReport(message.body);
      PageMessage m = Text(ReportJson(report));
      Stream(report.stream).report = m;
      out->push_back(std::move(m));
    } else if (EndsWith(topic, "/status")) {
      HandleStatus(msgs::DecodeNodeStatus(message.body), now, out);
    }
  } catch (const msgs::DecodeError& e) {
    health_.RecordDecodeError(topic, e.what());  // counts it in dropped too
  }
  health_.counters.dropped += losses_.lost() - lost_before;  // lost on the way (seq gaps)
}

TopicBridge::StreamSeen& TopicBridge::Stream(const std::string& id) {
  auto it = streams_.find(id);
  if (it == streams_.end()) {
    if (streams_.size() >= kMaxStreams) {
      const auto oldest = std::min_element(
          streams_.begin(), streams_.end(),
          [](const auto& a, const auto& b) { return a.second.touched < b.second.touched; });
      prompts_.erase(oldest->first);
      streams_.erase(oldest);
    }
    it = streams_.emplace(id, StreamSeen{}).first;
  }
  it->second.touched = ++touch_;
  return it->second;
}

void TopicBridge::HandleSmpl(const msgs::SmplFrame& frame, std::vector<PageMessage>* out) {
  StreamSeen& s = Stream(frame.stream);
  const bool restarted = frame.frame == 0 || !s.last_smpl_frame;
  if (restarted) {
    s.segments.clear();
    s.origin = SmplOrigin(frame);
    s.end = PageMessage{};
    s.last_robot_frame.reset();
  } else if (frame.frame > *s.last_smpl_frame + 1) {
    out->push_back(Text(GapJson(std::string(msgs::kSmplFrameTopic), frame.stream,
                                *s.last_smpl_frame + 1, frame.frame - 1)));
  }
  s.last_smpl_frame = frame.frame;
  if (s.segments.empty() || s.segments.back().segment != frame.segment) {
    Segment segment{frame.segment, frame.frame, PromptText(frame.stream, frame.segment)};
    out->push_back(
        Text(SegmentJson(frame.stream, segment.segment, segment.first_frame, segment.text)));
    s.segments.push_back(std::move(segment));
  }
  s.smpl_pose = Binary(SmplPose(frame, s.origin), "smpl:" + frame.stream);
  out->push_back(s.smpl_pose);
}

void TopicBridge::HandleRobotFrame(const msgs::RobotFrame& frame, std::vector<PageMessage>* out) {
  StreamSeen& s = Stream(frame.stream);
  if (s.last_robot_frame && frame.frame > *s.last_robot_frame + 1) {
    out->push_back(Text(GapJson(std::string(msgs::kRobotFrameTopic), frame.stream,
                                *s.last_robot_frame + 1, frame.frame - 1)));
  }
  s.last_robot_frame = frame.frame;
  if (frame.end_of_stream) {
    s.end = Text(StreamEndJson(frame.stream, frame.frame, frame.end_reason));
    out->push_back(s.end);
  }
  try {
    s.robot_pose = Binary(poses_.RobotPose(frame), "pose:" + frame.stream);
  } catch (const std::invalid_argument& e) {
    ++health_.counters.dropped;
    health_.RecordError("robot_frame", e.what());
    if (!told_mismatch_) {
      told_mismatch_ = true;
      out->push_back(Text(NoticeJson(
          "error", std::string("robot frames are not for this console's robot model, so the "
                               "robot does not move: ") +
                       e.what() + " (start kinema_web with the retarget node's robot: --robot)")));
    }
    return;
  }
  out->push_back(s.robot_pose);
}

void TopicBridge::HandleDescription(const msgs::RobotDescription& description,
                                    std::vector<PageMessage>* out) {
  if (description_hash_ == description.model_hash) return;  // a re-publication
  description_hash_ = description.model_hash;
  SetScene(MakeSceneMessages(robot_, description_hash_));
  told_mismatch_ = false;
  if (description.model_hash != robot_.hash()) {
    told_mismatch_ = true;
    out->push_back(Text(NoticeJson(
        "error", "robot/description is for \"" + description.robot + "\" (model " +
                     description.model_hash + "), this console draws \"" + robot_.name() +
                     "\" (model " + robot_.hash() +
                     "): the robot does not move (start kinema_web with the retarget node's "
                     "robot: --robot)")));
  }
  AppendScene(out);
}

void TopicBridge::HandleStatus(const msgs::NodeStatus& status, Clock::time_point now,
                               std::vector<PageMessage>* out) {
  auto [it, first] = nodes_.try_emplace(status.node);
  NodeSeen& n = it->second;
  if (!first && status.incarnation != 0 && status.incarnation != n.status.incarnation) {
    ++n.restarts;
  }
  n.status = status;
  n.received = now;
  n.alive = true;
  out->push_back(Text(StatusJson(status, true, 0.0, n.restarts)));
}

void TopicBridge::Tick(Clock::time_point now, std::vector<PageMessage>* out) {
  for (auto& [name, n] : nodes_) {
    const double age = Seconds(now - n.received);
    if (n.alive && age > node_timeout_s_) {
      n.alive = false;
      out->push_back(Text(StatusJson(n.status, false, age, n.restarts)));
    }
  }
}

std::string TopicBridge::PromptText(const std::string& stream, uint32_t segment) const {
  const auto it = prompts_.find(stream);
  if (it == prompts_.end() || segment >= it->second.size()) return "";
  return it->second[segment];
}

void TopicBridge::NotePrompt(const msgs::MotionCommand& command) {
  std::vector<std::string>& texts = prompts_[command.stream];
  if (command.action == msgs::CommandAction::kStart) {
    texts.assign(1, command.text);
  } else if (command.action == msgs::CommandAction::kAppend) {
    // Segments this node did not send (another client's) keep their places.
    const auto s = streams_.find(command.stream);
    const size_t seen = s == streams_.end() || s->second.segments.empty()
                            ? 0
                            : s->second.segments.back().segment + 1;
    if (texts.size() < seen) texts.resize(seen);
    if (texts.size() < kMaxPromptsPerStream) texts.push_back(command.text);
  }
}

void TopicBridge::ForgetPrompt(const msgs::MotionCommand& command) {
  const auto it = prompts_.find(command.stream);
  if (it == prompts_.end() || it->second.empty()) return;
  if (command.action == msgs::CommandAction::kAppend && it->second.back() == command.text) {
    it->second.pop_back();
  } else if (command.action == msgs::CommandAction::kStart) {
    prompts_.erase(it);
  }
}

void TopicBridge::AppendScene(std::vector<PageMessage>* out) const {
  out->insert(out->end(), scene_.begin(), scene_.end());
}

std::vector<PageMessage> TopicBridge::Welcome(Clock::time_point now) const {
  std::vector<PageMessage> out;
  out.push_back(Text(HelloJson(read_only_, robot_.name())));
  AppendScene(&out);
  for (const auto& [name, n] : nodes_) {
    out.push_back(Text(StatusJson(n.status, n.alive, Seconds(now - n.received), n.restarts)));
  }
  for (const auto& [id, s] : streams_) {
    for (const Segment& segment : s.segments) {
      out.push_back(Text(SegmentJson(id, segment.segment, segment.first_frame, segment.text)));
    }
    for (const PageMessage* m : {&s.report, &s.end, &s.smpl_pose, &s.robot_pose}) {
      if (m->data) out.push_back(*m);
    }
  }
  return out;
}

}  // namespace kinema::web
