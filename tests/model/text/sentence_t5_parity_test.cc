// Sentence-T5 against the reference implementation (Hugging Face transformers' T5EncoderModel
// and sentence-transformers' Pooling, Dense and Normalize) on the fixture set: token ids, the
// relative position buckets, each stage of every prompt, a padded batch, the untruncated long
// prompt and the debug intermediates, with the bounds of the fixture README.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "model/checkpoint/tensor_reader.h"
#include "model/text/t5_encoder.h"
#include "tests/model/text/sentence_t5_fixture.h"

namespace kinema::model::st5 {
namespace {

namespace fs = std::filesystem;

std::string Tag(const nlohmann::json& prompt) { return prompt.at("tag").get<std::string>(); }

// Compares every stage of `stages` with the arrays `prefix`_{last_hidden_state, ...} and their
// _f64 twins; hidden states only where `mask` is 1.
void ExpectStagesMatch(const SentenceT5Stages& stages, const std::string& prefix,
                       const std::vector<int>& mask) {
  const Tolerance bound;
  const int d = Encoder().encoder().config().d_model;
  for (const std::string suffix : {"", "_f64"}) {
    const std::string what = prefix + " (" + (suffix.empty() ? "float32" : "float64") + ")";
    const double hidden =
        MaxAbsDiff(stages.last_hidden_state,
                   Array(prefix + "_last_hidden_state" + suffix).ToDoubles(), d, mask);
    const double pooled =
        MaxAbsDiff(stages.mean_pooled, Array(prefix + "_mean_pooled" + suffix).ToDoubles());
    const double dense = MaxAbsDiff(stages.dense, Array(prefix + "_dense" + suffix).ToDoubles());
    const double embedding =
        MaxAbsDiff(stages.embedding, Array(prefix + "_embedding" + suffix).ToDoubles());
    EXPECT_LE(hidden, bound.last_hidden_state) << what << " last_hidden_state";
    EXPECT_LE(pooled, bound.mean_pooled) << what << " mean_pooled";
    EXPECT_LE(dense, bound.dense) << what << " dense";
    EXPECT_LE(embedding, bound.embedding) << what << " embedding";
    std::printf("%-22s max|ours - ref|: hidden %.2e  pooled %.2e  dense %.2e  embedding %.2e\n",
                what.c_str(), hidden, pooled, dense, embedding);
  }
}

TEST(SentenceT5Parity, TokenIdsMatchForEveryPrompt) {
  ASSERT_FALSE(Prompts().empty());
  const T5Tokenizer& tokenizer = Encoder().tokenizer();
  for (const auto& prompt : Prompts()) {
    const std::string text = prompt.at("text").get<std::string>();
    const std::vector<int> ids = tokenizer.Encode(text);
    EXPECT_EQ(ids, prompt.at("input_ids").get<std::vector<int>>()) << Tag(prompt);
    EXPECT_EQ(ids, Ints(Tag(prompt) + "_input_ids")) << Tag(prompt);
    // The reference lists an unknown run by its text ("VE"); ours by its piece, <unk>.
    std::vector<std::string> pieces = prompt.at("pieces").get<std::vector<std::string>>();
    for (size_t i = 0; i < std::min(pieces.size(), ids.size()); ++i) {
      if (ids[i] == T5Tokenizer::kUnk) pieces[i] = "<unk>";
    }
    EXPECT_EQ(tokenizer.Pieces(ids), pieces) << Tag(prompt);
    EXPECT_EQ(StripPythonWhitespace(text), prompt.at("stripped").get<std::string>()) << Tag(prompt);
    EXPECT_EQ(std::vector<int>(ids.size(), 1), Ints(Tag(prompt) + "_attention_mask"))
        << Tag(prompt);
  }
}

TEST(SentenceT5Parity, RelativePositionBucketsMatchTheTable) {
  const T5Config& config = Encoder().encoder().config();
  const NpyArray table = Array("relative_position_bucket_table");
  ASSERT_EQ(table.shape.size(), 2u);
  ASSERT_EQ(table.shape[0], 2);
  const std::vector<double> values = table.ToDoubles();
  const int64_t n = table.shape[1];
  for (int64_t i = 0; i < n; ++i) {
    const int relative = static_cast<int>(values[i]);
    ASSERT_EQ(RelativePositionBucket(relative, config.relative_attention_num_buckets,
                                     config.relative_attention_max_distance),
              static_cast<int>(values[n + i]))
        << "relative position " << relative;
  }
}

TEST(SentenceT5Parity, DebugIntermediatesOfTheLongPrompt) {
  const std::string tag = Manifest().at("debug_prompt").at("tag").get<std::string>();
  const std::vector<int> ids = Ints(tag + "_input_ids");
  const std::vector<int> mask = Ints(tag + "_attention_mask");
  const int length = static_cast<int>(ids.size());
  const T5Encoder& encoder = Encoder().encoder();
  const T5Config& config = encoder.config();

  EXPECT_LE(MaxAbsDiff(encoder.Embed(ids), Array("debug_embeddings").ToDoubles()), 0.0);
  EXPECT_LE(MaxAbsDiff(encoder.PositionBias(length), Array("debug_position_bias").ToDoubles()),
            0.0);
  const std::vector<int> buckets = Ints("debug_relative_position_bucket");
  ASSERT_EQ(buckets.size(), static_cast<size_t>(length) * length);
  for (int i = 0; i < length; ++i) {
    for (int j = 0; j < length; ++j) {
      ASSERT_EQ(RelativePositionBucket(j - i, config.relative_attention_num_buckets,
                                       config.relative_attention_max_distance),
                buckets[static_cast<size_t>(i) * length + j])
          << i << ", " << j;
    }
  }
  std::vector<std::vector<float>> blocks;
  encoder.Forward(ids, mask, 1, length, 2, &blocks);
  const NpyArray reference = Array("debug_block_outputs");
  ASSERT_EQ(reference.shape.front(), config.num_layers);
  ASSERT_EQ(blocks.size(), static_cast<size_t>(config.num_layers));
  const std::vector<double> all = reference.ToDoubles();
  const size_t per_block = all.size() / config.num_layers;
  for (int b = 0; b < config.num_layers; ++b) {
    const std::vector<double> block(all.begin() + b * per_block, all.begin() + (b + 1) * per_block);
    EXPECT_LE(MaxAbsDiff(blocks[b], block), Tolerance().last_hidden_state) << "block " << b;
  }
}

TEST(SentenceT5Parity, EveryStageOfEveryPrompt) {
  for (const auto& prompt : Prompts()) {
    const std::string tag = Tag(prompt);
    const std::vector<int> ids = Ints(tag + "_input_ids");
    const std::vector<int> mask = Ints(tag + "_attention_mask");
    const SentenceT5Stages stages = Encoder().Run(ids, mask, 1, static_cast<int>(ids.size()));
    ExpectStagesMatch(stages, tag, mask);
    // Encode (what the generation node calls) is the same computation from the text.
    EXPECT_EQ(Encoder().Encode(prompt.at("text").get<std::string>()), stages.embedding) << tag;
  }
}

TEST(SentenceT5Parity, PaddedBatch) {
  const NpyArray ids_array = Array("batch_input_ids");
  ASSERT_EQ(ids_array.shape.size(), 2u);
  const int batch = static_cast<int>(ids_array.shape[0]);
  const int length = static_cast<int>(ids_array.shape[1]);
  const std::vector<int> ids = Ints("batch_input_ids");
  const std::vector<int> mask = Ints("batch_attention_mask");
  ExpectStagesMatch(Encoder().Run(ids, mask, batch, length), "batch", mask);
  // Each row is the prompt the manifest names, padded.
  const std::vector<int> which = Ints("batch_prompt_indices");
  ASSERT_EQ(which.size(), static_cast<size_t>(batch));
  for (int b = 0; b < batch; ++b) {
    const std::vector<int> own = Prompts().at(which[b]).at("input_ids").get<std::vector<int>>();
    for (int t = 0; t < length; ++t) {
      const size_t at = static_cast<size_t>(b) * length + t;
      EXPECT_EQ(ids[at], t < static_cast<int>(own.size()) ? own[t] : T5Tokenizer::kPad);
      EXPECT_EQ(mask[at], t < static_cast<int>(own.size()) ? 1 : 0);
    }
  }
}

TEST(SentenceT5Parity, UntruncatedLongPrompt) {
  const std::vector<int> ids = Ints("long_full_input_ids");
  const std::vector<int> mask = Ints("long_full_attention_mask");
  ExpectStagesMatch(Encoder().Run(ids, mask, 1, static_cast<int>(ids.size())), "long_full", mask);
}

// The folder's pytorch_model.bin files give the same encoder as its model.safetensors files.
TEST(SentenceT5Parity, TorchFilesGiveTheSameEncoder) {
  const fs::path copy = fs::temp_directory_path() / ("st5_torch_only_" + std::to_string(getpid()));
  fs::remove_all(copy);
  for (const auto& entry : fs::recursive_directory_iterator(ModelDir())) {
    const fs::path relative = fs::relative(entry.path(), ModelDir());
    if (entry.is_directory()) {
      fs::create_directories(copy / relative);
    } else if (relative.filename() != "model.safetensors") {
      fs::create_directories((copy / relative).parent_path());
      fs::create_symlink(entry.path(), copy / relative);
    }
  }
  const auto torch_only = SentenceT5Encoder::Load(copy.string(), 2);
  fs::remove_all(copy);
  for (const auto& prompt : Prompts()) {
    const std::string text = prompt.at("text").get<std::string>();
    EXPECT_EQ(torch_only->Encode(text), Encoder().Encode(text)) << Tag(prompt);
  }
}

}  // namespace
}  // namespace kinema::model::st5
