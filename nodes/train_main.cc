// kinema_train: trains the project's own MotionStreamer on CPU (model/training/tae_training.h,
// ar_training.h), stage by stage in one work folder; launch/train_default_model.sh runs them.
//   kinema_train tae     --dataset D --config C --work W [--real-clip F --real-share S]...
//   kinema_train latents --dataset D --config C --work W   encodes the data set, the end latent
//   kinema_train ar      --dataset D --config C --work W   the AR model; writes W/model/model.yaml
//   kinema_train decoder --dataset D --config C --work W [--real-clip F]...   tunes the decoder
// Sizes come from the model config C (e.g. assets/configs/kinema_default.yaml).
#include <cstdio>

#include "model/training/train_options.h"
#include "msgs/runtime/program.h"

int main(int argc, char** argv) {
  using namespace kinema::model;  // NOLINT: a main
  CLI::App app("Train the project's own MotionStreamer (TAE, latents, AR) on CPU.");
  app.require_subcommand(1);
  app.footer(
      "Exit status: 0 success, 1 failure, 2 bad command line or model config. Progress on stderr.");
  StageOptions stage;
  TaeTrainingOptions tae;
  ExtractLatentsOptions latents;
  ArTrainingOptions ar;
  DecoderTuningOptions decoder;
  CLI::App* tae_cmd = app.add_subcommand("tae", "train the Causal TAE");
  CLI::App* latents_cmd = app.add_subcommand("latents", "encode the data set with the trained TAE");
  CLI::App* ar_cmd = app.add_subcommand("ar", "train the AR model and write WORK/model");
  CLI::App* decoder_cmd = app.add_subcommand(
      "decoder",
      "tune the trained model's decoder (encoder frozen) on the data set and real clips");
  for (CLI::App* cmd : {tae_cmd, latents_cmd, ar_cmd, decoder_cmd}) AddStageOptions(*cmd, stage);
  AddTaeOptions(*tae_cmd, tae);
  AddLatentsOptions(*latents_cmd, latents);
  AddArOptions(*ar_cmd, ar);
  AddDecoderOptions(*decoder_cmd, decoder);
  return kinema::msgs::RunProgram("kinema_train", app, argc, argv, [&] {
    if (tae_cmd->parsed()) {
      const TrainingResult r = TrainTae(ApplyTo(stage, tae), PrintProgress());
      std::printf("TAE: %lld iterations, checkpoint in %s\n", static_cast<long long>(r.iterations),
                  r.output.c_str());
    } else if (latents_cmd->parsed()) {
      std::printf("latents: %lld clips encoded into %s/latents\n",
                  static_cast<long long>(ExtractLatents(ApplyTo(stage, latents))),
                  stage.work.c_str());
    } else if (decoder_cmd->parsed()) {
      const TrainingResult r = TuneDecoder(ApplyTo(stage, decoder), PrintProgress());
      std::printf("decoder: %lld iterations; written into %s\n",
                  static_cast<long long>(r.iterations), r.output.c_str());
      if (const auto shift = r.losses.find("end_latent_shift"); shift != r.losses.end()) {
        std::printf("encoder tuned too: the end latent moved by %.4g (written to the model)\n",
                    shift->second);
      }
    } else {
      const TrainingResult r = TrainAr(ApplyTo(stage, ar), PrintProgress());
      std::printf("AR: %lld iterations; the model is %s\n", static_cast<long long>(r.iterations),
                  r.output.c_str());
    }
    return 0;
  });
}
