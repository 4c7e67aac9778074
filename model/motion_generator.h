// Text to motion, streamed latent by latent: the interface the generation node drives.
//
// A MotionGenerator is an immutable, loaded model. It makes MotionStreams; each stream is one
// motion being generated (its own context, caches, noise and workspace). A stream is used from
// one thread at a time; several streams of one generator may run concurrently on different
// threads. Streams are move-only (held by unique_ptr) and must not outlive their generator.
//
// A stream: Start(prompt) begins a motion (the prompt's parts, TextEncoder::Plan, played in
// order: see QueueParts); each Next() samples the next latent and returns its decoded frames
// (frames_per_latent of them, de-normalised 272-dim features, 30 fps), until the
// sampled latent comes within end_threshold of the model's end latent (that latent is not
// emitted). Append(prompt) changes the text while keeping the motion so far as context: the
// transformer sequence becomes [new text, previous latents..., new latents...]; once it reaches
// the block size the oldest latents leave the context window. Decoding always continues the
// motion (the causal decoder keeps its left context).
//
// No LibTorch type appears here: the implementation (model/torch/) hides it.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "model/model_config.h"
#include "model/sampling/noise.h"
#include "model/sampling/sampling_method.h"

namespace kinema::model {

// Per-stream settings; MotionGenerator::DefaultStreamOptions() gives the model config's.
struct StreamOptions {
  float cfg_scale = 4.0f;    // classifier-free guidance; 1 = conditional branch only
  float temperature = 1.0f;  // scales the per-step DDPM noise
  // How each latent is denoised, and in how many steps: in [1, diffusion.train_steps], evenly
  // respaced over the model's timesteps; 0: the model's diffusion.sampling_steps.
  SamplingMethod sampler = SamplingMethod::kDdpm;
  int sampling_steps = 0;
  float end_threshold = 0.1f;  // L2 distance to the end latent that ends the motion; <= 0: never
  int max_latents = 0;         // latents per prompt before Next() reports kLimitReached; 0: none
  // Latents a part of a prompt may run while another part follows it (QueueParts): 4 s, as
  // long as a segment of the training data's multi-action clips. 0: until its end latent.
  int part_max_latents = 30;
  // Latents after an Append() whose guidance contrasts the new prompt with the previous one
  // (SamplingConfig::append_contrast_latents); 0: against the empty text, as always.
  int append_contrast_latents = 0;
  // Latents after an Append() that cannot end the motion (SamplingConfig::append_min_latents):
  // one that reaches the end latent is kept as motion. 0: the end latent ends it at once.
  int append_min_latents = 0;
  uint64_t seed = 0;          // seed of the stream's SeededNoise (when no NoiseSource is given)
  bool record_trace = false;  // fill MotionChunk::trace (diagnostics and parity tests)
};

enum class StreamStatus {
  kLatent,        // a latent was sampled; the chunk holds it and its frames
  kEnded,         // the sampled latent reached the end latent: the motion is complete
  kLimitReached,  // max_latents latents were generated for the current prompt
  kFailed,        // the model produced NaN or Inf: nothing was published; see error()
};

// The per-step values of the DDPM loop for one latent, each [steps, latent_dim], step s being
// model timestep steps-1-s (as the reference's traces).
struct SamplerTrace {
  std::vector<float> x;       // x_t given to the head
  std::vector<float> eps;     // guided noise prediction
  std::vector<float> sample;  // x_{t-1}
};

// What one Next() produced. Reused across calls: a caller that keeps one chunk avoids
// allocation.
struct MotionChunk {
  int64_t index = 0;              // latent index in the stream (0-based, over all prompts)
  std::vector<float> latent;      // [latent_dim]
  std::vector<float> frames;      // [frames_per_latent, frame_dim], de-normalised
  std::vector<float> conditions;  // [2, embed_dim]: transformer outputs, conditional then empty
                                  // text, that conditioned this latent
  float end_distance = 0.0f;      // L2 distance of the latent to the end latent
  SamplerTrace trace;             // filled only with StreamOptions::record_trace
};

// Wall-clock milliseconds of the last Next(), by stage. After a MotionGenerator::NextBatch
// that sampled several streams together, head_ms is the batched DDPM loop's time, the same for
// every stream of the batch.
struct StepTimings {
  double transformer_ms = 0.0;  // conditions (KV-cached transformer, both CFG branches)
  double head_ms = 0.0;         // the DDPM loop (diffusion head, all steps)
  double decode_ms = 0.0;       // streaming decode and de-normalisation
};

class MotionStream {
 public:
  virtual ~MotionStream() = default;
  MotionStream(const MotionStream&) = delete;
  MotionStream& operator=(const MotionStream&) = delete;

  // Begins a new motion from `prompt` (encoded by the generator's text encoder), continuing
  // from `context` latents ([k, latent_dim], e.g. a motion encoded with the TAE; empty for a
  // motion from rest). Throws what the text encoder throws (e.g. an unknown prompt) and
  // std::invalid_argument for a context of the wrong size.
  virtual void Start(const std::string& prompt, const std::vector<float>& context = {}) = 0;
  // As Start, with a text feature [text_dim] instead of a prompt. Throws std::invalid_argument
  // if it has the wrong size or a non-finite value.
  virtual void StartWithFeature(const std::vector<float>& feature,
                                const std::vector<float>& context = {}) = 0;
  // Changes the prompt and keeps the latents so far as context. Throws like Start. Allowed
  // after kEnded and kLimitReached (the motion goes on), not after kFailed.
  virtual void Append(const std::string& prompt) = 0;
  virtual void AppendWithFeature(const std::vector<float>& feature) = 0;
  // The parts that follow the current one, each a text feature [text_dim]: a prompt the text
  // encoder plans as several parts (TextEncoder::Plan: "walks forward, then turns left"). The
  // current part plays until it reaches the end latent, max_latents or part_max_latents; then
  // the next begins, as an Append() of it would, within the same Next(); only the last part's
  // end ends the motion. Start and Append of a prompt queue its plan's later parts themselves;
  // the *WithFeature forms clear the queue, so call this after them. Throws like
  // AppendWithFeature for a bad feature (the queue is then unchanged).
  virtual void QueueParts(const std::vector<std::vector<float>>& features) = 0;
  virtual size_t queued_parts() const = 0;  // parts still to play after the current one

  // Samples the next latent. On kLatent, `chunk` holds it and its frames. On the kEnded that
  // a sampled latent causes, `chunk` describes that end latent (latent, conditions, distance,
  // trace) with no frames: it is not part of the motion. Otherwise (kFailed included) `chunk`
  // is unchanged.
  // Once kEnded or kLimitReached, Next() keeps returning it until Append(); once kFailed,
  // until Start(). Throws std::logic_error before the first Start().
  virtual StreamStatus Next(MotionChunk* chunk) = 0;

  virtual const std::string& error() const = 0;   // why kFailed, else empty
  virtual int64_t latents_generated() const = 0;  // emitted since Start()
  virtual const StepTimings& last_timings() const = 0;

 protected:
  MotionStream() = default;
};

class MotionGenerator {
 public:
  virtual ~MotionGenerator() = default;
  virtual const ModelConfig& config() const = 0;
  virtual StreamOptions DefaultStreamOptions() const = 0;
  // A new stream. `noise` replaces the SeededNoise(options.seed) the stream uses by default
  // (e.g. ReplayNoise to reproduce a recorded run). Throws std::invalid_argument for bad options.
  virtual std::unique_ptr<MotionStream> NewStream(
      const StreamOptions& options, std::unique_ptr<NoiseSource> noise = nullptr) const = 0;

  // One Next() for each of several streams made by this generator: (*statuses)[i] is what
  // streams[i]->Next(chunks[i]) would return, and chunks[i] changes as Next() would change it.
  // Each stream keeps its own context, options (cfg_scale, temperature, limits) and noise
  // source, drawn in the order Next() draws it, so the results equal those of calling Next()
  // on each stream, up to float rounding. A stream that fails (kFailed: NaN or Inf) does not
  // affect the others. An implementation may run the streams' work as one batch through the
  // model (MotionStreamer batches the diffusion head's denoising steps of all the streams
  // that sample a latent); this default calls Next() on each stream in order.
  // `streams` and `chunks` have the same size, no null entries and no stream twice; the
  // streams are used from the calling thread only (other threads may run other streams,
  // or other NextBatch calls on disjoint streams, at the same time).
  // Throws std::invalid_argument for mismatched sizes, a null entry or a repeated stream
  // (before any stream is changed), and what Next() throws (std::logic_error for a stream not
  // started). MotionStreamer also throws std::invalid_argument for a stream made by another
  // generator, and makes all of its checks before any stream is changed. An exception from the
  // model itself (not a NaN) may leave some of the streams advanced.
  virtual void NextBatch(const std::vector<MotionStream*>& streams,
                         const std::vector<MotionChunk*>& chunks,
                         std::vector<StreamStatus>* statuses) const;

  // Frees what the generator keeps between calls only for speed (MotionStreamer: the batched
  // denoisers of NextBatch, whose buffers grow to the largest batch), e.g. when no stream runs.
  // Thread-safe, also while other threads generate; later calls rebuild what they need. The
  // default keeps nothing.
  virtual void ReleaseCaches() const {}
};

// The checks every NextBatch makes: sizes, null entries, repeated streams. Throws
// std::invalid_argument naming the first problem.
void CheckBatch(const std::vector<MotionStream*>& streams, const std::vector<MotionChunk*>& chunks);

}  // namespace kinema::model
