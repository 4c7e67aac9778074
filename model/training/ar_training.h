// Training the project's own MotionStreamer on CPU, the AR stage: the transformer and the
// diffusion head on the latents model/training/tae_training.h extracted, in LibTorch. Reads
// WORK/latents, checkpoints in WORK/ar and writes the model folder WORK/model (the layout is in
// tae_training.h).
//
// AR loss (../shared/MODEL_SPEC.md "Training", as the published code computes it): MSE between
// the diffusion head's predicted noise and the true noise at a uniformly random step, for each
// target latent (the clip's next latent, then the end latent), the head batch repeated
// head_repeat times with fresh steps and noise; with end_weight or switch_weight != 1 the
// weighted mean over the targets, the end latent's weighing end_weight and the first
// switch_latents after context latents switch_weight.
//
// Resuming and errors are as for the TAE (tae_training.h).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "model/checkpoint/state_dict.h"
#include "model/float_array.h"
#include "model/model_config.h"
#include "model/training/progress.h"

namespace kinema::model {

struct ArTrainingOptions {
  std::string dataset;            // for the captions and the split
  std::string work;               // reads WORK/latents, writes WORK/ar and WORK/model
  ModelConfig model;              // all sizes (tae must match the extracted latents')
  std::string text_encoder_file;  // hashing encoder parameters; empty: the built-in defaults
  int64_t iterations = 20000;
  int batch = 64;       // sequences per step
  int max_latents = 0;  // latents per training sequence (a random window of longer clips);
                        // 0: block_size - 1
  int head_repeat = 4;  // the head's batch, repeated with fresh steps and noise
  double learning_rate = 1e-4;
  double weight_decay = 0.0;
  int warmup = 0;                // iterations of warm-up; 0: iterations / 10
  double text_dropout = 0.1;     // share of captions replaced by the empty text
  double two_forward_max = 0.5;  // replaced share of input latents at the end of training
  // Share of the windows on a caption that starts after another (the second segment of a
  // two-segment clip) that begin inside the earlier segment: those latents are context only
  // (no loss), as in a stream where a prompt is appended after other motion.
  double context_share = 0.5;
  // Share of the windows on a caption longer than max_latents that end where it ends, with the
  // end latent: without them the model hardly learns to stop long motions.
  double end_share = 0.5;
  // Share of the sequences drawn from captions that follow other motion (the second segments of
  // two-segment clips, about a tenth of the captions); the others are drawn uniformly from all
  // captions. What a stream does after an appended prompt is learnt from these alone.
  double later_span_share = 0.3;
  // Weight of the loss on the end latent against a motion latent's (1: the published loss). A
  // model that rarely samples the end latent runs motions on past where they end; a weight w
  // multiplies the odds it learns for the end where it cannot tell whether the motion ends.
  double end_weight = 1.0;
  // Weight of the loss on the first switch_latents targets of a caption that follows context
  // latents of other motion (1: the published loss). There the context alone says "the motion
  // before goes on, or ends"; only the new text says what starts, and with the published loss
  // the model learns to half-ignore it, so a stream carries on or stops after an appended
  // prompt.
  double switch_weight = 1.0;
  int switch_latents = 4;
  uint64_t seed = 1;
  int threads = 2;
  int64_t checkpoint_every = 500;
  int64_t log_every = 10;
  int64_t max_clips = 0;
  bool float16_export = true;  // matrices of WORK/model/model.safetensors in float16 (half the
                               // size to ship; the loader converts; vectors stay float32)
  int64_t stop_at = 0;  // as TaeTrainingOptions::stop_at; the model folder is written only at
                        // the end of training
};

// Trains (or resumes) the AR model and writes the model folder WORK/model.
TrainingResult TrainAr(const ArTrainingOptions& options, const ProgressCallback& progress = {});
// The differentiable training model's forward passes on plain arrays (tests compare them with
// MotionStreamer::TransformerForward and HeadForward on the same weights). `weights` holds the
// AR keys (MotionStreamer::ExpectedTransformerWeights). Shapes as those two functions'.
FloatArray TrainingTransformerForward(const ModelConfig& config, const StateDict& weights,
                                      const FloatArray& text, const FloatArray& latents);
FloatArray TrainingHeadForward(const ModelConfig& config, const StateDict& weights,
                               const FloatArray& x, const std::vector<int64_t>& t,
                               const FloatArray& c);

}  // namespace kinema::model
