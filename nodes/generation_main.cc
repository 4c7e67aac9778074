// kinema_generation: the generation node. Serves MotionCommands on motion/command and publishes
// SmplFrames on motion/smpl (see model/generation_node.h and model/README.md).
//
//   kinema_generation [--config node.yaml] [--set key=value]... [--model model.yaml]
//                     [--pacing realtime|batch] [--threads N] [--print-config]
//   kinema_generation --write-random-model DIR   (a small model with random weights, to try the
//                                                 pipeline; it moves, but not as asked)
//
// Exit status: 0 after SIGINT/SIGTERM, 1 when the model or an endpoint cannot be set up, 2 on a
// bad command line or configuration.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <string>

#include "model/generation_node.h"
#include "model/motionstreamer.h"
#include "model/random_model.h"

namespace {

// The sizes of the model --write-random-model writes (those of the parity fixtures).
kinema::model::ModelConfig SmallRandomConfig() {
  kinema::model::ModelConfig c;
  c.name = "random-small";
  c.tae.width = 64;
  c.transformer.layers = 2;
  c.transformer.heads = 4;
  c.transformer.embed_dim = 64;
  c.transformer.mlp_hidden = 256;
  c.head.width = 96;
  c.head.blocks = 3;
  return c;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace kinema;  // NOLINT: a main
  CLI::App app("The generation node: text prompts in, SMPL frames out, streamed at 30 fps.");
  msgs::CommonOptions common;
  msgs::AddCommonOptions(app, &common);
  std::string model_path, pacing, random_dir;
  int threads = -1;
  bool print_config = false;
  app.add_option("--model", model_path,
                 "model config file (default: node.model, else the shipped default model)");
  app.add_option("--pacing", pacing, "realtime (30 fps) or batch (as fast as generated)")
      ->check(CLI::IsMember({"realtime", "batch"}));
  app.add_option("--threads", threads, "LibTorch intra-op threads (0 = all cores)")
      ->check(CLI::NonNegativeNumber);
  app.add_flag("--print-config", print_config, "print the effective configuration and exit");
  app.add_option("--write-random-model", random_dir,
                 "write a small model with random weights to DIR and exit");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }

  if (!random_dir.empty()) {
    try {
      model::RandomModelOptions options;
      // launch/run.sh's default prompts among them.
      options.prompts = {"a person walks forward", "a person turns left",
                         "a person waves",         "a person turns left and waves",
                         "a person stands still",  "a person jumps"};
      options.feature_std = 0.05f;
      const std::string path = model::WriteRandomModel(SmallRandomConfig(), random_dir, options);
      std::printf("wrote %s (prompts:", path.c_str());
      for (const std::string& p : options.prompts) std::printf(" '%s'", p.c_str());
      std::printf(")\n");
      return 0;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "kinema_generation: error: %s\n", e.what());
      return 1;
    }
  }

  model::GenerationNodeConfig config;
  std::shared_ptr<spdlog::logger> logger;
  try {
    const msgs::Config file = msgs::Config::Load(common.config_path, common.overrides);
    const std::string source = common.config_path.empty() ? "configuration" : common.config_path;
    config = model::ParseGenerationNodeConfig(file, source);
    if (!model_path.empty()) config.model = model_path;
    if (!pacing.empty()) config.generation.pacing = model::ParsePacing(pacing);
    if (threads >= 0) config.threads = threads;
    if (config.model.empty()) config.model = KINEMA_DEFAULT_MODEL_CONFIG;
    if (print_config) {
      std::printf("%s\nmodel: %s\n", file.Dump().c_str(), config.model.c_str());
      return 0;
    }
    logger = msgs::MakeLogger("generation", common.log_level);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "kinema_generation: error: %s\n", e.what());
    return 2;
  }

  try {
    msgs::ShutdownSignal shutdown;  // first: threads created later inherit the blocked signals
    if (!std::filesystem::exists(config.model)) {
      throw std::runtime_error(
          "no model config at " + config.model +
          (config.model == KINEMA_DEFAULT_MODEL_CONFIG
               ? " (the default model is not installed); pass --model FILE, or write a random "
                 "one with --write-random-model DIR to try the pipeline"
               : ""));
    }
    logger->info("loading {}", config.model);
    const auto start = std::chrono::steady_clock::now();
    const std::unique_ptr<model::MotionStreamer> streamer =
        model::MotionStreamer::Load(model::LoadModelBundle(config.model), {config.threads});
    logger->info("model '{}' loaded in {:.2f} s; text encoder: {}", streamer->config().name,
                 std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(),
                 streamer->text_encoder().name());
    model::GenerationService service(*streamer, streamer->text_encoder(), config.generation);
    zmq::context_t context(1);
    return model::RunGenerationNode(context, service, config, logger, shutdown);
  } catch (const std::exception& e) {
    if (logger) logger->error("{}", e.what());
    std::fprintf(stderr, "kinema_generation: error: %s\n", e.what());
    return 1;
  }
}
