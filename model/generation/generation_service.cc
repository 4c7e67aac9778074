#include "model/generation/generation_service.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <random>
#include <stdexcept>

#include "model/generation/background_priority.h"
#include "model/generation/generation_loop.h"
#include "model/motion/smpl_frame_conversion.h"
#include "msgs/clock.h"
#include "msgs/decode_error.h"
#include "msgs/strings.h"

namespace kinema::model {
namespace {

using Clock = std::chrono::steady_clock;

// The longest an encoding waits for the streams' cushion at each of its steps (a step is one
// layer), so that a prompt gets encoded whatever the streams do.
constexpr std::chrono::milliseconds kMaxEncodingPause{1000};

msgs::CommandReply Reject(const std::string& stream, const std::string& reason) {
  return {false, reason, stream, {}};
}

int64_t MonoNs(Clock::time_point t) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(t.time_since_epoch()).count();
}

void CheckSettings(const GenerationSettings& s) {
  const auto require = [](bool ok, const std::string& what) {
    if (!ok) throw std::invalid_argument("generation settings: " + what);
  };
  require(s.buffer_frames >= 1, "buffer_frames must be >= 1");
  require(s.publish_lead_frames >= 0, "publish_lead_frames must be >= 0");
  require(s.max_streams >= 1, "max_streams must be >= 1");
  require(s.max_batch >= 1, "max_batch must be >= 1 (1: no batching)");
  require(s.capacity_margin > 0 && s.capacity_margin <= 1, "capacity_margin must be in (0, 1]");
  require(s.default_duration_s >= 0, "default_duration_s must be >= 0 (0: until the end latent)");
  require(s.fps > 0, "fps must be > 0");
  require(s.underrun_tolerance.count() >= 0, "underrun_tolerance must be >= 0");
}

// The pose of a stream that ended before any motion (generation_service.h): the neutral
// skeleton's rest pose at the origin, facing +Z, its lowest joint at y = 0. Pose fields only.
msgs::SmplFrame RestFrame() {
  SmplPose pose;  // identity rotations, root at the origin
  ForwardKinematics(NeutralSkeleton(), pose.root_position, pose.local_rotations, &pose.positions);
  double lowest = pose.positions[0].y();
  for (const Eigen::Vector3d& p : pose.positions) lowest = std::min(lowest, p.y());
  for (Eigen::Vector3d& p : pose.positions) p.y() -= lowest;
  pose.root_position = pose.positions[0];
  pose.fk_positions = pose.positions;
  msgs::SmplFrame frame;
  PoseToSmplFrame(pose, &frame);
  return frame;
}

}  // namespace

Pacing ParsePacing(const std::string& name) {
  if (name == "realtime") return Pacing::kRealTime;
  if (name == "batch") return Pacing::kBatch;
  throw std::invalid_argument("pacing '" + name + "': expected realtime or batch");
}

OnMotionEnd ParseOnMotionEnd(const std::string& name) {
  if (name == "idle") return OnMotionEnd::kIdle;
  if (name == "end") return OnMotionEnd::kEnd;
  throw std::invalid_argument("on_motion_end '" + name + "': expected idle or end");
}

GenerationService::GenerationService(const MotionGenerator& generator,
                                     const TextEncoder& text_encoder, GenerationSettings settings)
    : settings_(std::move(settings)) {
  CheckSettings(settings_);
  state_ = std::make_unique<State>(generator, text_encoder, settings_.max_batch);
  state_->rest_frame = RestFrame();
  if (text_encoder.dim() != generator.config().transformer.text_dim) {
    throw std::invalid_argument("the text encoder gives " + std::to_string(text_encoder.dim()) +
                                " values; the model expects " +
                                std::to_string(generator.config().transformer.text_dim));
  }
  if (settings_.on_motion_end == OnMotionEnd::kIdle) {
    try {
      state_->idle_feature = text_encoder.Encode(settings_.idle_prompt);
    } catch (const TextEncoderError& e) {
      throw TextEncoderError(std::string("the idle prompt cannot be encoded (set another "
                                         "idle_prompt, or on_motion_end: end): ") +
                             e.what());
    }
  }
  if (settings_.pacing == Pacing::kRealTime) CalibrateRoundCosts(*state_, settings_);
  state_->thread = std::thread([this] { RunGenerationLoop(*state_, settings_); });
}

GenerationService::~GenerationService() {
  {
    std::lock_guard<std::mutex> lock(state_->mutex);
    state_->shutdown = true;
  }
  state_->work.notify_all();
  state_->thread.join();
}

msgs::CommandReply GenerationService::HandleCommand(std::string_view bytes) {
  msgs::MotionCommand command;
  try {
    command = msgs::DecodeMotionCommand(bytes);
  } catch (const msgs::DecodeError& e) {
    std::lock_guard<std::mutex> lock(state_->mutex);
    ++state_->counters.commands_rejected;
    ++state_->counters.commands_malformed;
    state_->errors["command"] = std::string("malformed command: ") + e.what();
    return Reject("", std::string("malformed command: ") + e.what());
  }
  return HandleCommand(command);
}

namespace {

using State = GenerationService::State;

// The capacity now (see Admission in generation_service.h). Mutex held.
Capacity CurrentCapacity(const State& s, const GenerationSettings& settings) {
  if (settings.pacing == Pacing::kBatch) {
    Capacity c;
    c.streams = settings.max_streams;
    c.paced = false;
    c.max_batch = settings.max_batch;
    return c;
  }
  const double latent_ms = s.generator.config().tae.frames_per_latent() / settings.fps * 1000;
  return RealTimeCapacity(s.costs, settings.max_streams, latent_ms, settings.capacity_margin);
}

// "3 streams in real time, 2 running (round of 3: 95 ms of 133 ms)".
std::string DescribeLoad(const Capacity& capacity, int running) {
  const std::string detail = CapacityDetail(capacity);
  return CapacityHeadline(capacity) + ", " + std::to_string(running) + " running" +
         (detail.empty() ? "" : " " + detail);
}

// A refused command, counted and kept as the node's last command error. Call with the mutex held.
msgs::CommandReply Refuse(State& s, const std::string& id, const std::string& reason) {
  ++s.counters.commands_rejected;
  s.errors["command"] = "stream '" + id + "': " + reason;
  return Reject(id, reason);
}

// The latents a prompt may run for before its motion ends: its max_duration (else the
// settings' default) in whole latents; 0 for no limit.
int64_t LatentLimit(const msgs::MotionCommand& command, const GenerationSettings& settings,
                    const ModelConfig& model) {
  const double duration =
      command.max_duration ? *command.max_duration : settings.default_duration_s;
  const double latent_seconds = model.tae.frames_per_latent() / settings.fps;
  // (The tolerance keeps e.g. 1.2 s = 9 latents from becoming 10 through float rounding.)
  return duration > 0 ? std::max<int64_t>(
                            1, static_cast<int64_t>(std::ceil(duration / latent_seconds - 1e-4)))
                      : 0;
}

// The refusal of a prompt with no word the encoder knows, or "" when it has one (or the settings
// accept such prompts).
std::string UnknownPromptRefusal(const PromptWords& words, const GenerationSettings& settings) {
  if (words.any_known || settings.accept_unknown_prompts) return "";
  // (A prompt is at most kMaxPromptBytes, so its words fit in the reason.)
  return std::string("no word the model knows in the prompt") +
         (words.unknown.empty() ? ": it names no motion"
                                : " (unknown: " + msgs::Join(words.unknown) + ")") +
         "; kinema_generation --vocabulary lists the words it knows";
}

// Everything about a start's or an append's prompt that the model decides, checked without the
// lock: the embedding or the text's encoding and its words, the sampler, steps and duration (the
// wire's limits are checked before). Fills `change`, `unknown_words` and `reading` (how the text
// encoder read the text, "" if as typed); returns why the command is refused, or "" when it is
// not.
std::string PreparePrompt(const msgs::MotionCommand& command, const GenerationSettings& settings,
                          const State& s, PromptChange* change,
                          std::vector<std::string>* unknown_words, std::string* reading) {
  const ModelConfig& model = s.generator.config();
  if (command.embedding) {
    if (static_cast<int>(command.embedding->size()) != model.transformer.text_dim) {
      return "the embedding has " + std::to_string(command.embedding->size()) +
             " values; the model's text feature has " + std::to_string(model.transformer.text_dim);
    }
    change->feature = *command.embedding;
  } else {
    // In real time a long encoding waits, between its steps, while the streams are not far
    // enough ahead (WaitForCushion says why); in batch pacing nothing is due, and it runs
    // straight through.
    EncodePause pause;
    if (settings.pacing == Pacing::kRealTime) {
      pause = [&s, &settings] { WaitForCushion(s, settings, kMaxEncodingPause); };
    }
    try {
      const PromptPlan plan = s.text_encoder.Plan(command.text);
      *reading = plan.reading;
      std::optional<ScopedBackgroundPriority> background;
      if (s.text_encoder.costly()) background.emplace();
      change->feature = s.text_encoder.EncodePausing(plan.parts.front(), pause);
      for (size_t i = 1; i < plan.parts.size(); ++i) {
        change->later_parts.push_back(s.text_encoder.EncodePausing(plan.parts[i], pause));
      }
    } catch (const std::exception& e) {
      return e.what();
    }
    PromptWords words = s.text_encoder.Words(command.text);
    if (words.unknown.size() > msgs::kMaxUnknownWords) words.unknown.resize(msgs::kMaxUnknownWords);
    *unknown_words = words.unknown;
    if (std::string refusal = UnknownPromptRefusal(words, settings); !refusal.empty()) {
      return refusal;
    }
  }
  if (command.sampling_steps &&
      static_cast<int>(*command.sampling_steps) > model.diffusion.train_steps) {
    return "sampling_steps " + std::to_string(*command.sampling_steps) +
           " is not available: this model has " + std::to_string(model.diffusion.train_steps) +
           " diffusion steps";
  }
  if (command.sampler) {
    try {
      ParseSamplingMethod(*command.sampler);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
  }
  change->latent_limit = LatentLimit(command, settings, model);
  return "";
}

// Starts (or replaces) the stream `command.stream` with its first prompt. Mutex held.
msgs::CommandReply StartStream(State& s, const GenerationSettings& settings,
                               const msgs::MotionCommand& command, PromptChange change) {
  const std::string& id = command.stream;
  StreamOptions options = s.generator.DefaultStreamOptions();
  options.max_latents = 0;  // the service counts latents per prompt itself
  if (command.guidance_scale) options.cfg_scale = *command.guidance_scale;
  options.seed = command.seed ? *command.seed : std::random_device{}();
  if (command.sampler) options.sampler = ParseSamplingMethod(*command.sampler);
  if (command.sampling_steps) options.sampling_steps = static_cast<int>(*command.sampling_steps);
  const auto it = s.streams.find(id);
  const bool replaces = it != s.streams.end();
  const int running = static_cast<int>(s.streams.size());
  const Capacity capacity = CurrentCapacity(s, settings);
  if (!replaces && running >= capacity.streams) {
    ++s.counters.streams_refused_capacity;
    return Refuse(s, id, "at capacity: " + DescribeLoad(capacity, running) + "; stop one first");
  }
  std::string note = "started; ";
  if (replaces) {  // it ends at the next PumpFrames, before the new stream's first frame
    it->second->retired = true;
    it->second->end_reason = "replaced";
    s.replaced.push_back(it->second);
    s.streams.erase(it);
    note += "replaced the running stream of this id; ";
  }
  note += "capacity " + DescribeLoad(capacity, replaces ? running : running + 1);
  auto slot = std::make_shared<StreamSlot>(DecoderConfig{NeutralSkeleton(), false});
  slot->id = id;
  slot->options = options;
  change.starts_stream = true;
  slot->changes.push_back(std::move(change));
  s.streams.emplace(id, std::move(slot));
  ++s.counters.streams_started;
  ++s.counters.commands_accepted;
  s.work.notify_all();
  return {true, note, id, {}};
}

// Queues the next prompt of a running stream. Mutex held.
msgs::CommandReply AppendPrompt(State& s, const msgs::MotionCommand& command, PromptChange change) {
  const std::string& id = command.stream;
  const auto it = s.streams.find(id);
  if (it == s.streams.end()) return Refuse(s, id, "no such stream; start it first");
  StreamSlot& slot = *it->second;
  if (slot.stop_requested || slot.generation_done) {
    return Refuse(s, id, "the stream has ended; start a new one");
  }
  if ((command.sampler && ParseSamplingMethod(*command.sampler) != slot.options.sampler) ||
      (command.sampling_steps &&
       static_cast<int>(*command.sampling_steps) != slot.options.sampling_steps)) {
    return Refuse(s, id, "the sampler and sampling_steps are set per stream, at start");
  }
  slot.changes.push_back(std::move(change));
  ++s.counters.commands_accepted;
  s.work.notify_all();
  return {true, "appended", id, {}};
}

// Makes the stream's next published frame its last. Mutex held.
msgs::CommandReply StopStream(State& s, const std::string& id) {
  const auto it = s.streams.find(id);
  if (it == s.streams.end()) return Refuse(s, id, "no such stream");
  if (it->second->stop_requested) return Refuse(s, id, "the stream is already stopping");
  it->second->stop_requested = true;
  ++s.counters.commands_accepted;
  return {true, "stopping", id, {}};
}

}  // namespace

msgs::CommandReply GenerationService::HandleCommand(const msgs::MotionCommand& command) {
  PromptChange change;
  std::vector<std::string> unknown_words;
  std::string reading;
  std::string refusal;
  try {
    msgs::CheckMotionCommand(command);  // the wire's rules, for a command built in code
  } catch (const msgs::DecodeError& e) {
    refusal = e.what();
  }
  if (refusal.empty() && command.action != msgs::CommandAction::kStop) {
    refusal = PreparePrompt(command, settings_, *state_, &change, &unknown_words, &reading);
  }
  if (refusal.empty() && command.action != msgs::CommandAction::kStart &&
      (command.guidance_scale || command.seed)) {
    refusal = "guidance_scale and seed are set per stream, at start";
  }
  std::lock_guard<std::mutex> lock(state_->mutex);
  msgs::CommandReply reply;
  if (!refusal.empty()) {
    reply = Refuse(*state_, command.stream, refusal);
  } else if (command.action == msgs::CommandAction::kStart) {
    reply = StartStream(*state_, settings_, command, std::move(change));
  } else if (command.action == msgs::CommandAction::kAppend) {
    reply = AppendPrompt(*state_, command, std::move(change));
  } else {
    reply = StopStream(*state_, command.stream);
  }
  if (reply.accepted && !reading.empty()) {
    const std::string note = "read as: " + reading;
    reply.reason = reply.reason.empty() ? note : reply.reason + "; " + note;
    if (reply.reason.size() > msgs::kMaxReasonBytes) reply.reason.resize(msgs::kMaxReasonBytes);
  }
  if (!unknown_words.empty()) ++state_->counters.prompts_with_unknown_words;
  reply.unknown_words = std::move(unknown_words);
  return reply;
}

namespace {

// One PumpFrames call: publishes what is due of each stream by `now` into `out`, anchoring each
// stream's timestamps and counting late frames. Mutex held.
class FramePump {
 public:
  FramePump(State& s, const GenerationSettings& settings, Clock::time_point now)
      : s_(s),
        settings_(settings),
        now_(now),
        frame_period_(std::chrono::duration_cast<Clock::duration>(
            std::chrono::duration<double>(1.0 / settings.fps))),
        next_due_(now + std::chrono::milliseconds(10)) {}

  // Publishes the slot's due frames; returns whether the stream has ended.
  bool Pump(StreamSlot& slot) {
    if (slot.stop_requested) return PumpStopping(slot);
    while (!slot.buffer.empty()) {
      // Batch: the newest frame waits for the next latent, so that when the motion ends it is
      // known to be the last and carries end_of_stream (instead of a repeated pose).
      if (settings_.pacing == Pacing::kBatch && !slot.generation_done && slot.buffer.size() == 1) {
        break;
      }
      if (settings_.pacing == Pacing::kRealTime && slot.published_any) {
        const Clock::time_point due = DueOf(slot, slot.buffer.front().frame.frame) -
                                      settings_.publish_lead_frames * frame_period_;
        if (due > now_) {
          next_due_ = std::min(next_due_, due);
          break;
        }
      }
      const bool last = slot.generation_done && slot.buffer.size() == 1;
      Publish(slot, std::move(slot.buffer.front().frame), slot.buffer.front().ready, last);
      slot.buffer.pop_front();
      if (last) return true;
    }
    if (slot.generation_done && slot.buffer.empty() && !slot.busy) {
      PublishFinalPose(slot);  // everything went out before the end was known, or nothing came
      return true;
    }
    return false;
  }

  // Ends the stream now: its next buffered frame (the others are discarded), else its final
  // pose, flagged end_of_stream. For a stream that is retired, or ended without waiting.
  void End(StreamSlot& slot) {
    if (slot.buffer.empty()) {
      PublishFinalPose(slot);
      return;
    }
    Publish(slot, std::move(slot.buffer.front().frame), slot.buffer.front().ready, true);
    s_.counters.frames_discarded += slot.buffer.size() - 1;
    slot.buffer.clear();
  }

  std::vector<msgs::SmplFrame>& frames() { return out_; }
  Clock::time_point next_due() const { return next_due_; }

 private:
  // A stream asked to stop: its next frame, flagged end_of_stream, is its last.
  bool PumpStopping(StreamSlot& slot) {
    if (slot.buffer.empty() && slot.busy) return false;  // the frame being generated is the last
    End(slot);
    return true;
  }

  // The last published pose once more or, when the stream published nothing, the rest pose as
  // its frame 0; flagged end_of_stream.
  void PublishFinalPose(StreamSlot& slot) {
    msgs::SmplFrame frame;
    if (slot.published_any) {
      frame = slot.last_published;
      ++frame.frame;
    } else {
      frame = s_.rest_frame;
      frame.stream = slot.id;
      frame.frame = 0;
      frame.segment = 0;
      frame.fps = static_cast<float>(settings_.fps);
    }
    Publish(slot, std::move(frame), now_, true);
  }

  Clock::time_point DueOf(const StreamSlot& slot, uint64_t k) const {
    return slot.anchor + static_cast<int64_t>(k - slot.anchor_frame) * frame_period_;
  }

  void Anchor(StreamSlot& slot, uint64_t k) {
    slot.anchor = now_;
    slot.anchor_frame = k;
    slot.wall_anchor_ns = msgs::WallNs();
  }

  // `ready`: when the frame was generated (a repeated last pose is ready at once).
  void Publish(StreamSlot& slot, msgs::SmplFrame frame, Clock::time_point ready, bool last) {
    const uint64_t k = frame.frame;
    if (!slot.published_any || settings_.pacing == Pacing::kBatch) {
      Anchor(slot, k);
    } else {
      const Clock::time_point due = DueOf(slot, k);
      if (now_ - due > settings_.underrun_tolerance) {  // late: count why, and re-anchor
        if (ready - due > settings_.underrun_tolerance) {
          ++s_.counters.underruns;  // generation was behind
        } else {
          ++s_.counters.late_publishes;  // the frame was ready; publishing was delayed
        }
        Anchor(slot, k);
      }
    }
    frame.t_mono_ns = MonoNs(now_);
    frame.t_wall_ns =
        slot.wall_anchor_ns +
        std::chrono::duration_cast<std::chrono::nanoseconds>(DueOf(slot, k) - slot.anchor).count();
    frame.end_of_stream = last;
    frame.end_reason = last ? slot.end_reason : "";
    slot.published_any = true;
    slot.last_published = frame;
    ++s_.counters.frames_published;
    out_.push_back(std::move(frame));
  }

  State& s_;
  const GenerationSettings& settings_;
  const Clock::time_point now_;
  const Clock::duration frame_period_;
  Clock::time_point next_due_;
  std::vector<msgs::SmplFrame> out_;  // published after the lock is released
};

}  // namespace

Clock::time_point GenerationService::PumpFrames(Clock::time_point now, const FrameSink& sink) {
  State& s = *state_;
  FramePump pump(s, settings_, now);
  {
    std::lock_guard<std::mutex> lock(s.mutex);
    for (const std::shared_ptr<StreamSlot>& slot : s.replaced) pump.End(*slot);
    s.replaced.clear();
    for (auto it = s.streams.begin(); it != s.streams.end();) {
      StreamSlot& slot = *it->second;
      if (pump.Pump(slot)) {
        slot.retired = true;
        slot.buffer.clear();
        it = s.streams.erase(it);
      } else {
        ++it;
      }
    }
    s.work.notify_all();  // buffers have room again
  }
  for (msgs::SmplFrame& frame : pump.frames()) sink(frame);
  return pump.next_due();
}

void GenerationService::EndAllStreams(Clock::time_point now, const FrameSink& sink) {
  State& s = *state_;
  FramePump pump(s, settings_, now);
  {
    std::lock_guard<std::mutex> lock(s.mutex);
    for (const std::shared_ptr<StreamSlot>& slot : s.replaced) pump.End(*slot);
    s.replaced.clear();
    for (auto& [id, slot] : s.streams) {
      slot->retired = true;  // a latent being generated goes nowhere
      slot->end_reason = "shutdown";
      pump.End(*slot);
    }
    s.streams.clear();
    s.work.notify_all();
  }
  for (msgs::SmplFrame& frame : pump.frames()) sink(frame);
}

Capacity GenerationService::capacity() const {
  std::lock_guard<std::mutex> lock(state_->mutex);
  return CurrentCapacity(*state_, settings_);
}

GenerationCounters GenerationService::counters() const {
  std::lock_guard<std::mutex> lock(state_->mutex);
  GenerationCounters c = state_->counters;
  c.streams_active = state_->streams.size();
  c.capacity = static_cast<uint64_t>(CurrentCapacity(*state_, settings_).streams);
  return c;
}

std::map<std::string, std::string> GenerationService::errors() const {
  std::lock_guard<std::mutex> lock(state_->mutex);
  return state_->errors;
}

bool GenerationService::HasStream(const std::string& id) const {
  std::lock_guard<std::mutex> lock(state_->mutex);
  return state_->streams.count(id) > 0;
}

}  // namespace kinema::model
