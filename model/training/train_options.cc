#include "model/training/train_options.h"

#include "model/model_config.h"

namespace kinema::model {
namespace {

void AddRealClipOptions(CLI::App& stage, RealClipMix& real, const std::string& share_default) {
  stage.add_option("--real-clip", real.clips, "real .npy [T, 272] clip (repeat)")
      ->check(CLI::ExistingFile);
  stage.add_option("--real-clip-fps", real.fps,
                   "frame rate of the real clips (default 60, as ../shared/data's)");
  stage.add_option("--real-train-fraction", real.train_fraction,
                   "the first this much of each real clip trains; the rest is held out "
                   "(default 0.6)");
  stage.add_option("--real-share", real.share,
                   "share of windows from the real clips (default " + share_default + ")");
  RealClipAugmentation& a = real.augmentation;
  stage
      .add_option("--real-speeds", a.speeds,
                  "playback speeds of the real clips' training parts, comma-separated "
                  "(default 1)")
      ->delimiter(',');
  stage.add_option("--real-posed-copies", a.posed_copies,
                   "copies of each, on a jittered body and posture (default 0)");
  stage.add_option("--real-joint-jitter", a.joint_jitter_deg,
                   "the copies' largest joint turn, degrees (default 8)");
  stage.add_option("--real-bone-jitter", a.bone_jitter,
                   "the copies' largest bone-length change, a fraction (default 0.05)");
}

void AddArSamplingOptions(CLI::App& ar, ArTrainingOptions& o) {
  ar.add_option("--context-share", o.context_share,
                "share of second-segment windows that start in the motion before, as context "
                "(default 0.5)");
  ar.add_option("--end-share", o.end_share,
                "share of windows on captions longer than --max-latents that end with them, "
                "with the end latent (default 0.5)");
  ar.add_option("--later-share", o.later_span_share,
                "share of sequences drawn from captions that follow other motion (default 0.3; "
                "0: uniform over all captions)");
  ar.add_option("--end-weight", o.end_weight,
                "weight of the loss on the end latent against a motion latent's (default 1, the "
                "published loss)");
  ar.add_option("--switch-weight", o.switch_weight,
                "weight of the loss on the first latents of a caption after context of other "
                "motion, where an appended prompt takes over (default 1, the published loss)");
  ar.add_option("--switch-latents", o.switch_latents,
                "how many latents after the switch --switch-weight weighs (default 4)");
}

}  // namespace

void AddStageOptions(CLI::App& stage, StageOptions& o) {
  stage.add_option("--dataset", o.dataset, "data set folder (kinema_dataset generate)")->required();
  stage.add_option("--config", o.config, "model config with the sizes")
      ->required()
      ->check(CLI::ExistingFile);
  stage.add_option("--work", o.work, "work folder (checkpoints, latents, the model)")->required();
  stage.add_option("--threads", o.threads, "LibTorch threads (default 2)")
      ->check(CLI::Range(1, 256));
  stage.add_option("--seed", o.seed, "seed (default 1)");
  stage.add_option("--max-clips", o.max_clips, "use only the first N clips of each split (0: all)");
  stage.add_option("--stop-at", o.stop_at,
                   "stop (checkpointed) after this iteration; resume later");
}

void AddTaeOptions(CLI::App& tae, TaeTrainingOptions& o) {
  AddRealClipOptions(tae, o.real, "0: give it with --real-clip");
  tae.add_option("--iterations", o.iterations, "AdamW steps (default 20000)");
  tae.add_option("--batch", o.batch, "windows per step (default 64)");
  tae.add_option("--window", o.window, "frames per window (default 64)");
  tae.add_option("--lr", o.learning_rate, "peak learning rate (default 2e-4)");
  tae.add_option("--warmup", o.warmup, "warm-up iterations (default 1000)");
  tae.add_option("--checkpoint-every", o.checkpoint_every, "iterations (default 1000)");
  tae.add_option("--log-every", o.log_every, "iterations (default 50)");
}

void AddLatentsOptions(CLI::App& latents, ExtractLatentsOptions& o) {
  latents.add_flag_function(
      "--float32", [&o](int64_t) { o.float16_encoder = false; },
      "encode with the float32 TAE, for a model exported with ar --float32 (default: its "
      "matrices rounded to float16, as the model ships them)");
}

void AddArOptions(CLI::App& ar, ArTrainingOptions& o) {
  ar.add_option("--iterations", o.iterations, "AdamW steps (default 20000)");
  ar.add_option("--batch", o.batch, "sequences per step (default 64)");
  ar.add_option("--max-latents", o.max_latents, "latents per sequence (0: block size - 1)");
  ar.add_option("--head-repeat", o.head_repeat, "diffusion head batch repeats (default 4)");
  ar.add_option("--lr", o.learning_rate, "peak learning rate (default 1e-4)");
  ar.add_option("--warmup", o.warmup, "warm-up iterations (0: a tenth of the run)");
  ar.add_option("--two-forward", o.two_forward_max, "final Two-Forward share (default 0.5)");
  AddArSamplingOptions(ar, o);
  ar.add_option("--text-encoder", o.text_encoder_file, "hashing encoder parameters file");
  ar.add_flag_function(
      "--float32", [&o](int64_t) { o.float16_export = false; },
      "write the model's matrices in float32, not 16");
  ar.add_option("--checkpoint-every", o.checkpoint_every, "iterations (default 500)");
  ar.add_option("--log-every", o.log_every, "iterations (default 10)");
}

void AddDecoderOptions(CLI::App& decoder, DecoderTuningOptions& o) {
  AddRealClipOptions(decoder, o.real, "0.25");
  decoder.add_option("--iterations", o.iterations, "AdamW steps (default 1000)");
  decoder.add_option("--batch", o.batch, "windows per step (default 64)");
  decoder.add_option("--window", o.window, "frames per window (default 64)");
  decoder.add_option("--lr", o.learning_rate, "peak learning rate (default 1e-4)");
  decoder.add_option("--warmup", o.warmup, "warm-up iterations (default 100)");
  decoder.add_option("--checkpoint-every", o.checkpoint_every, "iterations (default 250)");
  decoder.add_option("--log-every", o.log_every, "iterations (default 50)");
  decoder.add_option("--root-weight", o.root_weight, "weight of the root term (lambda, default 7)")
      ->check(CLI::PositiveNumber);
  decoder.add_option("--encoder-anchor", o.encoder_anchor,
                     "train the encoder too, held to its latents of the data set and the end "
                     "latent with this weight (default 0: frozen)");
  decoder.add_option("--position-weight", o.position_weight,
                     "weight of a term on the joint positions relative to the pelvis with the "
                     "heading integrated over each window (default 0: none)");
  decoder.add_option("--path-weight", o.path_weight,
                     "weight of a term on the root's ground path over each window (default 0: "
                     "none)");
}

TaeTrainingOptions ApplyTo(const StageOptions& s, TaeTrainingOptions o) {
  o.dataset = s.dataset, o.work = s.work, o.tae = LoadModelBundle(s.config).config.tae;
  o.seed = s.seed, o.real.augmentation.seed = s.seed;
  o.threads = s.threads, o.max_clips = s.max_clips, o.stop_at = s.stop_at;
  return o;
}

ExtractLatentsOptions ApplyTo(const StageOptions& s, ExtractLatentsOptions o) {
  o.dataset = s.dataset, o.work = s.work, o.tae = LoadModelBundle(s.config).config.tae;
  o.seed = s.seed, o.threads = s.threads, o.max_clips = s.max_clips;
  return o;
}

ArTrainingOptions ApplyTo(const StageOptions& s, ArTrainingOptions o) {
  o.dataset = s.dataset, o.work = s.work, o.model = LoadModelBundle(s.config).config;
  o.seed = s.seed, o.threads = s.threads, o.max_clips = s.max_clips, o.stop_at = s.stop_at;
  return o;
}

DecoderTuningOptions ApplyTo(const StageOptions& s, DecoderTuningOptions o) {
  o.dataset = s.dataset, o.work = s.work, o.tae = LoadModelBundle(s.config).config.tae;
  o.seed = s.seed, o.threads = s.threads, o.max_clips = s.max_clips;
  o.real.augmentation.seed = s.seed;
  return o;
}

}  // namespace kinema::model
