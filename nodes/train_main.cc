// kinema_train: trains the project's own MotionStreamer on CPU (model/training/tae_training.h,
// ar_training.h).
//   kinema_train tae     --dataset D --config C --work W [--real-clip F --real-share S]...
//                        the Causal TAE (resumes if W/tae has one), optionally with real clips
//   kinema_train latents --dataset D --config C --work W   encodes the data set, the end latent
//   kinema_train ar      --dataset D --config C --work W   the AR model; writes W/model/model.yaml
//   kinema_train decoder --dataset D --config C --work W [--real-clip F]...   tunes the decoder
//   of W/model with the encoder frozen (or anchored: --encoder-anchor), on the data set plus
//   the first part of real clips (and its variants: --real-speeds, --real-posed-copies)
// Sizes come from the model config C (e.g. assets/configs/kinema_default.yaml). Exit status 0 on
// success, 1 on failure (message on stderr), 2 on a bad command line.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <string>

#include "model/training/ar_training.h"
#include "model/training/progress.h"
#include "model/training/tae_training.h"

int main(int argc, char** argv) {
  using namespace kinema::model;
  CLI::App app("Train the project's own MotionStreamer (TAE, latents, AR) on CPU.");
  app.require_subcommand(1);
  app.footer("Exit status: 0 success, 1 failure, 2 bad command line. Progress on stderr.");
  std::string dataset, config_path, work;
  int threads = 2;
  uint64_t seed = 1;
  int64_t max_clips = 0, stop_at = 0;
  TaeTrainingOptions tae;
  ArTrainingOptions ar;
  DecoderTuningOptions decoder;
  const auto common = [&](CLI::App* sub) {
    sub->add_option("--dataset", dataset, "data set folder (kinema_dataset generate)")->required();
    sub->add_option("--config", config_path, "model config with the sizes")
        ->required()
        ->check(CLI::ExistingFile);
    sub->add_option("--work", work, "work folder (checkpoints, latents, the model)")->required();
    sub->add_option("--threads", threads, "LibTorch threads (default 2)")
        ->check(CLI::Range(1, 256));
    sub->add_option("--seed", seed, "seed (default 1)");
    sub->add_option("--max-clips", max_clips, "use only the first N clips of each split (0: all)");
    sub->add_option("--stop-at", stop_at, "stop (checkpointed) after this iteration; resume later");
  };
  const auto real_clip_options = [](CLI::App* sub, RealClipMix* real, const char* share) {
    sub->add_option("--real-clip", real->clips, "real .npy [T, 272] clip (repeat)")
        ->check(CLI::ExistingFile);
    sub->add_option("--real-clip-fps", real->fps,
                    "frame rate of the real clips (default 60, as ../shared/data's)");
    sub->add_option("--real-train-fraction", real->train_fraction,
                    "the first this much of each real clip trains; the rest is held out "
                    "(default 0.6)");
    sub->add_option("--real-share", real->share,
                    std::string("share of windows from the real clips (default ") + share + ")");
    RealClipAugmentation& a = real->augmentation;
    sub->add_option("--real-speeds", a.speeds,
                    "playback speeds of the real clips' training parts, comma-separated "
                    "(default 1)")
        ->delimiter(',');
    sub->add_option("--real-posed-copies", a.posed_copies,
                    "copies of each, on a jittered body and posture (default 0)");
    sub->add_option("--real-joint-jitter", a.joint_jitter_deg,
                    "the copies' largest joint turn, degrees (default 8)");
    sub->add_option("--real-bone-jitter", a.bone_jitter,
                    "the copies' largest bone-length change, a fraction (default 0.05)");
  };
  CLI::App* tae_cmd = app.add_subcommand("tae", "train the Causal TAE");
  common(tae_cmd);
  real_clip_options(tae_cmd, &tae.real, "0: give it with --real-clip");
  tae_cmd->add_option("--iterations", tae.iterations, "AdamW steps (default 20000)");
  tae_cmd->add_option("--batch", tae.batch, "windows per step (default 64)");
  tae_cmd->add_option("--window", tae.window, "frames per window (default 64)");
  tae_cmd->add_option("--lr", tae.learning_rate, "peak learning rate (default 2e-4)");
  tae_cmd->add_option("--warmup", tae.warmup, "warm-up iterations (default 1000)");
  tae_cmd->add_option("--checkpoint-every", tae.checkpoint_every, "iterations (default 1000)");
  tae_cmd->add_option("--log-every", tae.log_every, "iterations (default 50)");
  CLI::App* latents_cmd = app.add_subcommand("latents", "encode the data set with the trained TAE");
  common(latents_cmd);
  bool float32_encoder = false;
  latents_cmd->add_flag("--float32", float32_encoder,
                        "encode with the float32 TAE, for a model exported with ar --float32 "
                        "(default: its matrices rounded to float16, as the model ships them)");
  CLI::App* ar_cmd = app.add_subcommand("ar", "train the AR model and write WORK/model");
  common(ar_cmd);
  ar_cmd->add_option("--iterations", ar.iterations, "AdamW steps (default 20000)");
  ar_cmd->add_option("--batch", ar.batch, "sequences per step (default 64)");
  ar_cmd->add_option("--max-latents", ar.max_latents, "latents per sequence (0: block size - 1)");
  ar_cmd->add_option("--head-repeat", ar.head_repeat, "diffusion head batch repeats (default 4)");
  ar_cmd->add_option("--lr", ar.learning_rate, "peak learning rate (default 1e-4)");
  ar_cmd->add_option("--warmup", ar.warmup, "warm-up iterations (0: a tenth of the run)");
  ar_cmd->add_option("--two-forward", ar.two_forward_max, "final Two-Forward share (default 0.5)");
  ar_cmd->add_option("--context-share", ar.context_share,
                     "share of second-segment windows that start in the motion before, as "
                     "context (default 0.5)");
  ar_cmd->add_option("--end-share", ar.end_share,
                     "share of windows on captions longer than --max-latents that end with "
                     "them, with the end latent (default 0.5)");
  ar_cmd->add_option("--later-share", ar.later_span_share,
                     "share of sequences drawn from captions that follow other motion (default "
                     "0.3; 0: uniform over all captions)");
  ar_cmd->add_option("--end-weight", ar.end_weight,
                     "weight of the loss on the end latent against a motion latent's (default 1, "
                     "the published loss)");
  ar_cmd->add_option("--switch-weight", ar.switch_weight,
                     "weight of the loss on the first latents of a caption after context of "
                     "other motion, where an appended prompt takes over (default 1, the "
                     "published loss)");
  ar_cmd->add_option("--switch-latents", ar.switch_latents,
                     "how many latents after the switch --switch-weight weighs (default 4)");
  ar_cmd->add_option("--text-encoder", ar.text_encoder_file, "hashing encoder parameters file");
  bool float32_export = false;
  ar_cmd->add_flag("--float32", float32_export, "write the model's matrices in float32, not 16");
  ar_cmd->add_option("--checkpoint-every", ar.checkpoint_every, "iterations (default 500)");
  ar_cmd->add_option("--log-every", ar.log_every, "iterations (default 10)");
  CLI::App* decoder_cmd = app.add_subcommand(
      "decoder",
      "tune the trained model's decoder (encoder frozen) on the data set and real clips");
  common(decoder_cmd);
  real_clip_options(decoder_cmd, &decoder.real, "0.25");
  decoder_cmd->add_option("--iterations", decoder.iterations, "AdamW steps (default 1000)");
  decoder_cmd->add_option("--batch", decoder.batch, "windows per step (default 64)");
  decoder_cmd->add_option("--window", decoder.window, "frames per window (default 64)");
  decoder_cmd->add_option("--lr", decoder.learning_rate, "peak learning rate (default 1e-4)");
  decoder_cmd->add_option("--warmup", decoder.warmup, "warm-up iterations (default 100)");
  decoder_cmd->add_option("--checkpoint-every", decoder.checkpoint_every,
                          "iterations (default 250)");
  decoder_cmd->add_option("--log-every", decoder.log_every, "iterations (default 50)");
  decoder_cmd
      ->add_option("--root-weight", decoder.root_weight,
                   "weight of the root term (lambda, default 7)")
      ->check(CLI::PositiveNumber);
  decoder_cmd->add_option("--encoder-anchor", decoder.encoder_anchor,
                          "train the encoder too, held to its latents of the data set and the "
                          "end latent with this weight (default 0: frozen)");
  decoder_cmd->add_option("--position-weight", decoder.position_weight,
                          "weight of a term on the joint positions relative to the pelvis with "
                          "the heading integrated over each window (default 0: none)");
  decoder_cmd->add_option("--path-weight", decoder.path_weight,
                          "weight of a term on the root's ground path over each window "
                          "(default 0: none)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  try {
    const ModelConfig config = LoadModelBundle(config_path).config;
    if (tae_cmd->parsed()) {
      tae.dataset = dataset, tae.work = work, tae.tae = config.tae, tae.seed = seed;
      tae.real.augmentation.seed = seed;
      tae.threads = threads, tae.max_clips = max_clips, tae.stop_at = stop_at;
      const TrainingResult r = TrainTae(tae, PrintProgress());
      std::printf("TAE: %lld iterations, checkpoint in %s\n", static_cast<long long>(r.iterations),
                  r.output.c_str());
    } else if (latents_cmd->parsed()) {
      ExtractLatentsOptions o;
      o.dataset = dataset, o.work = work, o.tae = config.tae, o.seed = seed;
      o.threads = threads, o.max_clips = max_clips, o.float16_encoder = !float32_encoder;
      std::printf("latents: %lld clips encoded into %s/latents\n",
                  static_cast<long long>(ExtractLatents(o)), work.c_str());
    } else if (decoder_cmd->parsed()) {
      decoder.dataset = dataset, decoder.work = work, decoder.tae = config.tae;
      decoder.seed = seed, decoder.threads = threads, decoder.max_clips = max_clips;
      decoder.real.augmentation.seed = seed;
      const TrainingResult r = TuneDecoder(decoder, PrintProgress());
      std::printf("decoder: %lld iterations; written into %s\n",
                  static_cast<long long>(r.iterations), r.output.c_str());
      if (const auto shift = r.losses.find("end_latent_shift"); shift != r.losses.end()) {
        std::printf("encoder tuned too: the end latent moved by %.4g (written to the model)\n",
                    shift->second);
      }
    } else {
      ar.dataset = dataset, ar.work = work, ar.model = config, ar.seed = seed;
      ar.threads = threads, ar.max_clips = max_clips, ar.stop_at = stop_at;
      ar.float16_export = !float32_export;
      const TrainingResult r = TrainAr(ar, PrintProgress());
      std::printf("AR: %lld iterations; the model is %s\n", static_cast<long long>(r.iterations),
                  r.output.c_str());
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "kinema_train: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
