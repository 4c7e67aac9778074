#include "model/evaluation/parts.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>
#include <set>
#include <stdexcept>

#include "model/dataset/captions.h"
#include "model/motion/motion_codec.h"

namespace kinema::model::evaluation_parts {
namespace {

using Clock = std::chrono::steady_clock;
constexpr double kFps = 30.0;

}  // namespace

std::string Fixed(double value, int decimals) {
  char text[64];
  std::snprintf(text, sizeof(text), "%.*f", decimals, value);
  return text;
}

FeatureMatrix ToFeatures(const std::vector<float>& values, int64_t frame_dim) {
  const int64_t rows = static_cast<int64_t>(values.size()) / frame_dim;
  FeatureMatrix features(rows, frame_dim);
  for (int64_t i = 0; i < rows * frame_dim; ++i) features.data()[i] = values[i];
  return features;
}

int GenerationLatents(const MotionStreamer& model, int max_latents) {
  const int block_latents = model.config().transformer.block_size - 1;
  return max_latents > 0 ? std::min(max_latents, block_latents) : block_latents;
}

std::vector<SmplPose> Poses(const std::vector<float>& frames, int64_t frame_dim) {
  if (frames.empty()) return {};
  return DecodeSequence(ToFeatures(frames, frame_dim));
}

// Generates `prompts` in one stream: each prompt until the end latent or `max_latents`, later
// prompts appended. One LibTorch thread: the caller parallelises across streams.
Generation Generate(const MotionStreamer& model, const std::vector<std::string>& prompts,
                    uint64_t seed, int max_latents) {
  StreamOptions options = model.DefaultStreamOptions();
  options.seed = seed;
  options.max_latents = max_latents;
  std::unique_ptr<MotionStream> stream = model.NewStream(options);
  Generation generation;
  MotionChunk chunk;
  const int64_t frame_dim = model.config().tae.frame_dim;
  for (size_t p = 0; p < prompts.size(); ++p) {
    if (p == 0) {
      stream->Start(prompts[p]);
    } else {
      stream->Append(prompts[p]);
      generation.switch_frame = static_cast<int>(generation.frames.size() / frame_dim);
    }
    while (true) {
      const StreamStatus status = stream->Next(&chunk);
      if (status == StreamStatus::kLatent) {
        generation.frames.insert(generation.frames.end(), chunk.frames.begin(), chunk.frames.end());
        generation.latents_values.insert(generation.latents_values.end(), chunk.latent.begin(),
                                         chunk.latent.end());
        ++generation.latents;
        continue;
      }
      if (status == StreamStatus::kFailed) throw std::runtime_error(stream->error());
      generation.ended = status == StreamStatus::kEnded;
      break;
    }
  }
  return generation;
}

// Up to `count` distinct captions no training caption uses, for a probed family, drawn from its
// data-set family's parameter sampler. First the held-out pool's own phrasings (verbs and
// constructions absent from training: "unseen words"), up to half of `count`; the rest are
// training verb phrases under the held-out subjects ("an individual", "a human"), sentences
// that never occur in training ("unseen sentences").
std::vector<std::pair<std::string, std::string>> HeldOutCaptions(const ProbedFamily& probed,
                                                                 int count, uint64_t seed) {
  const std::vector<MotionFamily> families = MotionFamilies();
  const MotionFamily* family = FindMotionFamily(families, probed.data_family);
  if (!family) throw std::logic_error("no data-set family " + probed.data_family);
  Rng rng(seed);
  std::vector<std::pair<std::string, std::string>> captions;
  std::set<std::string> seen;
  SegmentBudget budget;
  const int unseen_words = (count + 1) / 2;
  for (int draw = 0; draw < 4000 && static_cast<int>(captions.size()) < count; ++draw) {
    MotionParams params = family->sample(rng, budget);
    if (!probed.accept(&params)) continue;
    std::string caption, tier;
    if (static_cast<int>(captions.size()) < unseen_words && draw < 2000) {
      caption = CaptionSegment(params, rng, CaptionPool::kHeldOut), tier = "unseen words";
    } else {
      const std::string subject = rng.Bernoulli(0.5) ? "an individual" : "a human";
      caption = subject + " " + DescribeSegment(params, rng, CaptionPool::kTraining);
      tier = "unseen sentence";
    }
    if (seen.insert(caption).second) captions.emplace_back(std::move(caption), std::move(tier));
  }
  return captions;
}

SpeedResult MeasureSpeed(const MotionStreamer& model, int threads, int latents) {
  ApplyTorchRuntime({threads});
  StreamOptions options = model.DefaultStreamOptions();
  options.end_threshold = 0.0f;  // never ends: every Next() samples a latent
  options.max_latents = latents + 1;
  std::unique_ptr<MotionStream> stream = model.NewStream(options);
  stream->Start("a person walks forward");
  MotionChunk chunk;
  stream->Next(&chunk);  // warm-up: first-call allocations
  std::vector<double> ms;
  for (int i = 0; i < latents; ++i) {
    const auto start = Clock::now();
    if (stream->Next(&chunk) != StreamStatus::kLatent) break;
    ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - start).count());
  }
  std::sort(ms.begin(), ms.end());
  SpeedResult result;
  result.threads = threads;
  if (ms.empty()) return result;
  result.ms_per_latent_p50 = ms[ms.size() / 2];
  result.ms_per_latent_p95 = ms[std::min(ms.size() - 1, ms.size() * 95 / 100)];
  const double latent_seconds = model.config().tae.frames_per_latent() / kFps;
  result.realtime_factor = latent_seconds / (result.ms_per_latent_p50 / 1000.0);
  return result;
}

}  // namespace kinema::model::evaluation_parts
