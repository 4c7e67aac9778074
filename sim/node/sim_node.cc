#include "sim/node/sim_node.h"

#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <memory>
#include <mutex>
#include <set>
#include <thread>

#include "msgs/clock.h"
#include "msgs/decode_error.h"
#include "msgs/loss_tracker.h"
#include "msgs/runtime/free_memory.h"
#include "msgs/runtime/heartbeat.h"
#include "msgs/topics.h"
#include "sim/motion_file.h"
#include "sim/node/stream_player.h"
#include "sim/render/renderer.h"
#include "sim/report/report.h"
#include "sim/report/report_writer.h"
#include "sim/validation.h"

namespace kinema::sim {
namespace {

using Clock = std::chrono::steady_clock;

// A stream id as a folder name: letters, digits, '-', '_' and '.' kept, the rest '_'.
std::string FolderName(const std::string& stream) {
  std::string name = stream.empty() ? "unnamed" : stream;
  for (char& c : name) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '-' || c == '_' || c == '.';
    if (!ok) c = '_';
  }
  if (name == "." || name == "..") name = "_";
  return name;
}

std::string FailedChecks(const Verdict& verdict) {
  std::string text;
  for (const CheckResult& c : verdict.checks) {
    if (c.passed) continue;
    char value[64];
    std::snprintf(value, sizeof(value), "%.4g %s %.4g", c.value, c.at_most ? ">" : "<",
                  c.threshold);
    text += std::string(c.advisory ? "  fail (advisory) " : "  FAIL ") + c.name + ": " + c.metric +
            " = " + value + " (" + c.description + ")\n";
  }
  return text;
}

// Writes finished streams' report files on its own thread, with its own renderer.
class ReportWorker {
 public:
  // At most `max_pending` reports wait to be written; more are skipped with a warning.
  ReportWorker(const SimRobot& robot, spdlog::logger& log, size_t max_pending)
      : robot_(robot), log_(log), max_pending_(max_pending) {
    thread_ = std::thread([this] { Loop(); });
  }
  ~ReportWorker() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stopping_ = true;
    }
    wake_.notify_all();
    thread_.join();
  }
  ReportWorker(const ReportWorker&) = delete;
  ReportWorker& operator=(const ReportWorker&) = delete;

  void Submit(ValidationResult result, Verdict verdict, std::string dir) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (jobs_.size() >= max_pending_) {
        log_.warn("report files for stream \"{}\" skipped: {} reports are still being written",
                  result.stream, jobs_.size());
        return;
      }
      jobs_.push_back({std::move(result), std::move(verdict), std::move(dir)});
    }
    wake_.notify_all();
  }

 private:
  struct Job {
    ValidationResult result;
    Verdict verdict;
    std::string dir;
  };

  void Loop() {
    std::unique_ptr<Renderer> renderer;
    std::string renderer_error;
    while (true) {
      Job job;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        wake_.wait(lock, [&] { return stopping_ || !jobs_.empty(); });
        if (jobs_.empty()) return;
        job = std::move(jobs_.front());
        jobs_.pop_front();
      }
      const RenderSettings& s = robot_.settings().render;
      if (s.enabled && !renderer && renderer_error.empty()) {
        try {
          renderer = std::make_unique<Renderer>(robot_.model(), s, std::max(s.width, s.tile_width),
                                                std::max(s.height, s.tile_height));
          log_.info("rendering with {}", renderer->description());
        } catch (const std::exception& e) {
          renderer_error = e.what();
          log_.error("pictures are disabled: {}", renderer_error);
        }
      }
      try {
        WriteReport(job.result, job.verdict, robot_, job.dir, renderer.get(), renderer_error);
        log_.info("stream \"{}\": report written to {}", job.result.stream, job.dir);
      } catch (const std::exception& e) {
        log_.error("stream \"{}\": report files in {}: {}", job.result.stream, job.dir, e.what());
      }
    }
  }

  const SimRobot& robot_;
  spdlog::logger& log_;
  const size_t max_pending_;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<Job> jobs_;
  bool stopping_ = false;
  std::thread thread_;
};

// One stream in progress.
struct ActiveStream {
  ActiveStream(const SimRobot& robot, const std::string& id, std::string report_dir)
      : validation(robot, id, Validation::Mode::kImmediate),
        player(robot.settings().stream, robot.settings().robot.fps),
        report_dir(std::move(report_dir)) {}
  Validation validation;
  StreamPlayer player;
  std::string report_dir;  // where its final report goes ("" without output_dir)
  double last_arrival_s = 0.0;
  double next_report_s = 0.0;
  bool eos_received = false;
  bool eos_played = false;
  bool first_applied = false;
  bool warned_hash = false;
  std::string end_reason;  // the end-of-stream frame's
};

// Report folders, one per stream that played, never reused: "<stream>", then "<stream>+2", ...
// ('+' is not in the stream id alphabet). Folders already on disk count as used, so a restarted
// node does not overwrite its predecessor's reports either.
class ReportFolders {
 public:
  explicit ReportFolders(std::string root) : root_(std::move(root)) {}
  std::string Next(const std::string& stream) {
    if (root_.empty()) return "";
    const std::string base = root_ + "/" + FolderName(stream);
    std::string dir = base;
    for (int n = 2; used_.count(dir) > 0 || std::filesystem::exists(dir); ++n) {
      dir = base + "+" + std::to_string(n);
    }
    used_.insert(dir);
    return dir;
  }

 private:
  std::string root_;
  std::set<std::string> used_;
};

class SimNode {
 public:
  SimNode(const msgs::NodeContext& node, const SimRobot& robot)
      : robot_(robot),
        settings_(robot.settings()),
        log_(*node.log),
        incarnation_(node.incarnation),
        publisher_(node.zmq, {settings_.network.pub_endpoint, settings_.network.allow_remote}),
        subscriber_(node.zmq, {{settings_.network.retarget_endpoint},
                               {std::string(msgs::kRobotFrameTopic),
                                std::string(msgs::kRobotDescriptionTopic)}}),
        heartbeat_("sim", {std::string(msgs::kSimReportTopic)}, node.incarnation),
        folders_(settings_.output_dir) {
    if (!settings_.output_dir.empty()) {
      worker_ = std::make_unique<ReportWorker>(robot, log_, 2 * settings_.stream.max_streams + 4);
    }
  }

  void Run(msgs::ShutdownSignal& shutdown) {
    log_.info("robot {} ({} joints, model {}), publishing on {}, listening to {}",
              robot_.robot().name(), robot_.joints().size(), robot_.robot().hash(),
              publisher_.endpoint(), settings_.network.retarget_endpoint);
    heartbeat_.PublishNow(publisher_, msgs::NodeState::kRunning, health_);
    while (!shutdown.Requested()) {
      const double now = msgs::MonotonicSeconds(Clock::now());
      double wait = 0.05;
      for (const auto& [id, stream] : streams_) {
        wait = std::min(wait, stream->player.TimeToNext(now));
        wait = std::min(wait, std::max(0.0, stream->next_report_s - now));
      }
      zmq::pollitem_t items[3] = {{subscriber_.socket().handle(), 0, ZMQ_POLLIN, 0},
                                  {publisher_.socket().handle(), 0, ZMQ_POLLIN, 0},
                                  {nullptr, shutdown.fd(), ZMQ_POLLIN, 0}};
      zmq::poll(items, 3, std::chrono::milliseconds(static_cast<int>(wait * 1000.0)));
      publisher_.ProcessSubscriptions();
      Receive();
      Play(msgs::MonotonicSeconds(Clock::now()));
      heartbeat_.MaybePublish(publisher_, msgs::NodeState::kRunning, health_);
    }
    while (!streams_.empty()) Finish(streams_.begin(), "shutdown");
    heartbeat_.PublishNow(publisher_, msgs::NodeState::kStopping, health_);
    worker_.reset();  // waits for report files being written
  }

 private:
  using Streams = std::map<std::string, std::unique_ptr<ActiveStream>>;

  void Receive() {
    for (int i = 0; i < 10000; ++i) {
      std::optional<msgs::ReceivedMessage> message =
          subscriber_.Receive(std::chrono::milliseconds(0));
      if (!message) break;
      ++health_.counters.received;
      const double now = msgs::MonotonicSeconds(Clock::now());
      if (message->topic == msgs::kRobotDescriptionTopic) {
        OnDescription(*message);
      } else if (message->topic == msgs::kRobotFrameTopic) {
        OnFrame(*message, now);
      }
    }
  }

  void OnDescription(const msgs::ReceivedMessage& message) {
    msgs::RobotDescription d;
    try {
      d = msgs::DecodeRobotDescription(message.body);
    } catch (const msgs::DecodeError& e) {
      health_.RecordDecodeError(message.topic, e.what());
      log_.warn("dropped an undecodable robot description: {}", e.what());
      return;
    }
    if (d.model_hash == last_description_hash_) return;
    last_description_hash_ = d.model_hash;
    if (robot_.AcceptsHash(d.model_hash)) {
      log_.info("robot description: {} ({} joints, model {}) matches", d.robot,
                d.joint_names.size(), d.model_hash);
    } else {
      const std::string what = "robot description for " + d.robot + " (model " + d.model_hash +
                               ", " + std::to_string(d.joint_names.size()) +
                               " joints) does not match " + robot_.robot().name() + " (model " +
                               robot_.robot().hash() + "); its frames will be rejected";
      health_.RecordError("description", what);
      log_.error("{}", what);
    }
  }

  void OnFrame(const msgs::ReceivedMessage& message, double now) {
    msgs::RobotFrame frame;
    try {
      frame = msgs::DecodeRobotFrame(message.body);
    } catch (const msgs::DecodeError& e) {
      health_.RecordDecodeError(message.topic, e.what());
      // Whose it was cannot be read; with one stream playing it is that one's.
      if (streams_.size() == 1) ++streams_.begin()->second->validation.input().decode_errors;
      log_.warn("dropped an undecodable robot frame: {}", e.what());
      return;
    }
    CountLosses(message.topic, frame);
    auto it = streams_.find(frame.stream);
    if (it == streams_.end()) it = Begin(frame, now);
    if (it == streams_.end()) return;
    ActiveStream& s = *it->second;
    if (!robot_.AcceptsHash(frame.model_hash) && !s.warned_hash) {
      s.warned_hash = true;
      log_.error("frames of stream \"{}\" are for model {}, not {} ({}): rejected", frame.stream,
                 frame.model_hash, robot_.robot().name(), robot_.robot().hash());
    }
    s.last_arrival_s = now;
    if (frame.end_of_stream) {
      s.eos_received = true;
      s.end_reason = frame.end_reason;
    }
    s.player.Push(std::move(frame), now, &s.validation.input());
  }

  void CountLosses(const std::string& topic, const msgs::RobotFrame& frame) {
    const uint64_t lost_before = losses_.lost();
    const msgs::LossTracker::StreamPosition position{frame.stream, frame.frame,
                                                     frame.end_of_stream};
    if (losses_.Observe(topic, frame.incarnation, frame.seq, &position) ==
        msgs::LossTracker::Verdict::kRestart) {
      health_.RecordError("restart", "the robot/frame publisher restarted");
      log_.warn("the robot/frame publisher restarted");
    }
    health_.counters.dropped += losses_.lost() - lost_before;  // lost on the way
  }

  // A frame of a stream not playing: a new stream, unless it belongs to one that has ended.
  Streams::iterator Begin(const msgs::RobotFrame& frame, double now) {
    auto ended = ended_.find(frame.stream);
    if (ended != ended_.end() && frame.frame != 0) {
      ++health_.counters.dropped;
      health_.counters.extra["frames_after_end"] += 1;
      health_.RecordError("late", "frame " + std::to_string(frame.frame) + " of stream \"" +
                                      frame.stream + "\" came after the stream ended (" +
                                      ended->second + "): dropped");
      return streams_.end();
    }
    if (static_cast<int>(streams_.size()) >= settings_.stream.max_streams) {
      ++health_.counters.dropped;
      health_.RecordError("streams", "frame of stream \"" + frame.stream +
                                         "\" dropped: " + std::to_string(streams_.size()) +
                                         " streams play already (stream.max_streams)");
      return streams_.end();
    }
    if (ended != ended_.end()) ended_.erase(ended);
    auto stream = std::make_unique<ActiveStream>(robot_, frame.stream, folders_.Next(frame.stream));
    stream->next_report_s = now + settings_.stream.report_period_s;
    log_.info("stream \"{}\" started at frame {}", frame.stream, frame.frame);
    return streams_.emplace(frame.stream, std::move(stream)).first;
  }

  void Play(double now) {
    for (auto it = streams_.begin(); it != streams_.end();) {
      const std::optional<std::string> end = PlayOne(*it->second, now);
      it = end ? Finish(it, *end) : std::next(it);
    }
  }

  // Plays what is due; the reason the stream ends, if it does.
  std::optional<std::string> PlayOne(ActiveStream& s, double now) {
    while (std::optional<msgs::RobotFrame> frame = s.player.Pop(now, &s.validation.input())) {
      const bool eos = frame->end_of_stream;
      if (const std::optional<Rejection> r = s.validation.Add(*frame)) {
        ++health_.counters.dropped;
        health_.RecordError("frame", std::string("frame ") + std::to_string(frame->frame) +
                                         " of stream \"" + frame->stream +
                                         "\" rejected: " + RejectionName(*r));
      } else if (!s.first_applied) {
        NoteFirstApplied(*frame);
        s.first_applied = true;
      }
      if (eos) {
        s.eos_played = true;
        break;
      }
    }
    if (s.eos_played) return s.end_reason;
    if (now >= s.next_report_s) {
      PublishReport(s, false);
      s.next_report_s = now + settings_.stream.report_period_s;
    }
    if (s.player.empty() && now - s.last_arrival_s > settings_.stream.idle_timeout_s) {
      char reason[96];
      std::snprintf(reason, sizeof(reason), "producer lost: no frames for %.1f s",
                    settings_.stream.idle_timeout_s);
      return std::string(reason);
    }
    return std::nullopt;
  }

  // When a stream's first frame was applied, on the host's steady clock (the same clock the
  // other nodes stamp t_mono with): a client that sent the prompt at T measures prompt -> first
  // robot frame in the simulation as first_frame_applied_t_mono_ns - T.
  void NoteFirstApplied(const msgs::RobotFrame& frame) {
    auto& extra = health_.counters.extra;
    extra["streams_applied"] += 1;
    extra["first_frame_applied_t_mono_ns"] =
        static_cast<uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                  std::chrono::steady_clock::now().time_since_epoch())
                                  .count());
    extra["first_frame_source_t_mono_ns"] = static_cast<uint64_t>(frame.source_t_mono_ns);
    heartbeat_.PublishNow(publisher_, msgs::NodeState::kRunning, health_);
  }

  void PublishReport(ActiveStream& s, bool final) {
    ValidationResult result = s.validation.Result();
    result.end_reason = final ? s.end_reason : "";
    const Verdict verdict = Judge(result, settings_.checks);
    msgs::SimReport report = MakeSimReport(result, verdict, final, report_seq_++, msgs::WallNs());
    report.incarnation = incarnation_;
    publisher_.Publish(msgs::kSimReportTopic, msgs::Encode(report));
    ++health_.counters.published;
    if (!final) return;
    log_.info("stream \"{}\" {}: {} frames, {}", result.stream, verdict.passed ? "PASS" : "FAIL",
              result.input.accepted, verdict.passed ? "all checks passed" : "failed checks:");
    if (!verdict.passed) log_.info("\n{}", FailedChecks(verdict));
    if (worker_) worker_->Submit(std::move(result), verdict, s.report_dir);
  }

  // Ends a stream once: its waiting frames validated, the final report, and its id remembered so
  // that late frames are not taken for a new stream.
  Streams::iterator Finish(Streams::iterator it, const std::string& why) {
    ActiveStream& s = *it->second;
    while (std::optional<msgs::RobotFrame> frame = s.player.PopAny()) {
      if (s.validation.Add(*frame)) ++health_.counters.dropped;
    }
    s.end_reason = why;
    log_.info("stream \"{}\" ended ({})", it->first, why.empty() ? "end of stream" : why);
    PublishReport(s, true);
    if (ended_.size() >= kMaxEndedStreams) ended_.erase(ended_.begin());
    ended_[it->first] = why.empty() ? "end of stream" : why;
    health_.counters.extra["streams_ended"] += 1;
    const Streams::iterator next = streams_.erase(it);
    msgs::ReturnFreeMemory();  // the stream's MuJoCo data and histories
    return next;
  }

  static constexpr size_t kMaxEndedStreams = 4096;  // ended stream ids remembered

  const SimRobot& robot_;
  const SimSettings& settings_;
  spdlog::logger& log_;
  const uint64_t incarnation_;
  msgs::Publisher publisher_;
  msgs::Subscriber subscriber_;
  msgs::Heartbeat heartbeat_;
  msgs::NodeHealth health_;
  msgs::LossTracker losses_;
  Streams streams_;
  std::map<std::string, std::string> ended_;  // stream id -> why it ended
  ReportFolders folders_;
  std::unique_ptr<ReportWorker> worker_;
  std::string last_description_hash_;
  uint64_t report_seq_ = 0;
};

}  // namespace

int RunValidate(const SimRobot& robot, const ValidateOptions& options, std::ostream& out,
                std::ostream& err, spdlog::logger& log) {
  const SimSettings& settings = robot.settings();
  const MotionFormat format = DetectMotionFormat(options.path);
  std::string stream = options.stream;
  if (format == MotionFormat::kRecording && stream.empty()) {
    const std::vector<std::string> streams = RecordingStreams(options.path);
    stream = streams.empty() ? "" : streams.front();
    if (streams.size() > 1) {
      log.warn("{} holds {} streams; validating \"{}\" (choose with --stream)", options.path,
               streams.size(), stream);
    }
  }
  if (format == MotionFormat::kCsv) {
    const size_t slash = options.path.find_last_of('/');
    stream = options.path.substr(slash == std::string::npos ? 0 : slash + 1);
    const size_t dot = stream.find_last_of('.');
    if (dot != std::string::npos && dot > 0) stream = stream.substr(0, dot);
  }
  Validation validation(robot, stream, Validation::Mode::kDeferred);
  const FeedSummary fed = format == MotionFormat::kRecording
                              ? FeedRecording(options.path, stream, robot, &validation)
                              : FeedCsv(options.path, robot, &validation);
  for (const std::string& w : fed.warnings) log.warn("{}", w);
  const auto start = Clock::now();
  validation.Run(settings.threads);
  const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
  const ValidationResult result = validation.Result();
  const Verdict verdict = Judge(result, settings.checks);
  const double duration = result.input.accepted > 0 ? result.kinematic.duration_s : 0.0;
  char line[256];
  std::snprintf(line, sizeof(line),
                "%s: %s, %llu frames (%.2f s), %llu rejected, validated in %.2f s (%.0fx real "
                "time, %d threads)\n",
                stream.c_str(), verdict.passed ? "PASS" : "FAIL",
                static_cast<unsigned long long>(result.input.accepted), duration,
                static_cast<unsigned long long>(result.input.rejected()), elapsed,
                elapsed > 0 ? duration / elapsed : 0.0, settings.threads);
  out << line << FailedChecks(verdict);
  if (!options.out_dir.empty()) {
    try {
      const ReportFiles files = WriteReport(result, verdict, robot, options.out_dir, nullptr);
      out << "report: " << options.out_dir << "/report.md\n";
      for (const std::string& note : files.notes) out << "note: " << note << "\n";
    } catch (const std::exception& e) {
      err << "kinema_sim: the report in " << options.out_dir << " is incomplete: " << e.what()
          << "\n";
      return 1;
    }
  }
  return verdict.passed ? 0 : kExitVerdictFailed;
}

int RunSimNode(const msgs::NodeContext& node, const SimRobot& robot) {
  std::unique_ptr<SimNode> sim;
  try {
    sim = std::make_unique<SimNode>(node, robot);
  } catch (const std::exception& e) {
    node.log->error("cannot start: {}", e.what());
    return 1;
  }
  sim->Run(node.shutdown);
  return 0;
}

}  // namespace kinema::sim
