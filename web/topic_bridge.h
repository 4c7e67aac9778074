// The bridge's view of the topics: turns each received message into what every page is sent
// (web/README.md, "Protocol") and keeps what a page that connects later needs to catch up (the
// scene, each node's last status, the streams' segments, latest poses and reports).
//
// Bad input never stops it: a message that does not decode is counted (decode_errors) and its
// reason kept; a robot frame for another model than the node's MJCF is counted as dropped, and
// the page is told once why the robot does not move.
#pragma once

#include <chrono>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "msgs/loss_tracker.h"
#include "msgs/motion_command.h"
#include "msgs/node_status.h"
#include "msgs/runtime/heartbeat.h"
#include "msgs/transport.h"
#include "retarget/robot_model.h"
#include "web/pose_encoder.h"
#include "web/scene_message.h"

namespace kinema::web {

// One message for the pages. With a latest_key, only the newest message of that key matters:
// a page that falls behind skips the older ones.
struct PageMessage {
  bool binary = false;
  std::string latest_key;
  std::shared_ptr<const std::string> data;
};

PageMessage Text(std::string json);
PageMessage Binary(std::string bytes, std::string latest_key = "");

class TopicBridge {
 public:
  using Clock = std::chrono::steady_clock;

  // `robot` must outlive the bridge. `node_timeout_s`: a node whose last status is older is lost.
  TopicBridge(const retarget::RobotModel& robot, bool read_only, double node_timeout_s);

  // One message from the topics; what the pages are sent is appended to `out`.
  void Handle(const msgs::ReceivedMessage& message, Clock::time_point now,
              std::vector<PageMessage>* out);
  // The nodes that went silent since the last call: their "lost" status, appended to `out`.
  void Tick(Clock::time_point now, std::vector<PageMessage>* out);

  // A prompt about to go to the generation node through this node: its text names the stream's
  // next segment. Forget it when the node refuses it.
  void NotePrompt(const msgs::MotionCommand& command);
  void ForgetPrompt(const msgs::MotionCommand& command);

  // What a page that connects now is sent before anything else, in order.
  std::vector<PageMessage> Welcome(Clock::time_point now) const;

  const msgs::NodeHealth& health() const { return health_; }
  size_t streams() const { return streams_.size(); }

 private:
  struct NodeSeen {
    msgs::NodeStatus status;
    Clock::time_point received;
    uint64_t restarts = 0;
    bool alive = true;
  };
  struct Segment {
    uint32_t segment = 0;
    uint64_t first_frame = 0;
    std::string text;
  };
  struct StreamSeen {
    std::vector<Segment> segments;
    std::optional<uint64_t> last_smpl_frame, last_robot_frame;
    std::array<float, 2> origin{};
    PageMessage robot_pose, smpl_pose, report, end;
    uint64_t touched = 0;  // activity order, for forgetting the oldest streams
  };
  static constexpr size_t kMaxStreams = 64;
  static constexpr size_t kMaxPromptsPerStream = 256;

  StreamSeen& Stream(const std::string& id);
  void HandleSmpl(const msgs::SmplFrame& frame, std::vector<PageMessage>* out);
  void HandleRobotFrame(const msgs::RobotFrame& frame, std::vector<PageMessage>* out);
  void HandleDescription(const msgs::RobotDescription& description, std::vector<PageMessage>* out);
  void HandleStatus(const msgs::NodeStatus& status, Clock::time_point now,
                    std::vector<PageMessage>* out);
  void SetScene(SceneMessages scene);
  void AppendScene(std::vector<PageMessage>* out) const;
  std::string PromptText(const std::string& stream, uint32_t segment) const;

  const retarget::RobotModel& robot_;
  bool read_only_;
  double node_timeout_s_;
  PoseEncoder poses_;
  std::optional<std::string> description_hash_;
  std::vector<PageMessage> scene_;  // the scene, its meshes, the rest pose
  bool told_mismatch_ = false;
  std::map<std::string, NodeSeen> nodes_;
  std::map<std::string, StreamSeen> streams_;
  std::map<std::string, std::vector<std::string>> prompts_;  // stream -> text per segment
  uint64_t touch_ = 0;
  msgs::LossTracker losses_;
  msgs::NodeHealth health_;
};

}  // namespace kinema::web
