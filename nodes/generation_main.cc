// kinema_generation: the generation node. Serves MotionCommands on motion/command and publishes
// SmplFrames on motion/smpl (see model/generation/generation_node.h and model/README.md).
//
//   kinema_generation [--config node.yaml] [--set key=value]... [--model model.yaml]
//                     [--pacing realtime|batch] [--threads N] [--print-config]
//   kinema_generation --write-random-model DIR   (a small model with random weights, to try the
//                                                 pipeline; it moves, but not as asked)
//   kinema_generation [--model model.yaml] --check-model   (load the model as the node would,
//                                                 print what it is, exit)
//
// Exit status: 0 after SIGINT/SIGTERM (or a passed --check-model), 1 when the model or an
// endpoint cannot be set up, 2 on a bad command line or configuration.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <string>

#include "model/generation/generation_node.h"
#include "model/random_model.h"
#include "model/sampling/sampling_presets.h"
#include "model/torch/motionstreamer.h"
#include "msgs/runtime/command_line.h"
#include "msgs/runtime/logging.h"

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

// The offered sampling presets' names, comma-separated.
std::string OfferedPresets() {
  std::string names;
  for (const kinema::model::SamplingPreset& p : kinema::model::SamplingPresets()) {
    if (p.offered) names += (names.empty() ? "" : ", ") + p.name;
  }
  return names;
}

// The config file the node and --check-model load. Throws with a message naming the file (and
// the key, for a bad value).
kinema::model::ModelBundle LoadBundle(const std::string& path, const std::string& preset) {
  if (!std::filesystem::exists(path)) {
    throw std::runtime_error(
        "no model config at " + path +
        (path == KINEMA_DEFAULT_MODEL_CONFIG
             ? " (the default model is not installed); pass --model FILE, or write a random "
               "one with --write-random-model DIR to try the pipeline"
             : ""));
  }
  kinema::model::ModelBundle bundle = kinema::model::LoadModelBundle(path);
  if (!preset.empty()) {
    const auto& presets = kinema::model::SamplingPresets();
    const auto p = std::find_if(presets.begin(), presets.end(),
                                [&](const auto& candidate) { return candidate.name == preset; });
    if (p == presets.end() || !p->offered) {
      throw std::runtime_error("sampling preset '" + preset + "' is " +
                               (p == presets.end()
                                    ? "unknown"
                                    : "not offered: it did not pass the quality guard "
                                      "(docs/fast_sampling/quality_guard.md)") +
                               "; offered: " + OfferedPresets());
    }
    bundle.config = kinema::model::WithPreset(bundle.config, *p);
  }
  return bundle;
}

int64_t ParameterCount(const std::vector<kinema::model::ExpectedTensor>& tensors) {
  int64_t count = 0;
  for (const kinema::model::ExpectedTensor& t : tensors) {
    int64_t n = 1;
    for (int64_t d : t.shape) n *= d;
    count += n;
  }
  return count;
}

bool CanEncode(const kinema::model::TextEncoder& encoder, const std::string& prompt) {
  try {
    encoder.Encode(prompt);
    return true;
  } catch (const kinema::model::TextEncoderError&) {
    return false;
  }
}

// --check-model: loads the model exactly as the node does, prints its sizes and text encoder,
// then builds the generation service (which encodes the idle prompt, as the node's start-up
// does). Throws what loading throws.
int CheckModel(const kinema::model::GenerationNodeConfig& config) {
  using namespace kinema;  // NOLINT: a tool function of the main
  const auto start = std::chrono::steady_clock::now();
  const model::ModelBundle bundle = LoadBundle(config.model, config.preset);
  const std::unique_ptr<model::MotionStreamer> streamer =
      model::MotionStreamer::Load(bundle, {config.threads});
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const model::ModelConfig& c = streamer->config();
  const int64_t tae = ParameterCount(model::MotionStreamer::ExpectedTaeWeights(c));
  const int64_t ar = ParameterCount(model::MotionStreamer::ExpectedTransformerWeights(c));
  std::printf("model: %s (%s), loaded in %.1f s\n", c.name.c_str(), config.model.c_str(), seconds);
  std::printf("  tae: width %d, latent %d, %d frames per latent\n", c.tae.width, c.tae.latent_dim,
              c.tae.frames_per_latent());
  std::printf("  transformer: %d layers, %d heads, embed dim %d, mlp hidden %d, block %d\n",
              c.transformer.layers, c.transformer.heads, c.transformer.embed_dim,
              c.transformer.ResolvedMlpHidden(), c.transformer.block_size);
  std::printf("  head: width %d, %d blocks; sampler %s, %d steps\n", c.head.width, c.head.blocks,
              model::SamplingMethodName(c.diffusion.sampler), c.diffusion.sampling_steps);
  std::printf("  weights: transformer %s, head %s, head modulation %s\n",
              model::kernels::WeightPrecisionName(c.precision.transformer),
              model::kernels::WeightPrecisionName(c.precision.head),
              model::kernels::WeightPrecisionName(c.precision.head_modulation));
  std::printf("  parameters: %lld (tae %lld, transformer + head %lld)\n",
              static_cast<long long>(tae + ar), static_cast<long long>(tae),
              static_cast<long long>(ar));

  const model::TextEncoder& text = streamer->text_encoder();
  const std::string& path = bundle.text_encoder.path;
  std::printf("  text encoder: %s (%s): %s\n", bundle.text_encoder.kind.c_str(),
              path.empty() ? "built in" : path.c_str(), text.name().c_str());
  const std::string& idle = config.generation.idle_prompt;
  const auto* table = dynamic_cast<const model::EmbeddingTable*>(&text);
  std::printf("  prompts: %s; empty prompt \"\": %s; idle prompt \"%s\": %s\n",
              table ? std::to_string(table->size()).c_str() : "any",
              CanEncode(text, "") ? "present" : "missing", idle.c_str(),
              CanEncode(text, idle) ? "present" : "missing");
  // Fails, as the node would, when on_motion_end is idle and the idle prompt cannot be encoded.
  const model::GenerationService service(*streamer, text, config.generation);
  std::printf("ok: the generation node can serve this model\n");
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
  bool print_config = false, check_model = false;
  app.add_option("--model", model_path,
                 "model config file (default: node.model, else the shipped default model)");
  app.add_option("--pacing", pacing, "realtime (30 fps) or batch (as fast as generated)")
      ->check(CLI::IsMember({"realtime", "batch"}));
  app.add_option("--threads", threads, "LibTorch intra-op threads (0 = all cores)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--preset", preset,
                 "sampling preset: the streams' default sampler and steps and the weights' "
                 "precision (" +
                     OfferedPresets() + "; default: node.preset, else the model config's)");
  app.add_flag("--print-config", print_config, "print the effective configuration and exit");
  app.add_flag("--check-model", check_model,
               "load the model as the node would, print its sizes and text encoder, and exit");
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
    if (!preset.empty()) config.preset = preset;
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
    // Before the shutdown signal: Ctrl-C should still interrupt a long check.
    if (check_model) return CheckModel(config);
    msgs::ShutdownSignal shutdown;  // first: threads created later inherit the blocked signals
    const model::ModelBundle bundle = LoadBundle(config.model, config.preset);
    logger->info("loading {}{}", config.model,
                 config.preset.empty() ? "" : " with preset " + config.preset);
    const auto start = std::chrono::steady_clock::now();
    const std::unique_ptr<model::MotionStreamer> streamer =
        model::MotionStreamer::Load(bundle, {config.threads});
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
