// Training the project's own MotionStreamer on CPU, first stages: the Causal TAE, latent
// extraction, and the decoder tuning on real clips, in LibTorch with the inference modules' code.
// The AR stage is model/training/ar_training.h.
//
// The stages share one work folder:
//   WORK/tae/        checkpoint (weights.safetensors, optimizer.safetensors, state.json)
//   WORK/latents/    <id>.npy [n, latent_dim] sampled z of every clip, end_latent.npy [1, latent],
//                    mean.npy, std.npy (copied from the data set), tae.safetensors
//   WORK/ar/         checkpoint, as WORK/tae/ (model/training/ar_training.h)
//   WORK/model/      the trained model folder: model.yaml, model.safetensors, mean.npy, std.npy,
//                    end_latent.npy, text_encoder.json (MotionStreamer::Load and
//                    kinema_generation --model read it)
//   WORK/decoder/    checkpoint of the decoder tuning
//
// TAE loss (../shared/MODEL_SPEC.md "Training", as the published code computes it): sum over all
// elements of the Gaussian NLL with the per-batch optimal sigma (RMS error, log sigma
// soft-clipped below at -6), plus root_weight x the same over the 8 root dims, plus
// KL(q || N(0, I)) summed over latent dims and time and averaged over the batch.
//
// Resuming: a checkpoint holds the weights, the AdamW moments and the iteration. All randomness
// of iteration i is derived from (seed, i), so a resumed run computes exactly the losses and
// weights of an uninterrupted one (same thread count). Options that change the computation must
// match the checkpoint's; a mismatch is an error naming the option.
//
// Errors are std::runtime_error (or std::invalid_argument for bad options) with a message that
// names the file or option: a missing data set, a bad split file, a non-finite loss (the
// iteration is named; the last checkpoint stays intact).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "model/float_array.h"
#include "model/model_config.h"
#include "model/training/progress.h"
#include "model/training/real_clip_variants.h"

namespace kinema::model {

// Real clips mixed into the training windows of the TAE or of the decoder tuning: the procedural
// data set lacks real poses (crouches, hops). The first train_fraction of each clip trains; the
// rest is held out (kinema_evaluate --real-clip-from measures the TAE there).
struct RealClipMix {
  std::vector<std::string> clips;  // .npy [T, 272] de-normalised features
  double fps = 60.0;               // their frame rate (resampled to 30)
  double train_fraction = 0.6;
  double share = 0.0;  // share of the windows drawn from the real clips
  // Variants of each clip's training part (model/training/training_data.h, RealClipVariants): one
  // real clip's few hundred frames are otherwise learnt by heart, and poses outside them decode no
  // better than before.
  RealClipAugmentation augmentation;
};

struct TaeTrainingOptions {
  std::string dataset;  // data set folder (model/dataset/dataset_writer.h layout)
  std::string work;     // work folder (see the file comment)
  TaeConfig tae;        // sizes
  int64_t iterations = 20000;
  int batch = 64;   // windows per step
  int window = 64;  // frames per window (a multiple of frames_per_latent)
  double learning_rate = 2e-4;
  double weight_decay = 0.0;
  int warmup = 1000;         // iterations of linear learning-rate warm-up
  double root_weight = 7.0;  // lambda of the root term
  uint64_t seed = 1;
  int threads = 2;                  // LibTorch intra-op threads
  int64_t checkpoint_every = 1000;  // iterations; the last one is always saved
  int64_t log_every = 50;
  int64_t max_clips = 0;  // use at most this many training clips (0: all), for tests
  int64_t stop_at = 0;    // stop this run after this iteration (checkpointed; 0: at iterations):
                          // a long run in parts, or a test of resuming
  // Real clips among the windows (none by default). Their poses then shape the encoder too, and
  // so the latents the AR model learns, which the decoder tuning alone cannot change.
  RealClipMix real;
};

struct ExtractLatentsOptions {
  std::string dataset;
  std::string work;  // reads WORK/tae, writes WORK/latents
  TaeConfig tae;
  uint64_t seed = 1;  // of the sampled z
  int threads = 2;
  int64_t max_clips = 0;
  // Encode with the TAE's matrices rounded to float16, as kinema_train ar's default export ships
  // them, so that the AR model learns the latents the shipped encoder gives (and the end latent
  // it computes). false: the float32 checkpoint's, for a model exported in float32.
  bool float16_encoder = true;
};

// Fine-tuning the decoder of a trained model with its encoder frozen, on the training clips
// plus the first part of real clips: the procedural data set lacks real poses (crouches, hops),
// which the decoder then learns, while every latent the encoder gives — those the AR model was
// trained on, and the end latent — stays what it was, so the AR stage needs no re-training.
// Reads WORK/model/model.safetensors (written by TrainAr), checkpoints in WORK/decoder, and at
// the end writes the tuned tae.decoder.* and tae.decode_proj.* entries back into it, each in
// the precision it was stored in. Loss: the TAE's (without its KL term, which the frozen
// encoder fixes). With encoder_anchor > 0 the encoder trains too (see there).
struct DecoderTuningOptions {
  std::string dataset;                        // the training clips (train split) and statistics
  std::string work;                           // WORK/model, WORK/decoder
  TaeConfig tae;                              // sizes
  RealClipMix real{{}, 60.0, 0.6, 0.25, {}};  // the real clips and their share of the windows
  int64_t iterations = 1000;
  int batch = 64;
  int window = 64;
  double learning_rate = 1e-4;
  int warmup = 100;
  double root_weight = 7.0;
  uint64_t seed = 1;
  int threads = 2;
  int64_t checkpoint_every = 250;
  int64_t log_every = 50;
  int64_t max_clips = 0;
  // 0: the encoder stays frozen. > 0: it trains too, with this weight on how far its latents of
  // the procedural windows and of the mean pose (the end latent) move from the encoder's before
  // (squared change of mu and log-variance, summed), so that the latents the AR model learnt
  // still decode as they did while the real poses get latents of their own. The end latent it
  // gives after tuning is written to the model folder.
  double encoder_anchor = 0.0;
  // > 0: a third term with this weight, the optimal-sigma NLL of the joint positions relative
  // to the pelvis with the heading integrated over the window (PelvisRelativeWorldPositions,
  // metres), which is what the evaluation's root-aligned MPJPE measures over a whole clip.
  double position_weight = 0.0;
  // > 0: a term with this weight on the root's ground path over the window
  // (RootPathFromFirstFrame, metres, optimal-sigma NLL), which the global MPJPE measures.
  double path_weight = 0.0;
};

// Trains (or resumes, if WORK/tae holds a checkpoint) the TAE up to options.iterations.
TrainingResult TrainTae(const TaeTrainingOptions& options, const ProgressCallback& progress = {});
// Encodes every clip of every split with the trained TAE and writes WORK/latents.
// Returns the number of clips encoded.
int64_t ExtractLatents(const ExtractLatentsOptions& options);
// Tunes (or resumes tuning) the decoder of WORK/model (DecoderTuningOptions).
TrainingResult TuneDecoder(const DecoderTuningOptions& options,
                           const ProgressCallback& progress = {});

// The TAE loss terms of one batch, as TrainTae computes them: `target` and `prediction`
// [B, T, frame_dim] (normalised), `mu` and `logvar` [B, T', latent_dim].
struct TaeLossTerms {
  double reconstruction = 0.0;  // NLL sum over every element
  double root = 0.0;            // NLL sum over the 8 root dims (unweighted)
  double kl = 0.0;              // summed over latent dims and time, mean over the batch
  double total = 0.0;           // reconstruction + root_weight * root + kl
};
TaeLossTerms ComputeTaeLoss(const FloatArray& target, const FloatArray& prediction,
                            const FloatArray& mu, const FloatArray& logvar, double root_weight);

// Joint positions [T, 22, 3] (metres) relative to the pelvis, in the world frame of the first
// of the de-normalised features [T, frame_dim]: each frame's heading-free positions turned by
// the heading changes integrated from frame 1 on (route A of the 272 representation, without
// the root's path). For a whole clip these are its global positions minus the pelvis. Throws
// std::invalid_argument unless features is [T >= 1, >= 74].
FloatArray PelvisRelativeWorldPositions(const FloatArray& features);
// The root's ground path [T, 2] (x, z metres) in the same frame: each frame's velocity turned by
// the heading of the frame before, summed from frame 1 on (route A, step 2). For a whole clip
// it is the root's global x/z. Throws as PelvisRelativeWorldPositions.
FloatArray RootPathFromFirstFrame(const FloatArray& features);

}  // namespace kinema::model
