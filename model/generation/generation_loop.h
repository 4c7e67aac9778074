// Internal to the generation service: the state shared by the command, publishing and
// generation threads (see model/generation/generation_service.h for the semantics).
#pragma once

#include <chrono>
#include <condition_variable>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "model/generation/generation_service.h"
#include "model/generation/round_costs.h"
#include "model/motion/motion_codec.h"

namespace kinema::model {

// A change of prompt, queued by a command (or by the idle policy) and applied by the generation
// thread before the stream's next latent.
struct PromptChange {
  bool starts_stream = false;                   // Start (a new motion) rather than Append
  std::vector<float> feature;                   // the prompt's text feature (of its first part)
  std::vector<std::vector<float>> later_parts;  // the features of its plan's later parts
  int64_t latent_limit = 0;  // latents for this prompt before its motion ends; 0: none
  bool idle = false;         // the idle prompt, appended by on_motion_end: idle
};

// A generated frame waiting to be published, with when it became ready: a frame published late
// is an underrun only if it was not ready when due (otherwise the publisher was late).
struct BufferedFrame {
  msgs::SmplFrame frame;
  std::chrono::steady_clock::time_point ready;
};

// One stream. Fields marked [gen] belong to the generation thread (touched only by the thread
// that holds `busy`, or under the mutex when not busy); all others are under the mutex.
struct StreamSlot {
  std::string id;
  StreamOptions options;

  std::unique_ptr<MotionStream> stream;  // [gen]
  StreamingDecoder decoder;              // [gen] the codec: carries heading and root path
  MotionChunk chunk;                     // [gen] reused
  std::vector<SmplPose> poses;           // [gen] reused
  uint32_t segment = 0;                  // [gen] segment of the frames being generated
  uint64_t next_frame = 0;               // [gen] index of the next generated frame
  double lift = 0.0;                     // [gen] m on the root height: frame 0's lift
  int64_t segment_latents = 0;           // [gen] latents generated for the current prompt
  int64_t latent_limit = 0;              // [gen] of the current prompt; 0: none
  bool idle = false;                     // [gen] the current prompt is the idle prompt

  std::deque<PromptChange> changes;  // queued prompt changes, applied in order
  std::deque<BufferedFrame> buffer;  // generated, not yet published
  bool busy = false;                 // the generation thread is working on it
  bool stop_requested = false;       // publish one more frame, flagged end_of_stream
  bool generation_done = false;      // nothing more will be generated (ended or failed)
  bool retired = false;              // replaced or finished: no longer in the stream map
  // On its end-of-stream frame: why it ended when not normally ("replaced", "failed: ...",
  // "shutdown"); empty for a stop or the motion's end.
  std::string end_reason;
  uint64_t last_served = 0;  // round counter when last generated (fairness)

  // Publishing.
  bool published_any = false;
  msgs::SmplFrame last_published;
  std::chrono::steady_clock::time_point anchor;  // publication time of frame anchor_frame
  uint64_t anchor_frame = 0;
  int64_t wall_anchor_ns = 0;  // wall clock at anchor

  explicit StreamSlot(DecoderConfig decoder_config) : decoder(decoder_config) {}
};

struct GenerationService::State {
  State(const MotionGenerator& generator, const TextEncoder& text_encoder, int max_batch)
      : generator(generator), text_encoder(text_encoder), costs(max_batch) {}

  const MotionGenerator& generator;
  const TextEncoder& text_encoder;
  std::vector<float> idle_feature;  // empty unless on_motion_end is kIdle
  msgs::SmplFrame rest_frame;       // the pose of a stream that produced no motion (its pose only)

  mutable std::mutex mutex;
  std::condition_variable work;  // a stream became eligible, or shutdown
  std::map<std::string, std::shared_ptr<StreamSlot>> streams;
  // Streams replaced by a start of the same id, retired: their end-of-stream frame goes out at
  // the next PumpFrames, before any frame of the stream that replaced them.
  std::vector<std::shared_ptr<StreamSlot>> replaced;
  RoundCosts costs;  // real-time pacing: calibrated at construction, updated by every round
  mutable std::condition_variable generated;  // a round's frames were buffered (WaitForCushion)
  GenerationCounters counters;
  std::map<std::string, std::string> errors;
  uint64_t rounds = 0;
  bool shutdown = false;
  std::thread thread;  // the generation thread
};

// The generation thread's loop (model/generation/generation_loop.cc): runs until
// state.shutdown. When it has no stream left, it gives the memory they held back to the system.
void RunGenerationLoop(GenerationService::State& state, const GenerationSettings& settings);

// Background work (encoding a prompt) calls this between its steps, with real-time pacing: it
// returns once every stream that is being generated has at least two thirds of
// settings.buffer_frames generated ahead, or after `max_wait` (so that it cannot be starved), or
// at once when the streams are not served in real time anyway.
// Work that runs beside the rounds slows them far more than its share of CPU time says (a large
// text encoder takes the caches and the memory bandwidth their weights need, whatever its thread
// priority); while the streams are that far ahead, a step of it cannot make a frame late, and
// when they fall behind it waits until the generation has caught up.
void WaitForCushion(const GenerationService::State& state, const GenerationSettings& settings,
                    std::chrono::milliseconds max_wait);

// Times rounds of throwaway streams (a zero text feature, the model's default sampler, never
// ending) as the generation loop runs them: one untimed round that starts them all, then the
// median of `rounds` timed rounds at min(max_batch, max_streams) streams and at ..., 4, 2, 1.
// Fills state.costs. Run before the generation thread starts.
void CalibrateRoundCosts(GenerationService::State& state, const GenerationSettings& settings,
                         int rounds = 3);

}  // namespace kinema::model
