// kinema_generation: the generation node. Serves MotionCommands on motion/command and publishes
// SmplFrames on motion/smpl (model/generation/generation_node.h, model/README.md).
//   kinema_generation [--config node.yaml] [--set key=value]... [--model model.yaml]
//                     [--pacing realtime|batch] [--threads N] [--preset P] [--print-config]
//   kinema_generation [--model model.yaml] --check-model   the model as the node loads it
//   kinema_generation --write-random-model DIR             a small random-weight model to try
#include <cstdio>
#include <memory>

#include "model/generation/node_model.h"
#include "model/random_model.h"
#include "model/sampling/sampling_presets.h"
#include "model/torch/motionstreamer.h"
#include "msgs/clock.h"
#include "msgs/runtime/logging.h"
#include "msgs/runtime/program.h"

namespace {

// A small random-weight model whose table knows launch/run.sh's default prompts.
int WriteRandomModel(const std::string& dir) {
  kinema::model::RandomModelOptions options;
  options.prompts = {"a person walks forward",        "a person turns left",   "a person waves",
                     "a person turns left and waves", "a person stands still", "a person jumps"};
  options.feature_std = 0.05f;
  const std::string path =
      kinema::model::WriteRandomModel(kinema::model::SmallRandomModelConfig(), dir, options);
  std::printf("wrote %s (prompts:", path.c_str());
  for (const std::string& p : options.prompts) std::printf(" '%s'", p.c_str());
  std::printf(")\n");
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace kinema;  // NOLINT: a main
  CLI::App app("The generation node: text prompts in, SMPL frames out, streamed at 30 fps.");
  msgs::CommonOptions common;
  msgs::AddCommonOptions(app, &common);
  std::string model_path, pacing, random_dir, preset;
  int threads = -1;
  bool print_config = false, check_model = false, vocabulary = false;
  app.add_option("--model", model_path,
                 "model config file (default: node.model, else the shipped default model)");
  app.add_option("--pacing", pacing, "realtime (30 fps) or batch (as fast as generated)")
      ->check(CLI::IsMember({"realtime", "batch"}));
  app.add_option("--threads", threads, "LibTorch intra-op threads (0 = all cores)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--preset", preset,
                 "sampling preset (" + model::OfferedPresetNames() +
                     "; default: node.preset, else the model config's sampler and precision)");
  app.add_flag("--print-config", print_config, "print the effective configuration and exit");
  app.add_flag("--check-model", check_model,
               "load the model as the node would, print its sizes and text encoder, and exit");
  app.add_flag("--vocabulary", vocabulary,
               "print the words the model's text encoder knows (or its table's prompts) and exit");
  app.add_option("--write-random-model", random_dir,
                 "write a small model with random weights to DIR and exit");
  app.footer(
      "Exit status: 0 after SIGINT/SIGTERM (or a passed --check-model, --vocabulary), 1 when the "
      "model or an endpoint cannot be set up, 2 on a bad command line or configuration.");
  return msgs::RunProgram("kinema_generation", app, argc, argv, [&] {
    if (!random_dir.empty()) return WriteRandomModel(random_dir);
    const msgs::Config file = msgs::Config::Load(common.config_path, common.overrides);
    model::GenerationNodeConfig config = model::ParseGenerationNodeConfig(
        file, common.config_path.empty() ? "configuration" : common.config_path);
    if (!model_path.empty()) config.model = model_path;
    if (!preset.empty()) config.preset = preset;
    if (!pacing.empty()) config.generation.pacing = model::ParsePacing(pacing);
    if (threads >= 0) config.threads = threads;
    if (config.model.empty()) config.model = KINEMA_DEFAULT_MODEL_CONFIG;
    if (print_config) {
      std::printf("%s\nmodel: %s\n", file.Dump().c_str(), config.model.c_str());
      return 0;
    }
    if (vocabulary) {
      std::printf("%s", model::DescribeVocabulary(config).c_str());
      return 0;
    }
    const std::shared_ptr<spdlog::logger> log = msgs::MakeLogger("generation", common.log_level);
    // Before the shutdown signal: Ctrl-C still interrupts a long check.
    if (check_model) {
      std::printf("%s", model::CheckNodeModel(config).c_str());
      return 0;
    }
    msgs::ShutdownSignal shutdown;  // before any thread: they inherit the blocked signals
    log->info("loading {}{}", config.model,
              config.preset.empty() ? "" : " with preset " + config.preset);
    const auto start = std::chrono::steady_clock::now();
    const auto streamer =
        model::MotionStreamer::Load(model::LoadNodeModel(config), {config.threads});
    log->info("model '{}' loaded in {:.2f} s; text encoder: {}", streamer->config().name,
              msgs::SecondsSince(start), streamer->text_encoder().name());
    model::GenerationService service(*streamer, streamer->text_encoder(), config.generation);
    zmq::context_t context(1);
    return model::RunGenerationNode({context, shutdown, log}, service, config);
  });
}
