// The retarget node: subscribes to motion/smpl, retargets every stream with its own workspace,
// publishes robot/frame, the latched robot/description and the retarget/status heartbeat.
//
//   motion/smpl (SmplFrame) ──▶ [RetargetNode] ──▶ robot/frame (RobotFrame, one per input frame)
//                                            └──▶ robot/description (latched, re-sent
//                                                 periodically with a new seq)
//                                            └──▶ retarget/status (NodeStatus, 1 Hz)
//
// Streams: a workspace (StreamRetargeter) is created on a stream's first frame and dropped after
// its end-of-stream frame or when it has been idle for stream_timeout_s. Every stream ends
// downstream with exactly one end-of-stream frame: its source's (carrying the source's
// end_reason), or, when the source went silent (its producer died or was cut off), one made here
// after the frames its balance filter held (with balance on, frame k goes out when frame
// k + balance.preview_frames has come): the last pose once more, one frame later, with end_reason
// "producer lost: ...". The same happens when a stream's frame 0 comes again (a restarted
// producer, or a client that started the id anew): the old stream ends ("producer lost" if the
// producer's incarnation changed, "replaced" otherwise) before the new one starts. A stream seen
// first at a frame other than 0 is accepted (it starts there) and noted. At most max_streams
// streams are served at once; frames of further streams are dropped and counted.
//
// Bad input never stops the node: a message that does not decode is counted in decode_errors
// (and dropped); a frame Retarget rejects (e.g. a position beyond 1e4 m), a frame of a stream
// over capacity, a frame lost in a sequence gap and a robot frame the publisher refused are
// counted in dropped. Gaps are found from
// the publisher's seq on motion/smpl and from each stream's frame index, logged, and described in
// the status's errors ("gap"); the frame after a gap is retargeted as it is (its velocity spans
// the gap), never interpolated.
//
// Modes: "reliable" retargets every frame in arrival order; "latest" (real time, for a consumer
// that only wants the newest pose) drains the queue and retargets only the newest frame of each
// stream (and every end-of-stream frame), counting the skipped ones in the status's own
// counter frames_superseded (skipped by design, so not dropped).
//
// Threading: one thread; the sockets belong to the thread that runs the node.
#pragma once

#include <spdlog/logger.h>

#include <chrono>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>
#include <zmq.hpp>

#include "msgs/loss_tracker.h"
#include "msgs/runtime/config.h"
#include "msgs/runtime/heartbeat.h"
#include "msgs/runtime/node_context.h"
#include "msgs/topics.h"
#include "retarget/ik/retarget.h"
#include "retarget/ik/stream_retargeter.h"

namespace kinema::retarget {

struct RetargetNodeConfig {
  std::vector<std::string> input_endpoints = {msgs::kGenerationPubEndpoint};  // motion/smpl
  std::string pub_endpoint = msgs::kRetargetPubEndpoint;  // bind: robot/*, retarget/status
  bool allow_remote = false;          // permit binding a non-loopback tcp address
  bool latest_only = false;           // mode "latest" (true) or "reliable" (false)
  int receive_hwm = 1000;             // messages queued before newer ones are lost
  int send_hwm = 1000;                // messages queued per subscriber before it loses them
  double stream_timeout_s = 2.0;      // s: a stream idle this long ends ("producer lost")
  int max_streams = 16;               // streams served at once
  double description_period_s = 1.0;  // s between re-publications of robot/description
  double heartbeat_period_s = 1.0;    // s between retarget/status heartbeats
};

// Reads the "node" section of a config (the robot's retarget.yaml, which may carry it):
// input_endpoints, pub_endpoint, allow_remote, mode (reliable | latest), receive_hwm, send_hwm,
// stream_timeout_s, max_streams, description_period_s, heartbeat_period_s. Throws
// msgs::ConfigError for unknown keys, wrong types and out-of-range values.
RetargetNodeConfig ParseNodeConfig(const msgs::Config& config, const std::string& source);

// The node's message handling, without sockets of its own (tests drive it directly).
class RetargetNode {
 public:
  // `model` must outlive the node. `incarnation`: the node process's (NodeContext), carried by
  // every robot frame.
  RetargetNode(const RetargetModel& model, RetargetNodeConfig config,
               std::shared_ptr<spdlog::logger> logger, uint64_t incarnation = 0);

  // Handles one received message: decodes it, retargets it (or queues it in "latest" mode) and
  // publishes the robot frame on `publisher`. Never throws for any content of `message`.
  void Handle(const msgs::ReceivedMessage& message, msgs::Publisher& publisher);
  // "latest" mode: retargets the newest queued frame of each stream. A no-op in reliable mode.
  void Flush(msgs::Publisher& publisher);
  // Publishes every frame the streams' balance filters hold (the node is stopping); the streams
  // stay.
  void FlushStreams(msgs::Publisher& publisher);
  // Ends the streams idle for longer than stream_timeout_s at `now`: publishes the frames their
  // balance filter still held, then an end-of-stream frame with end_reason "producer lost: ...".
  void ExpireStreams(std::chrono::steady_clock::time_point now, msgs::Publisher& publisher);

  const msgs::NodeHealth& health() const { return health_; }
  size_t active_streams() const { return streams_.size(); }
  uint64_t frames_published() const { return published_frames_; }
  uint64_t gaps() const { return gaps_; }
  const RetargetNodeConfig& config() const { return config_; }

 private:
  struct Stream {
    std::unique_ptr<StreamRetargeter> retargeter;
    std::chrono::steady_clock::time_point last_seen;
    uint64_t next_frame = 0;
    uint64_t lost_at_last_frame = 0;                 // seq losses counted when its last frame came
    uint64_t source_incarnation = 0;                 // of the producer of its last frame
    double fps = 30.0;                               // of its source frames
    std::optional<msgs::RobotFrame> last_published;  // for an end-of-stream frame made here
  };
  void Process(const msgs::SmplFrame& frame, msgs::Publisher& publisher);
  // Publishes `ready` and keeps it as the stream's last published frame.
  void PublishFrame(const RetargetedFrame& ready, Stream& stream, msgs::Publisher& publisher);
  void Publish(msgs::RobotFrame& frame, msgs::Publisher& publisher);
  // Publishes what `stream` holds, then its end-of-stream frame (with `reason`) unless its last
  // published frame was one; the caller drops the stream.
  void EndStream(const std::string& id, Stream& stream, const std::string& reason,
                 msgs::Publisher& publisher);
  // Drops a stream and gives the memory it freed back to the system; the next stream.
  std::map<std::string, Stream>::iterator DropStream(std::map<std::string, Stream>::iterator it);
  void CountGap(const std::string& what, uint64_t lost);

  const RetargetModel& model_;
  RetargetNodeConfig config_;
  std::shared_ptr<spdlog::logger> logger_;
  msgs::NodeHealth health_;
  msgs::LossTracker losses_;
  std::map<std::string, Stream> streams_;
  std::map<std::string, msgs::SmplFrame> pending_;  // "latest" mode: newest frame per stream
  uint64_t published_frames_ = 0;
  uint64_t gaps_ = 0;
  uint64_t lost_ = 0;              // frames lost in gaps
  uint64_t seq_lost_counted_ = 0;  // losses_.lost() already counted
  uint64_t incarnation_ = 0;
  uint64_t streams_ended_here_ = 0;  // end-of-stream frames made by this node
};

// Runs the node until node.shutdown is requested: binds config.pub_endpoint, publishes the
// latched description, connects to the inputs, serves, and publishes a final "stopping" status.
// Returns the process exit status (0). Throws std::runtime_error / std::invalid_argument when an
// endpoint cannot be bound or is not allowed.
int RunRetargetNode(const msgs::NodeContext& node, const RetargetModel& model,
                    const RetargetNodeConfig& config);

}  // namespace kinema::retarget
