#include "model/generation/generation_node.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <mutex>
#include <thread>

#include "msgs/runtime/heartbeat.h"
#include "msgs/smpl_frame.h"
#include "msgs/strings.h"
#include "msgs/transport.h"

namespace kinema::model {
namespace {

using Clock = std::chrono::steady_clock;

}  // namespace

GenerationNodeConfig ParseGenerationNodeConfig(const msgs::Config& config,
                                               const std::string& source) {
  GenerationNodeConfig c;
  config.CheckKnownKeys("", {"node", "generation", "security"});
  c.security = msgs::ReadNodeSecurity(config);
  config.CheckKnownKeys("node", {"model", "preset", "threads", "pub_endpoint", "command_endpoint",
                                 "allow_remote", "send_hwm", "heartbeat_period_s"});
  config.CheckKnownKeys(
      "generation",
      {"pacing", "buffer_frames", "publish_lead_frames", "max_streams", "max_batch",
       "default_duration_s", "on_motion_end", "idle_prompt", "capacity_margin", "unknown_prompts"});
  c.model = config.GetString("node.model", c.model);
  c.preset = config.GetString("node.preset", c.preset);
  c.threads = static_cast<int>(config.GetInt("node.threads", c.threads));
  c.pub_endpoint = config.GetString("node.pub_endpoint", c.pub_endpoint);
  c.command_endpoint = config.GetString("node.command_endpoint", c.command_endpoint);
  c.allow_remote = config.GetBool("node.allow_remote", c.allow_remote);
  c.send_hwm = static_cast<int>(config.GetInt("node.send_hwm", c.send_hwm));
  c.heartbeat_period_s = config.GetDouble("node.heartbeat_period_s", c.heartbeat_period_s);
  if (c.threads < 0 || c.send_hwm < 1 || !(c.heartbeat_period_s > 0)) {
    throw msgs::ConfigError(source +
                            ": node: threads must be >= 0 (0 = all cores), send_hwm >= 1 and "
                            "heartbeat_period_s > 0");
  }

  GenerationSettings& g = c.generation;
  try {
    g.pacing = ParsePacing(config.GetString("generation.pacing", "realtime"));
    g.on_motion_end = ParseOnMotionEnd(config.GetString("generation.on_motion_end", "idle"));
  } catch (const std::invalid_argument& e) {
    throw msgs::ConfigError(source + ": generation." + e.what());
  }
  g.buffer_frames = static_cast<int>(config.GetInt("generation.buffer_frames", g.buffer_frames));
  g.publish_lead_frames =
      static_cast<int>(config.GetInt("generation.publish_lead_frames", g.publish_lead_frames));
  if (g.publish_lead_frames < 0 || g.publish_lead_frames > 300) {
    throw msgs::ConfigError(source +
                            ": generation.publish_lead_frames must be in [0, 300], found " +
                            std::to_string(g.publish_lead_frames));
  }
  g.max_streams = static_cast<int>(config.GetInt("generation.max_streams", g.max_streams));
  g.max_batch = static_cast<int>(config.GetInt("generation.max_batch", g.max_batch));
  g.default_duration_s = config.GetDouble("generation.default_duration_s", g.default_duration_s);
  g.idle_prompt = config.GetString("generation.idle_prompt", g.idle_prompt);
  const std::string unknown_prompts = config.GetString("generation.unknown_prompts", "reject");
  if (unknown_prompts != "reject" && unknown_prompts != "accept") {
    throw msgs::ConfigError(source + ": generation.unknown_prompts: expected reject or accept, " +
                            "found \"" + unknown_prompts + "\"");
  }
  g.accept_unknown_prompts = unknown_prompts == "accept";
  g.capacity_margin = config.GetDouble("generation.capacity_margin", g.capacity_margin);
  if (!(g.capacity_margin > 0 && g.capacity_margin <= 1)) {
    throw msgs::ConfigError(source + ": generation.capacity_margin must be in (0, 1], found " +
                            std::to_string(g.capacity_margin));
  }
  if (g.buffer_frames < 1 || g.max_streams < 1 || g.max_batch < 1 || !(g.default_duration_s >= 0)) {
    throw msgs::ConfigError(source +
                            ": generation: buffer_frames, max_streams and max_batch must be "
                            ">= 1, default_duration_s >= 0");
  }
  return c;
}

namespace {

// The node's sockets and heartbeat around a GenerationService. Run's loop publishes frames when
// due and sends the heartbeat; a second thread serves commands, so that a command that takes
// long (a prompt encoded by a large text encoder) never holds up the frames of running streams.
// Each socket is used by one thread only.
class GenerationNode {
 public:
  GenerationNode(const msgs::NodeContext& node, GenerationService& service,
                 const GenerationNodeConfig& config)
      : node_(node),
        service_(service),
        config_(config),
        secure_(node.zmq, config.security),
        publisher_(node.zmq, PublisherOptionsOf(config, secure_)),
        server_(node.zmq, config.command_endpoint, config.allow_remote, msgs::kMaxRequestFrameBytes,
                secure_.ServerFor(config.command_endpoint)),
        heartbeat_(
            "generation", {std::string(msgs::kSmplFrameTopic)}, node.incarnation,
            std::chrono::milliseconds(static_cast<int64_t>(config.heartbeat_period_s * 1000))),
        period_(std::chrono::duration_cast<Clock::duration>(
            std::chrono::duration<double>(config.heartbeat_period_s))) {}

  int Run() {
    node_.log->info("publishing {} on {}; commands on {}; pacing {}", msgs::kSmplFrameTopic,
                    publisher_.endpoint(), server_.endpoint(),
                    config_.generation.pacing == Pacing::kRealTime ? "realtime" : "batch");
    const Capacity capacity = service_.capacity();
    node_.log->info("capacity: {} {}", CapacityHeadline(capacity), CapacityDetail(capacity));
    Beat(/*running=*/true);
    const auto sink = [&](msgs::SmplFrame& frame) {
      frame.seq = seq_++;
      frame.incarnation = node_.incarnation;
      if (publisher_.Publish(msgs::kSmplFrameTopic, msgs::Encode(frame))) {
        ++frames_sent_;
      } else {
        ++frames_refused_;
      }
    };
    std::atomic<bool> stop{false};
    std::thread commands([&] { ServeCommands(stop); });
    while (true) {
      const Clock::time_point next_due = service_.PumpFrames(Clock::now(), sink);
      const auto timeout =
          std::clamp(std::chrono::duration_cast<std::chrono::milliseconds>(next_due - Clock::now()),
                     std::chrono::milliseconds(0), std::chrono::milliseconds(10));
      zmq::pollitem_t items[] = {{publisher_.socket().handle(), 0, ZMQ_POLLIN, 0},
                                 {nullptr, node_.shutdown.fd(), ZMQ_POLLIN, 0}};
      zmq::poll(items, 2, timeout);
      if (node_.shutdown.Requested()) break;
      publisher_.ProcessSubscriptions();
      if (Clock::now() - last_beat_ >= period_) Beat(/*running=*/true);
    }
    stop = true;
    commands.join();
    node_.log->info("stopping (signal {})", node_.shutdown.signal_number());
    service_.EndAllStreams(Clock::now(), sink);  // every stream's end_of_stream frame
    Beat(/*running=*/false);
    return 0;
  }

 private:
  // The command thread: serves requests until `stop`. (The service encodes a prompt here at
  // background priority, stepping aside for its own rounds.)
  void ServeCommands(const std::atomic<bool>& stop) {
    while (!stop) {
      zmq::pollitem_t items[] = {{server_.socket().handle(), 0, ZMQ_POLLIN, 0}};
      zmq::poll(items, 1, std::chrono::milliseconds(50));
      if ((items[0].revents & ZMQ_POLLIN) && !stop) ServeCommand();
    }
  }

  void ServeCommand() {
    const msgs::ServeOutcome outcome = server_.ServeOne(
        std::chrono::milliseconds(0),
        [&](std::string_view request) {
          const msgs::CommandReply reply = service_.HandleCommand(request);
          if (reply.accepted) {
            node_.log->info("stream '{}': {}", reply.stream, reply.reason);
            if (!reply.unknown_words.empty()) {
              node_.log->warn("stream '{}': the model knows no meaning for: {}", reply.stream,
                              msgs::Join(reply.unknown_words, ", "));
            }
          } else {
            node_.log->warn("command rejected (stream '{}'): {}", reply.stream, reply.reason);
          }
          return msgs::Encode(reply);
        },
        [&](const std::string& reason) {
          // A request the service never saw: too large, not one frame, or an internal error.
          node_.log->warn("request rejected: {}", reason);
          const std::lock_guard<std::mutex> lock(request_mutex_);
          last_request_error_ = reason;
          return msgs::Encode(msgs::CommandReply{false, reason, "", {}});
        });
    if (outcome == msgs::ServeOutcome::kFailed) ++requests_failed_;
    requests_oversized_ = server_.requests_oversized();
    requests_malformed_ = server_.requests_malformed();
  }

  // Publishes the status: running (degraded while underruns or failed streams grew since the
  // last one) or, at the end, stopping.
  void Beat(bool running) {
    const GenerationCounters c = service_.counters();
    msgs::NodeHealth h;
    // Requests the transport answered itself are rejected commands too.
    const uint64_t oversized = requests_oversized_;
    const uint64_t malformed = requests_malformed_;
    const uint64_t rejected = c.commands_rejected + oversized + malformed + requests_failed_;
    h.counters.received = c.commands_accepted + rejected;
    h.counters.published = frames_sent_;
    // Lost or rejected messages only: malformed commands and frames the publisher refused. The
    // frames generated ahead and not needed at a stop or a stream's end are no loss.
    h.counters.dropped = c.commands_malformed + frames_refused_;
    h.counters.decode_errors = c.commands_malformed;
    h.counters.extra = {{"underruns", c.underruns},
                        {"late_publishes", c.late_publishes},
                        {"frames_discarded", c.frames_discarded},
                        {"streams_active", c.streams_active},
                        {"streams_started", c.streams_started},
                        {"streams_failed", c.streams_failed},
                        {"latents", c.latents},
                        {"frames_published", c.frames_published},
                        {"commands_rejected", rejected},
                        {"requests_oversized", oversized},
                        {"requests_malformed", malformed},
                        {"capacity", c.capacity},
                        {"streams_refused_capacity", c.streams_refused_capacity},
                        {"prompts_with_unknown_words", c.prompts_with_unknown_words},
                        {"peers_refused", secure_.refused()}};
    h.last_errors = service_.errors();
    {
      const std::lock_guard<std::mutex> lock(request_mutex_);
      if (!last_request_error_.empty()) h.last_errors["request"] = last_request_error_;
    }
    const bool degraded = c.underruns > underruns_ || c.streams_failed > failures_;
    underruns_ = c.underruns;
    failures_ = c.streams_failed;
    const msgs::NodeState state = !running   ? msgs::NodeState::kStopping
                                  : degraded ? msgs::NodeState::kDegraded
                                             : msgs::NodeState::kRunning;
    heartbeat_.PublishNow(publisher_, state, h);
    last_beat_ = Clock::now();
  }

  static msgs::PublisherOptions PublisherOptionsOf(const GenerationNodeConfig& config,
                                                   const msgs::SecureSockets& secure) {
    msgs::PublisherOptions options;
    options.endpoint = config.pub_endpoint;
    options.allow_remote = config.allow_remote;
    options.send_hwm = config.send_hwm;
    options.curve = secure.ServerFor(config.pub_endpoint);
    return options;
  }

  const msgs::NodeContext& node_;
  GenerationService& service_;
  const GenerationNodeConfig& config_;
  msgs::SecureSockets secure_;  // before the sockets: its ZAP handler outlives them
  msgs::Publisher publisher_;
  msgs::CommandServer server_;
  msgs::Heartbeat heartbeat_;
  const Clock::duration period_;
  Clock::time_point last_beat_;
  uint64_t seq_ = 0;
  uint64_t frames_sent_ = 0, frames_refused_ = 0;  // by the publisher
  uint64_t underruns_ = 0, failures_ = 0;          // at the last heartbeat
  // Written by the command thread, read by the heartbeat.
  std::atomic<uint64_t> requests_failed_{0};  // the service threw (answered "internal error")
  std::atomic<uint64_t> requests_oversized_{0}, requests_malformed_{0};  // the server's counts
  std::mutex request_mutex_;
  std::string last_request_error_;  // why the last request answered by `reject` was
};

}  // namespace

int RunGenerationNode(const msgs::NodeContext& node, GenerationService& service,
                      const GenerationNodeConfig& config) {
  return GenerationNode(node, service, config).Run();
}

}  // namespace kinema::model
