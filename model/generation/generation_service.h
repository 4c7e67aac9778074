// The generation service: MotionCommands in, SmplFrames out, for several streams at once.
//
// It is the generation node without its sockets (model/generation/generation_node.h adds those), so
// that the stream semantics can be driven and tested directly:
//
//   HandleCommand(bytes) ──▶ CommandReply        (any thread; validates everything it can)
//         │ start / append / stop, as operations queued on the stream
//         ▼
//   generation thread: per stream, MotionStream::Next() latent by latent, decoded by the codec
//         │ frames_per_latent SmplFrames per latent, into the stream's bounded buffer
//         ▼
//   PumpFrames(now, sink) ──▶ frames due by `now`  (the publishing thread; never blocks on
//                                                   generation)
//
// Streams:
//  * start: a new stream, admitted if the node has capacity for it (see Admission). Frames
//    begin as soon as the first latent is decoded. A running stream of the same id is replaced
//    (always admitted): it ends as a stop would end it, but at once, at the next PumpFrames:
//    its next buffered frame (else its last pose once more, else the rest pose below) goes out
//    flagged end_of_stream, before the new stream's frame 0; its other buffered frames are
//    dropped. Both carry the same id: a consumer tells the new stream by its frame index
//    restarting at 0.
//  * append: the new prompt conditions the next latents while the latents so far stay as
//    context, and the codec decoder keeps its heading and root path, so the new segment's first
//    frame continues the last one. The segment index increments.
//  * stop: the next frame published is the stream's last and carries end_of_stream; frames
//    generated beyond it are discarded (a robot told to stop should not play seconds of buffered
//    motion first). If nothing is buffered, the frame being generated is the last; if nothing is
//    being generated either, the last pose is published once more as the final frame (the rest
//    pose, below, when there was none).
//  * When a prompt's motion ends (the model reaches its end latent, or the prompt's
//    max_duration passes) and no new prompt has arrived, `on_motion_end` decides: kIdle appends
//    `idle_prompt` (the robot keeps standing, alive, until told otherwise: the default), kEnd
//    ends the stream (its last frame carries end_of_stream). Never a silent stall: an idle
//    prompt whose motion ends before its first latent ends the stream too.
//  * Streams longer than the model's block size keep going: the model slides its window.
//  * NaN or Inf from the model, or a frame the codec rejects, ends that stream: its last good
//    frame carries end_of_stream and the error is kept (errors()); other streams go on.
//  * Every accepted stream ends with exactly one frame carrying end_of_stream, also one that
//    produced no motion (its first latent was the end latent, or failed, or it was stopped or
//    replaced before its first frame): it publishes a single frame 0, the rest pose of the
//    neutral skeleton (identity rotations, a T-pose) at the origin facing +Z with its lowest
//    joint on the floor (y = 0), where the codec puts a motion's first frame, flagged
//    end_of_stream. EndAllStreams ends every stream at once the same way (the node's shutdown).
//
// Admission: in real-time pacing a start is admitted only if the node can then serve every
// stream in real time at the measured cost. Each stream needs one latent per latent period
// (frames_per_latent / fps); n streams take ceil(n / max_batch) rounds per period, and their
// estimated time must stay within capacity_margin of the period. The cost of a round of n
// streams is calibrated at construction (a few rounds of throwaway streams at 1, 2, 4, ...
// streams) and follows the real rounds (but those that start a stream, a one-off) through a
// moving median (model/generation/round_costs.h).
// A start beyond that capacity, or beyond max_streams, is refused with a reason that gives the
// capacity and the load ("at capacity: 3 streams in real time, 3 running (round of 3: 95 ms of
// 133 ms); stop one first"); an accepted start's reason gives them too. So under overload new
// streams are refused and the running ones keep real time. One stream is admitted even when
// not even one can be served in real time (its underruns show it). In batch pacing only
// max_streams limits.
//
// Memory: when the last stream has ended, the generation thread gives their memory back to the
// system: the model's caches (MotionGenerator::ReleaseCaches), then the heap's free pages (glibc
// keeps what a thread freed in its arena otherwise). The resident size returns to about what it
// was before the streams (bench/generation_memory measures it).
//
// Pacing: kRealTime publishes frame k of a stream at anchor + (k - anchor_frame) / fps (less
// publish_lead_frames periods), the anchor being its first frame's publication; generation runs
// ahead by at most buffer_frames.
// If a frame is not ready when due, that is an underrun: it is counted, published as soon as it
// is ready, and the schedule re-anchors on it (no frame is skipped, duplicated or bunched up).
// A frame that was ready but went out late because PumpFrames itself ran late is counted apart
// (late_publishes) and re-anchors the same way.
// kBatch publishes every frame as soon as it is decoded, except that a stream's newest frame
// waits for the next latent (or the end of the motion), so that the last frame can carry
// end_of_stream. In real time, if the end becomes known only after the last frame was due, the
// last pose is published once more with end_of_stream.
//
// Several streams share one generation thread, served in order of least buffered motion
// (ties: the least recently served). Each round takes up to max_batch streams that need work
// (and, to fill the batch, those that will within the next latent's frames, so that streams
// started apart share rounds), applies their queued prompt changes and samples the next latent of
// each in one MotionGenerator::NextBatch (MotionStreamer runs their diffusion-head steps as one
// batch, which raises total throughput; each stream's motion is the same as alone, up to float
// rounding). max_batch 1 serves one stream per round with MotionStream::Next()'s exact results.
//
// Threading: HandleCommand and PumpFrames may be called from different threads; all shared
// state is behind one mutex that the generation thread holds only between latents.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <string_view>

#include "model/generation/round_costs.h"
#include "model/motion_generator.h"
#include "model/text/text_encoder.h"
#include "msgs/motion_command.h"
#include "msgs/smpl_frame.h"

namespace kinema::model {

enum class Pacing { kRealTime, kBatch };
enum class OnMotionEnd { kIdle, kEnd };

struct GenerationSettings {
  Pacing pacing = Pacing::kRealTime;
  int buffer_frames = 12;  // frames generated ahead per stream (0.4 s at 30 fps): also how
                           // long an append takes to show, so kept short
  // Real time: frames go out up to this many frame periods before they are due (t_wall_ns stays
  // the due time; underruns are still judged against it), so that a consumer that looks ahead
  // (the retargeter's balance filter holds balance.preview_frames) adds no delay. An append
  // shows this much later.
  int publish_lead_frames = 0;
  int max_streams = 8;  // concurrent streams, at most; a start beyond is rejected
  // Real time: a start is admitted when the rounds that give every stream a latent take at most
  // this fraction of a latent's duration (frames_per_latent / fps), at the measured cost; in
  // (0, 1]. The rest is headroom for the publishing thread and the cost's variation.
  double capacity_margin = 0.8;
  int max_batch = 8;               // streams sampled together in one batched model step
                                   // (MotionGenerator::NextBatch); 1: one stream at a time
  double default_duration_s = 20;  // a prompt's motion when the command gives no max_duration,
                                   // unless the model ends it sooner (0: until the end latent)
  OnMotionEnd on_motion_end = OnMotionEnd::kIdle;
  std::string idle_prompt = "a person stands still";
  // A prompt with no word the text encoder knows (TextEncoder::Words): refused, naming its
  // unknown words (false), or accepted with them listed in the reply (true).
  bool accept_unknown_prompts = false;
  double fps = 30;  // frame rate of the model's frames
  // A frame published later than its due time by more than this is late: an underrun if it was
  // not generated by then, a late publish if it was.
  std::chrono::microseconds underrun_tolerance{5000};
};

// Counters since construction (reported in NodeStatus).
struct GenerationCounters {
  uint64_t commands_accepted = 0;
  uint64_t commands_rejected = 0;  // malformed ones included
  uint64_t commands_malformed = 0;
  uint64_t streams_started = 0;
  uint64_t streams_failed = 0;
  uint64_t latents = 0;           // latents generated, all streams
  uint64_t frames_published = 0;  // frames handed to the sink
  uint64_t frames_discarded = 0;  // generated but not published (stop, replaced stream)
  uint64_t underruns = 0;         // frames not generated by their due time (real-time pacing)
  uint64_t late_publishes = 0;    // frames ready in time but published late: the publishing
                                  // thread was delayed (e.g. starved of CPU), not generation
  uint64_t streams_refused_capacity = 0;    // starts refused at capacity (or max_streams)
  uint64_t prompts_with_unknown_words = 0;  // start/append prompts with a word the model lacks
  uint64_t streams_active = 0;              // at the time of the snapshot
  uint64_t capacity = 0;                    // streams admitted at most, at the time of the snapshot
};

class GenerationService {
 public:
  // `generator` and `text_encoder` must outlive the service. The empty prompt and, with kIdle,
  // the idle prompt are encoded here: throws TextEncoderError if the idle prompt cannot be
  // encoded (the message says to set another or choose on_motion_end: end), and
  // std::invalid_argument for bad settings.
  // In real-time pacing the constructor also calibrates the cost of a round (see Admission):
  // a few latents per batch size, before it returns.
  GenerationService(const MotionGenerator& generator, const TextEncoder& text_encoder,
                    GenerationSettings settings);
  ~GenerationService();  // stops the generation thread
  GenerationService(const GenerationService&) = delete;
  GenerationService& operator=(const GenerationService&) = delete;

  // Decodes and validates a MotionCommand and queues it. Never throws: a malformed or refused
  // command gets a reply with accepted = false and the reason. The limits of a command (prompt
  // bytes, guidance scale, max_duration, ...) are the wire's (msgs/limits.h, checked by
  // msgs::CheckMotionCommand, also for a command given as a struct); the node adds its model's
  // (text width, diffusion steps, samplers) and its capacity.
  msgs::CommandReply HandleCommand(std::string_view bytes);
  msgs::CommandReply HandleCommand(const msgs::MotionCommand& command);

  // Hands every frame due by `now` to `sink`, in order per stream; frame.seq is left for the
  // sink (the publisher's counter). Returns when the next frame will be due (now + 10 ms at the
  // latest, so that new frames are noticed), for the caller's poll timeout.
  using FrameSink = std::function<void(msgs::SmplFrame& frame)>;
  std::chrono::steady_clock::time_point PumpFrames(std::chrono::steady_clock::time_point now,
                                                   const FrameSink& sink);

  // Ends every stream now, as a stop would but without waiting for a latent being generated:
  // each one's next buffered frame, else its last pose once more, else the rest pose, flagged
  // end_of_stream, handed to `sink` (streams replaced since the last PumpFrames first).
  void EndAllStreams(std::chrono::steady_clock::time_point now, const FrameSink& sink);

  // How many streams a start may bring the node to, now (see Admission).
  Capacity capacity() const;

  GenerationCounters counters() const;
  // The last error of each kind ("generation", "command"), for NodeStatus.
  std::map<std::string, std::string> errors() const;
  // Whether a stream of this id exists (not yet ended or replaced).
  bool HasStream(const std::string& id) const;
  const GenerationSettings& settings() const { return settings_; }

  struct State;  // shared with the generation thread (model/generation/)

 private:
  const GenerationSettings settings_;
  std::unique_ptr<State> state_;
};

// "realtime"/"batch", "idle"/"end": throw std::invalid_argument naming the value otherwise.
Pacing ParsePacing(const std::string& name);
OnMotionEnd ParseOnMotionEnd(const std::string& name);

}  // namespace kinema::model
