// Streaming equals recomputation: decoding latent by latent equals decoding the whole
// sequence, and the stream's KV-cached transformer equals a full recomputation of
// [text, context window] at every step, through a text change and past the block size (or the
// configured window), with the context an appended prompt keeps.
#include <memory>

#include "tests/model/parity_fixture.h"

namespace kinema::model {
namespace {

using parity::Compare;
using parity::ExpectClose;

constexpr double kTolerance = 1e-5;  // float32 rounding of different but equivalent orders

std::vector<float> RandomValues(size_t n, uint64_t seed, float scale = 1.0f) {
  std::vector<float> v(n);
  SeededNoise(seed).Normal(v.data(), static_cast<int>(n));
  for (float& x : v) x *= scale;
  return v;
}

// The fixture weights with other sampling settings (none of which changes a weight shape).
std::unique_ptr<MotionStreamer> LoadVariant(int block_size, int sampling_steps,
                                            int window_latents = 0,
                                            int append_context_latents = 0) {
  ModelConfig config = parity::ConfigFromManifest();
  config.transformer.block_size = block_size;
  config.transformer.window_latents = window_latents;
  config.transformer.append_context_latents = append_context_latents;
  config.diffusion.sampling_steps = sampling_steps;
  return MotionStreamer::Load(config, parity::FixtureFiles(), parity::FixtureTextTable());
}

TEST(StreamingEquivalenceTest, LatentByLatentDecodeEqualsWholeSequence) {
  const MotionStreamer& model = parity::FixtureModel();
  const int64_t latent = model.config().tae.latent_dim;
  const int64_t n = 23;
  const FloatArray all({n, latent}, RandomValues(n * latent, 1));
  const FloatArray whole = model.Decode(all);
  for (const int64_t chunk : {1, 3, 23}) {
    std::unique_ptr<LatentDecoder> decoder = model.NewLatentDecoder();
    std::vector<float> frames;
    for (int64_t at = 0; at < n; at += chunk) {
      const int64_t size = std::min(chunk, n - at);
      const FloatArray part({size, latent}, parity::Rows(all.values, latent, at, at + size));
      const FloatArray out = decoder->Push(part);
      ASSERT_EQ(out.dim(0), size * model.config().tae.frames_per_latent());
      frames.insert(frames.end(), out.values.begin(), out.values.end());
    }
    ExpectClose("streaming decode, chunks of " + std::to_string(chunk), frames, whole.values,
                kTolerance);
  }
}

// Runs a stream from `context` latents for `steps` latents, switching the prompt feature at
// `switch_at`, and checks every step's conditions against a full recomputation of its context
// window: the last window_latents latents, of those since the switch and the
// append_context_latents before it.
void CheckCachedAgainstFull(const MotionStreamer& model, float cfg_scale, int context, int steps,
                            int switch_at) {
  const ModelConfig& c = model.config();
  const int64_t latent = c.tae.latent_dim, d = c.transformer.embed_dim,
                text_dim = c.transformer.text_dim;
  const size_t window_capacity = static_cast<size_t>(c.transformer.ResolvedWindowLatents());
  const size_t append_context = static_cast<size_t>(c.transformer.append_context_latents);
  StreamOptions options = model.DefaultStreamOptions();
  options.cfg_scale = cfg_scale;
  options.end_threshold = 0;  // never stop
  options.seed = 3;
  std::unique_ptr<MotionStream> stream = model.NewStream(options);
  const std::vector<float> first = RandomValues(text_dim, 10, 0.03f);
  const std::vector<float> second = RandomValues(text_dim, 11, 0.03f);
  std::vector<float> history = RandomValues(static_cast<size_t>(context) * latent, 12);
  stream->StartWithFeature(first, history);
  std::vector<float> text = first;
  parity::Error cond_error, uncond_error;
  std::vector<float> emitted_latents, emitted_frames;
  std::vector<float> seen = history;  // what the transformer may attend to
  for (int step = 0; step < steps; ++step) {
    if (step == switch_at) {
      stream->AppendWithFeature(second);
      text = second;
      if (append_context > 0 && seen.size() > append_context * latent)
        seen.erase(seen.begin(), seen.end() - append_context * latent);
    }
    MotionChunk chunk;
    ASSERT_EQ(stream->Next(&chunk), StreamStatus::kLatent) << stream->error();
    const size_t k = std::min(seen.size() / latent, window_capacity);
    const FloatArray window({1, static_cast<int64_t>(k), latent},
                            std::vector<float>(seen.end() - k * latent, seen.end()));
    const FloatArray full = model.TransformerForward(FloatArray({1, text_dim}, text), window);
    const std::vector<float> last = parity::Rows(full.values, d, k, k + 1);
    const parity::Error e = Compare(parity::Rows(chunk.conditions, d, 0, 1), last);
    cond_error.max_abs = std::max(cond_error.max_abs, e.max_abs);
    cond_error.max_ref = std::max(cond_error.max_ref, e.max_ref);
    ASSERT_LE(e.max_abs, kTolerance * e.max_ref) << "conditional branch, step " << step;
    if (cfg_scale != 1.0f) {
      const FloatArray empty =
          model.TransformerForward(FloatArray({1, text_dim}, model.empty_text_feature()), window);
      const parity::Error u =
          Compare(parity::Rows(chunk.conditions, d, 1, 2), parity::Rows(empty.values, d, k, k + 1));
      uncond_error.max_abs = std::max(uncond_error.max_abs, u.max_abs);
      uncond_error.max_ref = std::max(uncond_error.max_ref, u.max_ref);
      ASSERT_LE(u.max_abs, kTolerance * u.max_ref) << "unconditional branch, step " << step;
    }
    history.insert(history.end(), chunk.latent.begin(), chunk.latent.end());
    seen.insert(seen.end(), chunk.latent.begin(), chunk.latent.end());
    emitted_latents.insert(emitted_latents.end(), chunk.latent.begin(), chunk.latent.end());
    emitted_frames.insert(emitted_frames.end(), chunk.frames.begin(), chunk.frames.end());
  }
  std::printf(
      "[equivalence] block %d, window %zu, append context %zu, cfg %.1f, %d context + %d steps "
      "(text change at %d): conditional max|diff| %.3e (max|ref| %.3e), unconditional %.3e "
      "(%.3e)\n",
      c.transformer.block_size, window_capacity, append_context, cfg_scale, context, steps,
      switch_at, cond_error.max_abs, cond_error.max_ref, uncond_error.max_abs,
      uncond_error.max_ref);
  // The stream's frames (decoded latent by latent, after the context) equal the whole decode.
  const int64_t total = static_cast<int64_t>(history.size()) / latent;
  const FloatArray whole = model.Denormalize(model.Decode(FloatArray({total, latent}, history)));
  const size_t skip = (history.size() - emitted_latents.size()) / latent *
                      c.tae.frames_per_latent() * c.tae.frame_dim;
  ExpectClose("stream frames vs whole decode", emitted_frames,
              std::vector<float>(whole.values.begin() + skip, whole.values.end()), kTolerance);
}

TEST(StreamingEquivalenceTest, CachedTransformerEqualsFullRecomputationPastTheBlockSize) {
  // A block of 8 positions slides from the fifth step on; 2 sampling steps keep it quick.
  const std::unique_ptr<MotionStreamer> model = LoadVariant(8, 2);
  CheckCachedAgainstFull(*model, 4.0f, 3, 20, 9);
  CheckCachedAgainstFull(*model, 1.0f, 0, 12, 6);  // no guidance: the conditional branch alone
}

TEST(StreamingEquivalenceTest, AWindowShorterThanTheBlockSlidesAndAnAppendKeepsItsContext) {
  // As a model trained on 6-latent windows with context windows of 3: the window slides from
  // the 7th latent on, although the block holds 15; the append at step 9 keeps 3 latents.
  const std::unique_ptr<MotionStreamer> model = LoadVariant(16, 2, 6, 3);
  CheckCachedAgainstFull(*model, 4.0f, 2, 16, 9);
  CheckCachedAgainstFull(*model, 1.0f, 0, 8, 2);  // an append before there are 3 latents
}

TEST(StreamingEquivalenceTest, ConfigWindowsOutsideTheBlockAreErrors) {
  ModelConfig config = parity::ConfigFromManifest();
  config.transformer.block_size = 16;
  config.transformer.window_latents = 16;
  EXPECT_THROW(config.Validate(), msgs::ConfigError);
  config.transformer.window_latents = 6;
  config.transformer.append_context_latents = 7;
  try {
    config.Validate();
    ADD_FAILURE() << "an append context longer than the window was accepted";
  } catch (const msgs::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("append_context_latents"), std::string::npos) << e.what();
  }
}

TEST(StreamingEquivalenceTest, CachedTransformerAtTheFixtureBlockSize) {
  const ModelConfig config = parity::ConfigFromManifest();
  const std::unique_ptr<MotionStreamer> model = LoadVariant(config.transformer.block_size, 2);
  const int block = config.transformer.block_size;
  // The window fills at the 8th step; the prompt changes before, and it slides after.
  CheckCachedAgainstFull(*model, 4.0f, block - 8, 14, 4);
}

}  // namespace
}  // namespace kinema::model
