#include "model/generation/generation_service.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

#include "model/generation/generation_loop.h"
#include "msgs/decode_error.h"

namespace kinema::model {
namespace {

using Clock = std::chrono::steady_clock;

msgs::CommandReply Reject(const std::string& stream, const std::string& reason) {
  return {false, reason, stream};
}

int64_t WallNowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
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
  require(s.max_text_bytes >= 1, "max_text_bytes must be >= 1");
  require(s.max_guidance_scale >= 0, "max_guidance_scale must be >= 0");
  require(s.max_duration_s > 0, "max_duration_s must be > 0");
  require(s.default_duration_s >= 0, "default_duration_s must be >= 0 (0: until the end latent)");
  require(s.fps > 0, "fps must be > 0");
  require(s.underrun_tolerance.count() >= 0, "underrun_tolerance must be >= 0");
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
    : settings_(std::move(settings)), state_(std::make_unique<State>(generator, text_encoder)) {
  CheckSettings(settings_);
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

msgs::CommandReply GenerationService::HandleCommand(const msgs::MotionCommand& command) {
  const ModelConfig& model = state_->generator.config();
  const std::string& id = command.stream;
  const auto reject = [&](const std::string& reason) {
    std::lock_guard<std::mutex> lock(state_->mutex);
    ++state_->counters.commands_rejected;
    state_->errors["command"] = "stream '" + id + "': " + reason;
    return Reject(id, reason);
  };

  // Everything that can be checked without the lock: text, embedding, options.
  PromptChange change;
  if (command.action != msgs::CommandAction::kStop) {
    if (command.text.size() > settings_.max_text_bytes) {
      return reject("the text has " + std::to_string(command.text.size()) +
                    " bytes; this node accepts at most " +
                    std::to_string(settings_.max_text_bytes));
    }
    if (command.embedding) {
      if (static_cast<int>(command.embedding->size()) != model.transformer.text_dim) {
        return reject("the embedding has " + std::to_string(command.embedding->size()) +
                      " values; the model's text feature has " +
                      std::to_string(model.transformer.text_dim));
      }
      change.feature = *command.embedding;
    } else {
      try {
        change.feature = state_->text_encoder.Encode(command.text);
      } catch (const std::exception& e) {
        return reject(e.what());
      }
    }
    if (command.sampling_steps &&
        static_cast<int>(*command.sampling_steps) > model.diffusion.train_steps) {
      return reject("sampling_steps " + std::to_string(*command.sampling_steps) +
                    " is not available: this model has " +
                    std::to_string(model.diffusion.train_steps) + " diffusion steps");
    }
    if (command.sampler) {
      try {
        ParseSamplingMethod(*command.sampler);
      } catch (const std::invalid_argument& e) {
        return reject(e.what());
      }
    }
    double duration = settings_.default_duration_s;
    if (command.max_duration) {
      if (*command.max_duration > settings_.max_duration_s) {
        return reject("max_duration " + std::to_string(*command.max_duration) +
                      " s is beyond this node's limit of " +
                      std::to_string(settings_.max_duration_s) + " s");
      }
      duration = *command.max_duration;
    }
    const double latent_seconds = model.tae.frames_per_latent() / settings_.fps;
    // (The tolerance keeps e.g. 1.2 s = 9 latents from becoming 10 through float rounding.)
    change.latent_limit =
        duration > 0 ? std::max<int64_t>(
                           1, static_cast<int64_t>(std::ceil(duration / latent_seconds - 1e-4)))
                     : 0;
  }
  if (command.action != msgs::CommandAction::kStart && (command.guidance_scale || command.seed)) {
    return reject("guidance_scale and seed are set per stream, at start");
  }

  std::lock_guard<std::mutex> lock(state_->mutex);
  State& s = *state_;
  const auto rejected = [&](const std::string& reason) {
    ++s.counters.commands_rejected;
    s.errors["command"] = "stream '" + id + "': " + reason;
    return Reject(id, reason);
  };
  const auto it = s.streams.find(id);
  switch (command.action) {
    case msgs::CommandAction::kStart: {
      StreamOptions options = s.generator.DefaultStreamOptions();
      options.max_latents = 0;  // the service counts latents per prompt itself
      if (command.guidance_scale) {
        if (*command.guidance_scale > settings_.max_guidance_scale) {
          return rejected("guidance_scale " + std::to_string(*command.guidance_scale) +
                          " is beyond this node's limit of " +
                          std::to_string(settings_.max_guidance_scale));
        }
        options.cfg_scale = *command.guidance_scale;
      }
      options.seed = command.seed ? *command.seed : std::random_device{}();
      if (command.sampler) options.sampler = ParseSamplingMethod(*command.sampler);
      if (command.sampling_steps)
        options.sampling_steps = static_cast<int>(*command.sampling_steps);
      const bool replaces = it != s.streams.end();
      if (!replaces && static_cast<int>(s.streams.size()) >= settings_.max_streams) {
        return rejected("the node is at capacity (" + std::to_string(settings_.max_streams) +
                        " streams); stop one first");
      }
      std::string note = "started";
      if (replaces) {
        it->second->retired = true;
        s.counters.frames_discarded += it->second->buffer.size();
        s.streams.erase(it);
        note = "started; replaced the running stream of this id";
      }
      auto slot = std::make_shared<StreamSlot>(DecoderConfig{NeutralSkeleton(), false});
      slot->id = id;
      slot->options = options;
      change.starts_stream = true;
      slot->changes.push_back(std::move(change));
      s.streams.emplace(id, std::move(slot));
      ++s.counters.streams_started;
      ++s.counters.commands_accepted;
      s.work.notify_all();
      return {true, note, id};
    }
    case msgs::CommandAction::kAppend: {
      if (it == s.streams.end()) return rejected("no such stream; start it first");
      StreamSlot& slot = *it->second;
      if (slot.stop_requested || slot.generation_done) {
        return rejected("the stream has ended; start a new one");
      }
      if ((command.sampler && ParseSamplingMethod(*command.sampler) != slot.options.sampler) ||
          (command.sampling_steps &&
           static_cast<int>(*command.sampling_steps) != slot.options.sampling_steps)) {
        return rejected("the sampler and sampling_steps are set per stream, at start");
      }
      slot.changes.push_back(std::move(change));
      ++s.counters.commands_accepted;
      s.work.notify_all();
      return {true, "appended", id};
    }
    case msgs::CommandAction::kStop: {
      if (it == s.streams.end()) return rejected("no such stream");
      if (it->second->stop_requested) return rejected("the stream is already stopping");
      it->second->stop_requested = true;
      ++s.counters.commands_accepted;
      return {true, "stopping", id};
    }
  }
  return rejected("unknown action");
}

Clock::time_point GenerationService::PumpFrames(Clock::time_point now, const FrameSink& sink) {
  State& s = *state_;
  const auto frame_period = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(1.0 / settings_.fps));
  Clock::time_point next_due = now + std::chrono::milliseconds(10);
  const auto due_of = [&](const StreamSlot& slot, uint64_t k) {
    return slot.anchor + static_cast<int64_t>(k - slot.anchor_frame) * frame_period;
  };
  std::vector<msgs::SmplFrame> out;  // published after the lock is released

  {
    std::lock_guard<std::mutex> lock(s.mutex);
    for (auto it = s.streams.begin(); it != s.streams.end();) {
      StreamSlot& slot = *it->second;
      bool finished = false;
      // `ready`: when the frame was generated (a repeated last pose is ready at once).
      const auto publish = [&](msgs::SmplFrame frame, Clock::time_point ready, bool last) {
        const uint64_t k = frame.frame;
        if (!slot.published_any || settings_.pacing == Pacing::kBatch) {
          slot.anchor = now;
          slot.anchor_frame = k;
          slot.wall_anchor_ns = WallNowNs();
        } else {
          const Clock::time_point due = due_of(slot, k);
          if (now - due > settings_.underrun_tolerance) {  // late: count why, and re-anchor
            if (ready - due > settings_.underrun_tolerance) {
              ++s.counters.underruns;  // generation was behind
            } else {
              ++s.counters.late_publishes;  // the frame was ready; publishing was delayed
            }
            slot.anchor = now;
            slot.anchor_frame = k;
            slot.wall_anchor_ns = WallNowNs();
          }
        }
        frame.t_mono_ns = MonoNs(now);
        frame.t_wall_ns =
            slot.wall_anchor_ns +
            std::chrono::duration_cast<std::chrono::nanoseconds>(due_of(slot, k) - slot.anchor)
                .count();
        frame.end_of_stream = last;
        slot.published_any = true;
        slot.last_published = frame;
        ++s.counters.frames_published;
        out.push_back(std::move(frame));
      };

      if (slot.stop_requested) {
        if (!slot.buffer.empty()) {
          publish(std::move(slot.buffer.front().frame), slot.buffer.front().ready, true);
          s.counters.frames_discarded += slot.buffer.size() - 1;
          finished = true;
        } else if (!slot.busy) {
          if (slot.published_any) {  // nothing buffered or coming: the last pose, once more
            msgs::SmplFrame frame = slot.last_published;
            ++frame.frame;
            publish(std::move(frame), now, true);
          }
          finished = true;
        }
      } else {
        while (!slot.buffer.empty()) {
          const uint64_t k = slot.buffer.front().frame.frame;
          // Batch: the newest frame waits for the next latent, so that when the motion ends it
          // is known to be the last and carries end_of_stream (instead of a repeated pose).
          if (settings_.pacing == Pacing::kBatch && !slot.generation_done &&
              slot.buffer.size() == 1) {
            break;
          }
          if (settings_.pacing == Pacing::kRealTime && slot.published_any) {
            const Clock::time_point due =
                due_of(slot, k) - settings_.publish_lead_frames * frame_period;
            if (due > now) {
              next_due = std::min(next_due, due);
              break;
            }
          }
          const bool last = slot.generation_done && slot.buffer.size() == 1;
          publish(std::move(slot.buffer.front().frame), slot.buffer.front().ready, last);
          slot.buffer.pop_front();
          if (last) finished = true;
        }
        if (slot.generation_done && slot.buffer.empty() && !finished && !slot.busy) {
          if (slot.published_any) {  // everything went out before the end was known
            msgs::SmplFrame frame = slot.last_published;
            ++frame.frame;
            publish(std::move(frame), now, true);
          }
          finished = true;
        }
      }
      if (finished) {
        slot.retired = true;
        slot.buffer.clear();
        it = s.streams.erase(it);
      } else {
        ++it;
      }
    }
    s.work.notify_all();  // buffers have room again
  }
  for (msgs::SmplFrame& frame : out) sink(frame);
  return next_due;
}

GenerationCounters GenerationService::counters() const {
  std::lock_guard<std::mutex> lock(state_->mutex);
  GenerationCounters c = state_->counters;
  c.streams_active = state_->streams.size();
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
