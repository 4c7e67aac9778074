#include "retarget/node/retarget_node.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "msgs/clock.h"
#include "msgs/decode_error.h"
#include "msgs/robot_description.h"
#include "msgs/runtime/free_memory.h"
#include "msgs/smpl_frame.h"
#include "msgs/strings.h"

namespace kinema::retarget {
namespace {

using Clock = std::chrono::steady_clock;

constexpr int kMaxMessagesPerPoll = 1024;  // then publish, heartbeat, and come back

int64_t Nanoseconds(Clock::time_point t) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(t.time_since_epoch()).count();
}

std::chrono::milliseconds Milliseconds(double seconds) {
  return std::chrono::milliseconds(static_cast<int64_t>(std::llround(seconds * 1000.0)));
}

}  // namespace

RetargetNodeConfig ParseNodeConfig(const msgs::Config& config, const std::string& source) {
  RetargetNodeConfig c;
  config.CheckKnownKeys(
      "node", {"input_endpoints", "pub_endpoint", "allow_remote", "mode", "receive_hwm", "send_hwm",
               "stream_timeout_s", "max_streams", "description_period_s", "heartbeat_period_s"});
  c.input_endpoints = config.GetStringList("node.input_endpoints", c.input_endpoints);
  c.pub_endpoint = config.GetString("node.pub_endpoint", c.pub_endpoint);
  c.allow_remote = config.GetBool("node.allow_remote", c.allow_remote);
  const std::string mode = config.GetString("node.mode", "reliable");
  if (mode != "reliable" && mode != "latest") {
    throw msgs::ConfigError(source + ": node.mode: expected reliable or latest, found \"" + mode +
                            "\"");
  }
  c.latest_only = mode == "latest";
  c.receive_hwm = static_cast<int>(config.GetInt("node.receive_hwm", c.receive_hwm));
  c.send_hwm = static_cast<int>(config.GetInt("node.send_hwm", c.send_hwm));
  c.stream_timeout_s = config.GetDouble("node.stream_timeout_s", c.stream_timeout_s);
  c.max_streams = static_cast<int>(config.GetInt("node.max_streams", c.max_streams));
  c.description_period_s = config.GetDouble("node.description_period_s", c.description_period_s);
  c.heartbeat_period_s = config.GetDouble("node.heartbeat_period_s", c.heartbeat_period_s);
  if (c.input_endpoints.empty() || c.receive_hwm < 1 || c.send_hwm < 1 || c.max_streams < 1 ||
      !(c.stream_timeout_s > 0) || !(c.description_period_s > 0) || !(c.heartbeat_period_s > 0)) {
    throw msgs::ConfigError(source +
                            ": node: input_endpoints must not be empty; hwm values and "
                            "max_streams must be >= 1; periods and stream_timeout_s > 0");
  }
  return c;
}

RetargetNode::RetargetNode(const RetargetModel& model, RetargetNodeConfig config,
                           std::shared_ptr<spdlog::logger> logger, uint64_t incarnation)
    : model_(model),
      config_(std::move(config)),
      logger_(std::move(logger)),
      incarnation_(incarnation) {
  health_.counters.extra["frames_superseded"] = 0;
}

void RetargetNode::CountGap(const std::string& what, uint64_t lost) {
  ++gaps_;
  lost_ += lost;
  health_.RecordError("gap", what + " (" + std::to_string(gaps_) + " gaps, " +
                                 std::to_string(lost_) + " frames lost so far)");
  logger_->warn("input gap: {}", what);
}

void RetargetNode::Handle(const msgs::ReceivedMessage& message, msgs::Publisher& publisher) {
  ++health_.counters.received;
  if (message.topic != msgs::kSmplFrameTopic) return;  // only what we subscribed to matters
  msgs::SmplFrame frame;
  try {
    frame = msgs::DecodeSmplFrame(message.body);
  } catch (const std::exception& e) {
    health_.RecordDecodeError(message.topic, e.what());
    logger_->warn("dropped a message on {}: {}", message.topic, e.what());
    return;
  }
  const msgs::LossTracker::StreamPosition position{frame.stream, frame.frame, frame.end_of_stream};
  const msgs::LossTracker::Verdict verdict =
      losses_.Observe(std::string(msgs::kSmplFrameTopic), frame.incarnation, frame.seq, &position);
  if (verdict == msgs::LossTracker::Verdict::kRestart) {
    health_.RecordError("restart", "the motion/smpl publisher restarted (incarnation " +
                                       std::to_string(frame.incarnation) + ")");
    logger_->warn("the motion/smpl publisher restarted");
  }
  if (losses_.lost() > seq_lost_counted_) {
    const uint64_t lost = losses_.lost() - seq_lost_counted_;
    seq_lost_counted_ = losses_.lost();
    health_.counters.dropped += lost;
    CountGap("motion/smpl seq jumped to " + std::to_string(frame.seq) + ": " +
                 std::to_string(lost) + " messages lost",
             lost);
  }
  if (config_.latest_only) {
    auto it = pending_.find(frame.stream);
    if (it != pending_.end()) {
      if (it->second.end_of_stream) {
        Process(it->second, publisher);  // an end of stream is never skipped
      } else {
        ++health_.counters.extra["frames_superseded"];  // by design: a newer frame came
      }
    }
    pending_[frame.stream] = std::move(frame);
    return;
  }
  Process(frame, publisher);
}

void RetargetNode::Flush(msgs::Publisher& publisher) {
  for (auto& [stream, frame] : pending_) Process(frame, publisher);
  pending_.clear();
}

void RetargetNode::Process(const msgs::SmplFrame& frame, msgs::Publisher& publisher) {
  try {
    const Clock::time_point now = Clock::now();
    auto it = streams_.find(frame.stream);
    if (it != streams_.end() && frame.frame == 0 && it->second.next_frame > 0) {
      // Frame 0 again: the old stream is over (its producer restarted, or the id was started
      // anew) and this is a new one.
      EndStream(it->first, it->second,
                frame.incarnation != it->second.source_incarnation ? "producer lost: it restarted"
                                                                   : "replaced",
                publisher);
      DropStream(it);
      it = streams_.end();
    }
    if (it == streams_.end()) {
      if (static_cast<int>(streams_.size()) >= config_.max_streams) {
        ++health_.counters.dropped;
        health_.RecordError("streams", "stream \"" + frame.stream + "\" dropped: already " +
                                           std::to_string(streams_.size()) +
                                           " streams (node.max_streams)");
        return;
      }
      Stream stream;
      stream.retargeter = std::make_unique<StreamRetargeter>(model_);
      stream.next_frame = frame.frame;
      it = streams_.emplace(frame.stream, std::move(stream)).first;
      if (frame.frame != 0) {
        health_.RecordError("stream", "stream \"" + frame.stream + "\" joined at frame " +
                                          std::to_string(frame.frame));
      }
      logger_->info("stream \"{}\" started at frame {}", frame.stream, frame.frame);
    }
    Stream& stream = it->second;
    stream.last_seen = now;
    stream.source_incarnation = frame.incarnation;
    stream.fps = frame.fps;
    if (frame.frame > stream.next_frame && !config_.latest_only) {
      const uint64_t missing = frame.frame - stream.next_frame;
      const std::string what = "stream \"" + frame.stream + "\": frames " +
                               std::to_string(stream.next_frame) + ".." +
                               std::to_string(frame.frame - 1) + " missing";
      if (seq_lost_counted_ > stream.lost_at_last_frame) {
        logger_->warn("input gap: {} (lost on the wire)", what);  // the seq gap counted them
      } else {  // the publisher skipped them itself ("latest" mode skips on purpose)
        health_.counters.dropped += missing;
        CountGap(what, missing);
      }
    }
    stream.next_frame = std::max(stream.next_frame, frame.frame + 1);
    stream.lost_at_last_frame = seq_lost_counted_;
    const RetargetResult result = stream.retargeter->Push(
        frame, [&](const RetargetedFrame& ready) { PublishFrame(ready, stream, publisher); });
    if (result.status == RetargetStatus::kInvalidInput) {
      ++health_.counters.dropped;
      health_.RecordError("invalid", "stream \"" + frame.stream + "\" frame " +
                                         std::to_string(frame.frame) + ": " + result.reason);
      logger_->warn("stream \"{}\" frame {} rejected: {}", frame.stream, frame.frame,
                    result.reason);
    }
    if (frame.end_of_stream) {
      logger_->info("stream \"{}\" ended at frame {}", frame.stream, frame.frame);
      if (result.status == RetargetStatus::kInvalidInput) {
        EndStream(it->first, stream, frame.end_reason, publisher);  // its end must still go out
      }
      DropStream(it);
    }
  } catch (const std::exception& e) {  // nothing in a frame may stop the node
    ++health_.counters.dropped;
    health_.RecordError("internal", e.what());
    logger_->error("stream \"{}\" frame {}: {}", frame.stream, frame.frame, e.what());
  }
}

void RetargetNode::PublishFrame(const RetargetedFrame& ready, Stream& stream,
                                msgs::Publisher& publisher) {
  if (ready.result.status == RetargetStatus::kRecovered) {
    health_.RecordError("solver", ready.result.reason);
  }
  stream.last_published = ready.frame;  // assigned into the stream's own frame: no allocation
  Publish(*stream.last_published, publisher);
}

void RetargetNode::Publish(msgs::RobotFrame& frame, msgs::Publisher& publisher) {
  frame.seq = published_frames_;
  frame.t_mono_ns = Nanoseconds(Clock::now());
  frame.incarnation = incarnation_;
  if (publisher.Publish(msgs::kRobotFrameTopic, msgs::Encode(frame))) {
    ++published_frames_;
    ++health_.counters.published;
  } else {
    ++health_.counters.dropped;
  }
}

void RetargetNode::EndStream(const std::string& id, Stream& stream, const std::string& reason,
                             msgs::Publisher& publisher) {
  stream.retargeter->Flush(
      [&](const RetargetedFrame& ready) { PublishFrame(ready, stream, publisher); });
  if (!stream.last_published || stream.last_published->end_of_stream) return;
  // The last pose once more, one frame later, still: the end the source never sent.
  msgs::RobotFrame end = *stream.last_published;
  end.frame += 1;
  end.t_wall_ns += static_cast<int64_t>(std::llround(1e9 / stream.fps));
  std::fill(end.joint_velocities.begin(), end.joint_velocities.end(), 0.0f);
  end.end_of_stream = true;
  end.end_reason = reason;
  Publish(end, publisher);
  ++streams_ended_here_;
  health_.counters.extra["streams_ended_here"] = streams_ended_here_;
  logger_->warn("stream \"{}\" ended here at frame {}: {}", id, end.frame, reason);
}

std::map<std::string, RetargetNode::Stream>::iterator RetargetNode::DropStream(
    std::map<std::string, Stream>::iterator it) {
  const auto next = streams_.erase(it);
  msgs::ReturnFreeMemory();  // the stream's workspace: MuJoCo data, filters, held frames
  return next;
}

void RetargetNode::FlushStreams(msgs::Publisher& publisher) {
  for (auto& [id, stream] : streams_) {
    stream.retargeter->Flush(
        [&](const RetargetedFrame& ready) { PublishFrame(ready, stream, publisher); });
  }
}

void RetargetNode::ExpireStreams(Clock::time_point now, msgs::Publisher& publisher) {
  for (auto it = streams_.begin(); it != streams_.end();) {
    if (now - it->second.last_seen > Milliseconds(config_.stream_timeout_s)) {
      const size_t held = it->second.retargeter->held();
      logger_->info("stream \"{}\" timed out{}", it->first,
                    held > 0 ? " (its " + std::to_string(held) + " held frames published)" : "");
      char reason[96];
      std::snprintf(reason, sizeof(reason), "producer lost: no frames for %.1f s",
                    config_.stream_timeout_s);
      EndStream(it->first, it->second, reason, publisher);
      it = DropStream(it);
    } else {
      ++it;
    }
  }
}

int RunRetargetNode(const msgs::NodeContext& node_context, const RetargetModel& model,
                    const RetargetNodeConfig& config) {
  zmq::context_t& context = node_context.zmq;
  msgs::ShutdownSignal& shutdown = node_context.shutdown;
  const std::shared_ptr<spdlog::logger>& logger = node_context.log;
  msgs::PublisherOptions pub_options;
  pub_options.endpoint = config.pub_endpoint;
  pub_options.allow_remote = config.allow_remote;
  pub_options.send_hwm = config.send_hwm;
  msgs::Publisher publisher(context, pub_options);
  msgs::SubscriberOptions sub_options;
  sub_options.endpoints = config.input_endpoints;
  sub_options.topics = {std::string(msgs::kSmplFrameTopic)};
  sub_options.receive_hwm = config.receive_hwm;
  msgs::Subscriber subscriber(context, sub_options);

  msgs::RobotDescription description = model.robot().Describe();
  description.incarnation = node_context.incarnation;
  const auto publish_description = [&] {
    description.t_wall_ns = msgs::WallNs();
    publisher.PublishLatched(msgs::kRobotDescriptionTopic, msgs::Encode(description));
    ++description.seq;
  };
  publish_description();
  msgs::Heartbeat heartbeat(
      "retarget", {std::string(msgs::kRobotDescriptionTopic), std::string(msgs::kRobotFrameTopic)},
      node_context.incarnation, Milliseconds(config.heartbeat_period_s));
  RetargetNode node(model, config, logger, node_context.incarnation);
  // The node's counters with what the sockets saw: the descriptions sent, and the messages
  // that were not a topic and a body (undecodable, so dropped too).
  const auto status_health = [&] {
    msgs::NodeHealth health = node.health();
    health.counters.published += description.seq;
    health.counters.decode_errors += subscriber.malformed();
    health.counters.dropped += subscriber.malformed();
    return health;
  };
  logger->info("robot {} ({} joints, hash {}) on {}; motion/smpl from {}; mode {}",
               model.robot().name(), model.robot().joints().size(), model.robot().hash(),
               publisher.endpoint(), msgs::Join(config.input_endpoints),
               config.latest_only ? "latest" : "reliable");
  auto last_description = Clock::now();
  while (!shutdown.Requested()) {
    zmq::pollitem_t items[] = {{subscriber.socket().handle(), 0, ZMQ_POLLIN, 0},
                               {publisher.socket().handle(), 0, ZMQ_POLLIN, 0},
                               {nullptr, shutdown.fd(), ZMQ_POLLIN, 0}};
    zmq::poll(items, 3, std::chrono::milliseconds(50));
    publisher.ProcessSubscriptions();
    for (int i = 0; i < kMaxMessagesPerPoll; ++i) {
      std::optional<msgs::ReceivedMessage> message =
          subscriber.Receive(std::chrono::milliseconds(0));
      if (!message) break;
      node.Handle(*message, publisher);
    }
    node.Flush(publisher);
    const Clock::time_point now = Clock::now();
    node.ExpireStreams(now, publisher);
    if (now - last_description >= Milliseconds(config.description_period_s)) {
      publish_description();
      last_description = now;
    }
    heartbeat.MaybePublish(publisher, msgs::NodeState::kRunning, status_health());
  }
  node.FlushStreams(publisher);  // frames the balance filter still held are not lost
  heartbeat.PublishNow(publisher, msgs::NodeState::kStopping, status_health());
  logger->info("stopping: {} frames published, {} input gaps", node.frames_published(),
               node.gaps());
  return 0;
}

}  // namespace kinema::retarget
