// The stream and the loader on bad input: wrong-size or non-finite features, unknown prompts,
// NaN produced by the model, configs that do not match the weights, and the stream's
// lifecycle (limits, prompt changes, failure and recovery). Also: loading from safetensors
// and from a config file gives the same model.
#include <unistd.h>

#include <fstream>
#include <limits>
#include <memory>

#include "model/checkpoint/safetensors.h"
#include "model/checkpoint/torch_zip.h"
#include "tests/model/parity_fixture.h"

namespace kinema::model {
namespace {

using parity::FixtureModel;

std::string TempPath(const std::string& name) {
  return "/tmp/kinema-stream-" + std::to_string(::getpid()) + "-" + name;
}

template <typename E, typename Fn>
void ExpectError(Fn fn, const std::vector<std::string>& needles) {
  try {
    fn();
    ADD_FAILURE() << "no error; expected one mentioning '" << needles.front() << "'";
  } catch (const E& e) {
    for (const std::string& needle : needles) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos)
          << "'" << needle << "' not in: " << e.what();
    }
  }
}

// Standard normal draws, except that call `poison` returns NaN.
class PoisonedNoise final : public NoiseSource {
 public:
  explicit PoisonedNoise(int poison) : poison_(poison) {}
  void Normal(float* out, int n) override {
    inner_.Normal(out, n);
    if (++calls_ == poison_) out[0] = std::numeric_limits<float>::quiet_NaN();
  }

 private:
  SeededNoise inner_{1};
  int poison_;
  int calls_ = 0;
};

StreamOptions QuickOptions() {
  StreamOptions options = FixtureModel().DefaultStreamOptions();
  options.end_threshold = 0;  // random weights never come near the end latent anyway
  return options;
}

TEST(MotionStreamTest, WrongFeaturesAndUnknownPromptsAreClearErrors) {
  std::unique_ptr<MotionStream> stream = FixtureModel().NewStream(QuickOptions());
  const int dim = FixtureModel().config().transformer.text_dim;
  ExpectError<std::invalid_argument>(
      [&] { stream->StartWithFeature(std::vector<float>(dim - 1, 0.1f)); },
      {"has " + std::to_string(dim - 1) + " values", "expects " + std::to_string(dim)});
  std::vector<float> nan(dim, 0.1f);
  nan[5] = std::numeric_limits<float>::quiet_NaN();
  ExpectError<std::invalid_argument>([&] { stream->StartWithFeature(nan); }, {"NaN"});
  ExpectError<TextEncoderError>([&] { stream->Start("a person does a backflip"); },
                                {"'a person does a backflip'", "no precomputed text embedding"});
  ExpectError<std::invalid_argument>(
      [&] { stream->StartWithFeature(std::vector<float>(dim, 0.1f), std::vector<float>(5, 0.0f)); },
      {"context"});
  MotionChunk chunk;
  EXPECT_THROW(stream->Next(&chunk), std::logic_error);  // never started
  EXPECT_THROW(stream->AppendWithFeature(std::vector<float>(dim, 0.1f)), std::logic_error);
}

TEST(MotionStreamTest, NanInASampledLatentEndsTheStreamWithAnError) {
  const int steps = FixtureModel().config().diffusion.sampling_steps;
  // The second latent's initial draw is call 1 + (1 + steps) + 1.
  std::unique_ptr<MotionStream> stream =
      FixtureModel().NewStream(QuickOptions(), std::make_unique<PoisonedNoise>(steps + 2));
  stream->StartWithFeature(FixtureModel().empty_text_feature());
  MotionChunk chunk;
  ASSERT_EQ(stream->Next(&chunk), StreamStatus::kLatent);
  const MotionChunk first = chunk;
  EXPECT_EQ(stream->Next(&chunk), StreamStatus::kFailed);
  EXPECT_NE(stream->error().find("not finite"), std::string::npos) << stream->error();
  EXPECT_EQ(chunk.latent, first.latent);  // nothing of the bad latent was published
  EXPECT_EQ(chunk.frames, first.frames);
  EXPECT_EQ(stream->Next(&chunk), StreamStatus::kFailed);  // stays failed
  EXPECT_THROW(stream->AppendWithFeature(FixtureModel().empty_text_feature()), std::logic_error);
  EXPECT_EQ(stream->latents_generated(), 1);
  stream->StartWithFeature(FixtureModel().empty_text_feature());  // a new motion recovers
  EXPECT_EQ(stream->Next(&chunk), StreamStatus::kLatent);
  EXPECT_TRUE(stream->error().empty());
}

TEST(MotionStreamTest, LimitsPromptChangesAndTimings) {
  StreamOptions options = QuickOptions();
  options.max_latents = 2;
  std::unique_ptr<MotionStream> stream = FixtureModel().NewStream(options);
  stream->StartWithFeature(FixtureModel().empty_text_feature());
  MotionChunk chunk;
  EXPECT_EQ(stream->Next(&chunk), StreamStatus::kLatent);
  EXPECT_EQ(stream->Next(&chunk), StreamStatus::kLatent);
  const ModelConfig& c = FixtureModel().config();
  EXPECT_EQ(chunk.index, 1);
  EXPECT_EQ(chunk.frames.size(), static_cast<size_t>(c.tae.frames_per_latent() * c.tae.frame_dim));
  EXPECT_EQ(chunk.latent.size(), static_cast<size_t>(c.tae.latent_dim));
  EXPECT_GT(stream->last_timings().head_ms, 0.0);
  EXPECT_EQ(stream->Next(&chunk), StreamStatus::kLimitReached);
  EXPECT_EQ(stream->Next(&chunk), StreamStatus::kLimitReached);
  stream->Append(
      parity::Manifest().at("runs").begin().value().at("tokenizer_calls").at(0).get<std::string>());
  EXPECT_EQ(stream->Next(&chunk), StreamStatus::kLatent);
  EXPECT_EQ(chunk.index, 2);  // the motion goes on
  EXPECT_EQ(stream->latents_generated(), 3);
}

// The guidance after an Append() contrasts the new prompt with the old one for
// append_contrast_latents latents, and then with the empty text again.
TEST(MotionStreamTest, AppendContrastGuidesAgainstThePreviousPromptForItsLatents) {
  const std::string prompt =
      parity::Manifest().at("runs").begin().value().at("tokenizer_calls").at(0).get<std::string>();
  const std::vector<float> old_text = FixtureModel().text_encoder().Encode(prompt);
  const std::vector<float>& empty = FixtureModel().empty_text_feature();
  std::vector<float> new_text(old_text.size());  // another text feature, half way to empty
  for (size_t i = 0; i < new_text.size(); ++i) new_text[i] = 0.5f * (old_text[i] + empty[i]);
  const auto run = [&](int contrast, const std::vector<float>& first) {
    StreamOptions options = QuickOptions();
    options.append_contrast_latents = contrast;
    options.seed = 5;
    std::unique_ptr<MotionStream> stream = FixtureModel().NewStream(options);
    stream->StartWithFeature(first);
    std::vector<MotionChunk> chunks(5);
    for (int i = 0; i < 2; ++i) EXPECT_EQ(stream->Next(&chunks[i]), StreamStatus::kLatent);
    stream->AppendWithFeature(new_text);
    for (int i = 2; i < 5; ++i) EXPECT_EQ(stream->Next(&chunks[i]), StreamStatus::kLatent);
    return chunks;
  };
  const std::vector<MotionChunk> plain = run(0, old_text), contrasted = run(2, old_text);
  const int d = FixtureModel().config().transformer.embed_dim;
  const auto row = [d](const MotionChunk& c, int r) {
    return std::vector<float>(c.conditions.begin() + r * d, c.conditions.begin() + (r + 1) * d);
  };
  // The window the stream holds when it samples latent `to` (>= 2): the append kept
  // append_context_latents of the two latents before it (0: both), then those sampled since.
  const auto window = [&](const std::vector<MotionChunk>& chunks, int to) {
    const int k = FixtureModel().config().transformer.append_context_latents;
    std::vector<float> latents;
    for (int i = k > 0 ? 2 - std::min(k, 2) : 0; i < to; ++i) {
      latents.insert(latents.end(), chunks[i].latent.begin(), chunks[i].latent.end());
    }
    return latents;
  };
  // The conditions of a fresh stream's first latent on `text` with `context`.
  const auto first_conditions = [&](const std::vector<float>& text,
                                    const std::vector<float>& context) {
    std::unique_ptr<MotionStream> check = FixtureModel().NewStream(QuickOptions());
    check->StartWithFeature(text, context);
    MotionChunk first;
    EXPECT_EQ(check->Next(&first), StreamStatus::kLatent);
    return first;
  };
  const auto expect_near = [](const std::vector<float>& got, const std::vector<float>& want) {
    ASSERT_EQ(got.size(), want.size());
    for (size_t i = 0; i < got.size(); ++i) EXPECT_NEAR(got[i], want[i], 1e-4f) << i;
  };
  for (int i = 0; i < 2; ++i) EXPECT_EQ(contrasted[i].latent, plain[i].latent) << i;
  // Latents 2 and 3 are guided against the first prompt: the guidance row (1) is the first
  // prompt's on the same latents, not the empty text's.
  EXPECT_NE(row(contrasted[2], 1), row(plain[2], 1));
  EXPECT_NE(contrasted[2].latent, plain[2].latent);
  expect_near(row(contrasted[2], 1), row(first_conditions(old_text, window(contrasted, 2)), 0));
  expect_near(row(contrasted[3], 1), row(first_conditions(old_text, window(contrasted, 3)), 0));
  // Latent 4 is guided against the empty text again.
  expect_near(row(contrasted[4], 1), row(first_conditions(new_text, window(contrasted, 4)), 1));
  // Contrasting with the empty text is the plain guidance (up to the rounding of a guidance row
  // recomputed whole instead of extended; the fixture's random weights give latents ~1e3).
  const std::vector<MotionChunk> from_empty = run(0, empty), from_empty_c = run(2, empty);
  for (int i = 0; i < 5; ++i) {
    for (size_t j = 0; j < from_empty[i].latent.size(); ++j) {
      EXPECT_NEAR(from_empty_c[i].latent[j], from_empty[i].latent[j],
                  1e-3 * std::abs(from_empty[i].latent[j]) + 1e-2)
          << i << " " << j;
    }
  }
  // A negative count is refused.
  StreamOptions bad = QuickOptions();
  bad.append_contrast_latents = -1;
  ExpectError<std::invalid_argument>([&] { FixtureModel().NewStream(bad); },
                                     {"append_contrast_latents"});
}

TEST(MotionStreamTest, EndLatentStopsAndAppendContinues) {
  StreamOptions options = QuickOptions();
  options.end_threshold = std::numeric_limits<float>::max();  // every latent is "the end"
  std::unique_ptr<MotionStream> stream = FixtureModel().NewStream(options);
  stream->StartWithFeature(FixtureModel().empty_text_feature());
  MotionChunk chunk;
  EXPECT_EQ(stream->Next(&chunk), StreamStatus::kEnded);
  EXPECT_TRUE(chunk.frames.empty());
  EXPECT_GT(chunk.end_distance, 0.0f);
  EXPECT_EQ(stream->Next(&chunk), StreamStatus::kEnded);
  EXPECT_EQ(stream->latents_generated(), 0);
}

// After an Append(), append_min_latents latents cannot end the motion: with every latent "the
// end", the stream keeps that many as motion and ends at the next; a Start() has no guard.
TEST(MotionStreamTest, AnAppendedPromptIsFollowedForItsMinimumLatentsBeforeTheEnd) {
  StreamOptions options = QuickOptions();
  options.end_threshold = std::numeric_limits<float>::max();  // every latent is "the end"
  options.append_min_latents = 3;
  std::unique_ptr<MotionStream> stream = FixtureModel().NewStream(options);
  const std::vector<float>& empty = FixtureModel().empty_text_feature();
  stream->StartWithFeature(empty);
  MotionChunk chunk;
  EXPECT_EQ(stream->Next(&chunk), StreamStatus::kEnded);
  for (int round = 0; round < 2; ++round) {  // the guard is renewed by every Append()
    stream->AppendWithFeature(empty);
    for (int i = 0; i < 3; ++i) {
      ASSERT_EQ(stream->Next(&chunk), StreamStatus::kLatent) << round << " " << i;
      EXPECT_FALSE(chunk.frames.empty());
    }
    EXPECT_EQ(stream->Next(&chunk), StreamStatus::kEnded) << round;
    EXPECT_TRUE(chunk.frames.empty());
  }
  EXPECT_EQ(stream->latents_generated(), 6);
  // A Start() clears a guard that an Append() left.
  stream->AppendWithFeature(empty);
  stream->StartWithFeature(empty);
  EXPECT_EQ(stream->Next(&chunk), StreamStatus::kEnded);
  StreamOptions bad = QuickOptions();
  bad.append_min_latents = -1;
  ExpectError<std::invalid_argument>([&] { FixtureModel().NewStream(bad); },
                                     {"append_min_latents"});
}

// Queued parts play one after the other: each begins when the one before reaches the end latent
// (or its max_latents), within the same Next(), and only the last part's end ends the motion.
TEST(MotionStreamTest, QueuedPartsPlayInTurnAndOnlyTheLastEnds) {
  StreamOptions options = QuickOptions();
  options.end_threshold = std::numeric_limits<float>::max();  // every latent is "the end"
  options.append_min_latents = 2;
  std::unique_ptr<MotionStream> stream = FixtureModel().NewStream(options);
  const std::vector<float>& empty = FixtureModel().empty_text_feature();
  stream->StartWithFeature(empty);
  stream->QueueParts({empty, empty});
  EXPECT_EQ(stream->queued_parts(), 2u);
  MotionChunk chunk;
  // The first part ends at once; each later part keeps its append_min_latents as motion.
  for (int i = 0; i < 4; ++i) {
    ASSERT_EQ(stream->Next(&chunk), StreamStatus::kLatent) << i;
    EXPECT_FALSE(chunk.frames.empty());
  }
  EXPECT_EQ(stream->queued_parts(), 0u);
  EXPECT_EQ(stream->Next(&chunk), StreamStatus::kEnded);
  EXPECT_EQ(stream->latents_generated(), 4);
  // A *WithFeature start or append clears the queue.
  stream->QueueParts({empty});
  stream->AppendWithFeature(empty);
  EXPECT_EQ(stream->queued_parts(), 0u);

  // At max_latents the next part begins too; the last part's limit is the stream's limit.
  StreamOptions limited = QuickOptions();
  limited.max_latents = 2;
  stream = FixtureModel().NewStream(limited);
  stream->StartWithFeature(empty);
  stream->QueueParts({empty});
  for (int i = 0; i < 4; ++i) ASSERT_EQ(stream->Next(&chunk), StreamStatus::kLatent) << i;
  EXPECT_EQ(stream->Next(&chunk), StreamStatus::kLimitReached);

  // A part followed by another runs at most part_max_latents.
  StreamOptions capped = QuickOptions();
  capped.part_max_latents = 3;
  capped.max_latents = 5;
  stream = FixtureModel().NewStream(capped);
  stream->StartWithFeature(empty);
  stream->QueueParts({empty});
  for (int i = 0; i < 3; ++i) ASSERT_EQ(stream->Next(&chunk), StreamStatus::kLatent) << i;
  EXPECT_EQ(stream->queued_parts(), 1u);
  ASSERT_EQ(stream->Next(&chunk), StreamStatus::kLatent);  // the last part's first latent
  EXPECT_EQ(stream->queued_parts(), 0u);
  for (int i = 0; i < 4; ++i) ASSERT_EQ(stream->Next(&chunk), StreamStatus::kLatent) << i;
  EXPECT_EQ(stream->Next(&chunk), StreamStatus::kLimitReached);  // the last runs max_latents
  capped.part_max_latents = -1;
  EXPECT_THROW(FixtureModel().NewStream(capped), std::invalid_argument);

  // A bad feature is refused and leaves the queue as it was.
  stream->StartWithFeature(empty);
  stream->QueueParts({empty});
  std::vector<float> bad = empty;
  bad[0] = std::numeric_limits<float>::quiet_NaN();
  ExpectError<std::invalid_argument>([&] { stream->QueueParts({empty, bad}); }, {"NaN"});
  EXPECT_EQ(stream->queued_parts(), 1u);
}

TEST(MotionStreamTest, ConfigThatDoesNotMatchTheWeightsIsAClearError) {
  const ModelFiles files = parity::FixtureFiles();
  ModelConfig wider = parity::ConfigFromManifest();
  wider.tae.width *= 2;
  ExpectError<WeightsError>(
      [&] { MotionStreamer::Load(wider, files, parity::FixtureTextTable()); },
      {"tae.pth", "mis-shaped keys",
       "tae.decode_proj.weight: expected [" + std::to_string(wider.tae.width) + ", 16]", "config"});
  ModelConfig deeper = parity::ConfigFromManifest();
  deeper.transformer.layers += 1;
  const std::string missing =
      "transformer.h." + std::to_string(deeper.transformer.layers - 1) + ".attn.scale";
  ExpectError<WeightsError>(
      [&] { MotionStreamer::Load(deeper, files, parity::FixtureTextTable()); },
      {"trans.pth", "missing keys", missing});
  ModelConfig shallower = parity::ConfigFromManifest();
  shallower.head.blocks -= 1;
  ExpectError<WeightsError>(
      [&] { MotionStreamer::Load(shallower, files, parity::FixtureTextTable()); },
      {"unexpected keys", "diff_loss.net.res_blocks." + std::to_string(shallower.head.blocks)});
  ModelConfig other_text = parity::ConfigFromManifest();
  other_text.transformer.text_dim = 512;
  ExpectError<TextEncoderError>(
      [&] { MotionStreamer::Load(other_text, files, parity::FixtureTextTable()); }, {"768", "512"});
  // No entry for the empty prompt: classifier-free guidance cannot run.
  const auto no_empty = std::make_shared<EmbeddingTable>(
      std::map<std::string, std::vector<float>>{{"x", parity::Floats("ar_text_feat")}}, 768, "t");
  ExpectError<TextEncoderError>(
      [&] { MotionStreamer::Load(parity::ConfigFromManifest(), files, no_empty); },
      {"empty prompt", "''"});
  ModelFiles broken = files;
  broken.transformer_weights = files.tae_weights;
  ExpectError<WeightsError>(
      [&] {
        MotionStreamer::Load(parity::ConfigFromManifest(), broken, parity::FixtureTextTable());
      },
      {"no entry 'trans'", "'net'"});
}

TEST(MotionStreamTest, SafetensorsAndConfigFilesLoadTheSameModel) {
  // One safetensors file with both parts, a table file, and a config file naming them.
  const std::string weights = TempPath("model.safetensors");
  StateDict all = ReadTorchCheckpoint(parity::FixtureFiles().tae_weights, "net");
  for (auto& [name, t] : ReadTorchCheckpoint(parity::FixtureFiles().transformer_weights, "trans")) {
    all.emplace("module." + name, t);  // as a DataParallel checkpoint would name them
  }
  WriteSafetensors(weights, all);
  const std::string table = TempPath("table.json");
  parity::FixtureTextTable()->Save(table);
  const ModelConfig c = parity::ConfigFromManifest();
  const ModelFiles f = parity::FixtureFiles();
  const std::string config = TempPath("model.yaml");
  std::ofstream(config) << "format: kinema-model-config\nversion: 1\n"
                        << "tae: {frame_dim: " << c.tae.frame_dim << ", width: " << c.tae.width
                        << ", down_t: " << c.tae.down_t << ", stride_t: 2, depth: " << c.tae.depth
                        << ", dilation_growth_rate: " << c.tae.dilation_growth_rate
                        << ", latent_dim: " << c.tae.latent_dim << ", logvar_clamp: [-30, 20]}\n"
                        << "transformer: {block_size: " << c.transformer.block_size
                        << ", layers: " << c.transformer.layers
                        << ", heads: " << c.transformer.heads
                        << ", embed_dim: " << c.transformer.embed_dim
                        << ", text_dim: " << c.transformer.text_dim << "}\n"
                        << "head: {width: " << c.head.width << ", blocks: " << c.head.blocks
                        << "}\n"
                        << "diffusion: {train_steps: " << c.diffusion.train_steps << "}\n"
                        << "files: {tae_weights: " << weights
                        << ", transformer_weights: " << weights << ", mean: " << f.mean
                        << ", std: " << f.std << ", end_latent: " << f.end_latent << "}\n"
                        << "text_encoder: {kind: table, path: " << table << "}\n";
  const std::unique_ptr<MotionStreamer> model = MotionStreamer::Load(LoadModelBundle(config));
  const FloatArray text({1, c.transformer.text_dim}, parity::Floats("ar_text_feat"));
  const FloatArray prefix = parity::Tensor("ar_prefix");
  EXPECT_EQ(model->TransformerForward(text, prefix).values,
            FixtureModel().TransformerForward(text, prefix).values);
  const FloatArray latents = parity::Tensor("tae_dec7_in", true);
  EXPECT_EQ(model->Decode(latents).values, FixtureModel().Decode(latents).values);
  EXPECT_EQ(model->end_latent(), FixtureModel().end_latent());
  for (const std::string& path : {weights, table, config}) std::remove(path.c_str());
}

TEST(MotionStreamTest, EndLatentDefaultsToTheEncodingOfZeroFrames) {
  ModelFiles files = parity::FixtureFiles();
  files.end_latent.clear();
  const std::unique_ptr<MotionStreamer> model =
      MotionStreamer::Load(parity::ConfigFromManifest(), files, parity::FixtureTextTable());
  const ModelConfig& c = model->config();
  const FloatArray zeros({c.tae.frames_per_latent(), c.tae.frame_dim},
                         std::vector<float>(c.tae.frames_per_latent() * c.tae.frame_dim, 0.0f));
  EXPECT_EQ(model->end_latent(), model->Encode(zeros).mu.values);
}

}  // namespace
}  // namespace kinema::model
