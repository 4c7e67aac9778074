#include "model/generation/node_model.h"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "model/sampling/sampling_presets.h"
#include "model/text/text_encoder.h"
#include "model/torch/motionstreamer.h"
#include "msgs/clock.h"

namespace kinema::model {
namespace {

int64_t ParameterCount(const std::vector<ExpectedTensor>& tensors) {
  int64_t count = 0;
  for (const ExpectedTensor& t : tensors) {
    int64_t n = 1;
    for (int64_t d : t.shape) n *= d;
    count += n;
  }
  return count;
}

bool CanEncode(const TextEncoder& encoder, const std::string& prompt) {
  try {
    encoder.Encode(prompt);
    return true;
  } catch (const TextEncoderError&) {
    return false;
  }
}

// printf into a std::string.
template <typename... Args>
std::string Format(const char* format, Args... args) {
  char line[512];
  std::snprintf(line, sizeof(line), format, args...);
  return line;
}

std::string DescribeSizes(const ModelConfig& c) {
  const int64_t tae = ParameterCount(MotionStreamer::ExpectedTaeWeights(c));
  const int64_t ar = ParameterCount(MotionStreamer::ExpectedTransformerWeights(c));
  return Format("  tae: width %d, latent %d, %d frames per latent\n", c.tae.width, c.tae.latent_dim,
                c.tae.frames_per_latent()) +
         Format("  transformer: %d layers, %d heads, embed dim %d, mlp hidden %d, block %d\n",
                c.transformer.layers, c.transformer.heads, c.transformer.embed_dim,
                c.transformer.ResolvedMlpHidden(), c.transformer.block_size) +
         Format("  head: width %d, %d blocks; sampler %s, %d steps\n", c.head.width, c.head.blocks,
                SamplingMethodName(c.diffusion.sampler), c.diffusion.sampling_steps) +
         Format("  weights: transformer %s, head %s, head modulation %s\n",
                kernels::WeightPrecisionName(c.precision.transformer),
                kernels::WeightPrecisionName(c.precision.head),
                kernels::WeightPrecisionName(c.precision.head_modulation)) +
         Format("  parameters: %lld (tae %lld, transformer + head %lld)\n",
                static_cast<long long>(tae + ar), static_cast<long long>(tae),
                static_cast<long long>(ar));
}

std::string DescribeTextEncoder(const TextEncoder& text, const TextEncoderConfig& config,
                                const std::string& idle) {
  const auto* table = dynamic_cast<const EmbeddingTable*>(&text);
  return Format("  text encoder: %s (%s): %s\n", config.kind.c_str(),
                config.path.empty() ? "built in" : config.path.c_str(), text.name().c_str()) +
         Format("  prompts: %s; empty prompt \"\": %s; idle prompt \"%s\": %s\n",
                table ? std::to_string(table->size()).c_str() : "any",
                CanEncode(text, "") ? "present" : "missing", idle.c_str(),
                CanEncode(text, idle) ? "present" : "missing");
}

}  // namespace

ModelBundle LoadNodeModel(const GenerationNodeConfig& config) {
  if (!std::filesystem::exists(config.model)) {
    throw std::runtime_error("no model config at " + config.model +
                             "; pass --model FILE, or write a random one with "
                             "--write-random-model DIR to try the pipeline");
  }
  ModelBundle bundle = LoadModelBundle(config.model);
  if (!config.preset.empty()) {
    bundle.config = WithPreset(bundle.config, FindOfferedPreset(config.preset));
  }
  return bundle;
}

std::string CheckNodeModel(const GenerationNodeConfig& config) {
  const auto start = std::chrono::steady_clock::now();
  const ModelBundle bundle = LoadNodeModel(config);
  const std::unique_ptr<MotionStreamer> streamer = MotionStreamer::Load(bundle, {config.threads});
  const ModelConfig& c = streamer->config();
  std::string report = Format("model: %s (%s), loaded in %.1f s\n", c.name.c_str(),
                              config.model.c_str(), msgs::SecondsSince(start));
  report += DescribeSizes(c);
  report += DescribeTextEncoder(streamer->text_encoder(), bundle.text_encoder,
                                config.generation.idle_prompt);
  // Throws, as the node would, when on_motion_end is idle and the idle prompt cannot be encoded.
  // (In batch pacing: the real-time calibration of the node's start-up is not part of the check.)
  GenerationSettings settings = config.generation;
  settings.pacing = Pacing::kBatch;
  const GenerationService service(*streamer, streamer->text_encoder(), settings);
  return report + "ok: the generation node can serve this model\n";
}

std::string DescribeVocabulary(const GenerationNodeConfig& config) {
  const ModelBundle bundle = LoadNodeModel(config);
  std::ostringstream out;
  out << "model: " << bundle.config.name << " (" << config.model << ")\n";
  MakeTextEncoder(bundle.text_encoder)->PrintVocabulary(out);
  return out.str();
}

}  // namespace kinema::model
