// Loading a sentence-transformers folder: every missing or mismatched file or tensor is an
// error naming it; 16-bit weights stay in 16 bits and still give the reference's features.
// Each case edits a copy of the fixture folder (ST5_FIXTURES, default ../shared/fixtures/
// sentence_t5).
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include "model/checkpoint/safetensors.h"
#include "model/kernels/packed_linear.h"
#include "model/text/random_sentence_t5.h"
#include "tests/model/text/sentence_t5_fixture.h"

namespace kinema::model::st5 {
namespace {

namespace fs = std::filesystem;

// A writable copy of the fixture's model folder, removed at the end of the test.
class FolderCopy {
 public:
  FolderCopy() : path_(fs::temp_directory_path() / ("st5_folder_" + std::to_string(getpid()))) {
    fs::remove_all(path_);
    fs::copy(ModelDir(), path_, fs::copy_options::recursive);
    for (const auto& entry : fs::recursive_directory_iterator(path_)) {
      fs::permissions(entry.path(), fs::perms::owner_write, fs::perm_options::add);
    }
    fs::permissions(path_, fs::perms::owner_write, fs::perm_options::add);
  }
  ~FolderCopy() { fs::remove_all(path_); }
  const fs::path& path() const { return path_; }
  void Write(const std::string& relative, const std::string& text) const {
    std::ofstream(path_ / relative, std::ios::trunc) << text;
  }
  void EditJson(const std::string& relative, const std::function<void(nlohmann::json&)>& edit) {
    nlohmann::json json = ReadJsonFile((path_ / relative).string());
    edit(json);
    Write(relative, json.dump(2));
  }

 private:
  fs::path path_;
};

// Loading `folder` fails with a message holding every one of `needles`.
void ExpectLoadFails(const fs::path& folder, const std::vector<std::string>& needles) {
  try {
    SentenceT5Encoder::Load(folder.string(), 1);
    ADD_FAILURE() << "loaded " << folder;
  } catch (const std::exception& e) {
    const std::string message = e.what();
    for (const std::string& needle : needles)
      EXPECT_NE(message.find(needle), std::string::npos) << "'" << needle << "' in: " << message;
  }
}

TEST(SentenceT5Folder, LoadsAndDescribesItself) {
  const SentenceT5Encoder& encoder = Encoder();
  const T5Config& config = encoder.encoder().config();
  EXPECT_EQ(encoder.dim(), ReadJsonFile(ModelDir() + "/2_Dense/config.json")["out_features"]);
  EXPECT_EQ(config.d_model, ReadJsonFile(ModelDir() + "/config.json")["d_model"]);
  EXPECT_EQ(encoder.tokenizer().max_seq_length(),
            ReadJsonFile(ModelDir() + "/sentence_bert_config.json")["max_seq_length"]);
  EXPECT_NE(encoder.name().find("sentence-t5"), std::string::npos) << encoder.name();
  EXPECT_NE(encoder.name().find("float32 weights"), std::string::npos) << encoder.name();
  // The folder's name, also when given with a trailing slash.
  const std::string folder_name = fs::path(ModelDir()).filename().string();
  EXPECT_NE(SentenceT5Encoder::Load(ModelDir() + "/", 1)
                ->name()
                .find("sentence-t5 " + folder_name + " ("),
            std::string::npos);
  const std::vector<float> feature = encoder.Encode("a person waves");
  double norm = 0.0;
  for (float v : feature) norm += v * v;
  EXPECT_NEAR(norm, 1.0, 1e-5);
  // Paused before each of the four linear layers of every block, with the same result.
  int pauses = 0;
  EXPECT_EQ(encoder.EncodePausing("a person waves", [&] { ++pauses; }), feature);
  EXPECT_EQ(pauses, 4 * config.num_layers);
}

TEST(SentenceT5Folder, MissingFilesAreNamed) {
  for (const std::string file : {"modules.json", "config.json", "spiece.model",
                                 "1_Pooling/config.json", "2_Dense/config.json"}) {
    FolderCopy copy;
    fs::remove(copy.path() / file);
    ExpectLoadFails(copy.path(), {file});
  }
  FolderCopy copy;
  fs::remove(copy.path() / "model.safetensors");
  fs::remove(copy.path() / "pytorch_model.bin");
  ExpectLoadFails(copy.path(), {"model.safetensors", "pytorch_model.bin", "missing"});
  ExpectLoadFails(copy.path() / "no_such_folder", {"no_such_folder", "not a folder"});
}

TEST(SentenceT5Folder, MismatchedTensorsAreNamed) {
  FolderCopy copy;
  StateDict tensors = ReadSafetensors((copy.path() / "model.safetensors").string());
  const std::string wo = "encoder.block.1.layer.1.DenseReluDense.wo.weight";
  ASSERT_TRUE(tensors.count(wo)) << "fixture naming changed";
  tensors.erase("encoder.final_layer_norm.weight");
  const TensorData& w = tensors.at(wo);
  std::vector<float> values = w.ToFloats();
  values.resize(values.size() - w.shape()[0]);
  tensors[wo] = TensorData::FromFloats({w.shape()[0], w.shape()[1] - 1}, values);
  tensors["encoder.block.0.extra.weight"] = TensorData::FromFloats({2}, {1.0f, 2.0f});
  WriteSafetensors((copy.path() / "model.safetensors").string(), tensors);
  ExpectLoadFails(copy.path(), {"model.safetensors", "missing keys", "final_layer_norm",
                                "mis-shaped", wo, "unexpected", "encoder.block.0.extra.weight"});
}

TEST(SentenceT5Folder, MismatchedSettingsAreNamed) {
  {
    FolderCopy copy;
    copy.EditJson("config.json", [](nlohmann::json& j) { j.erase("d_kv"); });
    ExpectLoadFails(copy.path(), {"config.json", "d_kv"});
  }
  {
    FolderCopy copy;
    copy.EditJson("config.json", [](nlohmann::json& j) { j["num_layers"] = 3; });
    ExpectLoadFails(copy.path(), {"model.safetensors", "missing keys", "encoder.block.2."});
  }
  {
    FolderCopy copy;
    copy.EditJson("config.json", [](nlohmann::json& j) {
      j["feed_forward_proj"] = "gated-banana";
      j.erase("dense_act_fn");
      j.erase("is_gated_act");
    });
    ExpectLoadFails(copy.path(), {"config.json", "banana", "not supported"});
  }
  {
    FolderCopy copy;
    copy.EditJson("1_Pooling/config.json", [](nlohmann::json& j) {
      j["pooling_mode_mean_tokens"] = false;
      j["pooling_mode_cls_token"] = true;
    });
    ExpectLoadFails(copy.path(), {"1_Pooling/config.json", "pooling_mode_mean_tokens"});
  }
  {
    FolderCopy copy;
    copy.EditJson("2_Dense/config.json", [](nlohmann::json& j) { j["in_features"] = 7; });
    ExpectLoadFails(copy.path(), {"2_Dense/config.json", "in_features"});
  }
  {
    FolderCopy copy;
    copy.EditJson("2_Dense/config.json", [](nlohmann::json& j) { j["bias"] = true; });
    ExpectLoadFails(copy.path(), {"2_Dense", "linear.bias"});
  }
  {
    FolderCopy copy;
    copy.EditJson("modules.json", [](nlohmann::json& j) {
      j[1]["type"] = "sentence_transformers.models.WordEmbeddings";
    });
    ExpectLoadFails(copy.path(), {"modules.json", "WordEmbeddings", "not supported"});
  }
  {
    FolderCopy copy;
    copy.Write("modules.json", "[{\"type\": ");
    ExpectLoadFails(copy.path(), {"modules.json", "not valid JSON"});
  }
  {
    FolderCopy copy;
    copy.Write("spiece.model", "not a sentencepiece model");
    ExpectLoadFails(copy.path(), {"spiece.model"});
  }
}

// Weights stored in float16 (as sentence-t5-xxl's are) are held in 16 bits, and the features
// stay within what rounding the weights to float16 moves them.
TEST(SentenceT5Folder, Float16WeightsStayInSixteenBits) {
  FolderCopy copy;
  for (const std::string file : {"model.safetensors", "2_Dense/model.safetensors"}) {
    StateDict tensors = ReadSafetensors((copy.path() / file).string());
    for (auto& [name, tensor] : tensors) {
      const std::vector<float> values = tensor.ToFloats();
      std::vector<uint8_t> bytes(values.size() * 2);
      for (size_t i = 0; i < values.size(); ++i) {
        const uint16_t half = kernels::FloatToFloat16(values[i]);
        std::memcpy(bytes.data() + 2 * i, &half, 2);
      }
      tensor = TensorData(DType::kFloat16, tensor.shape(), std::move(bytes));
    }
    WriteSafetensors((copy.path() / file).string(), tensors);
  }
  const auto half = SentenceT5Encoder::Load(copy.path().string(), 2);
  EXPECT_EQ(half->encoder().precision(), kernels::WeightPrecision::kFloat16);
  EXPECT_NE(half->name().find("float16 weights"), std::string::npos) << half->name();
  EXPECT_LT(half->weight_bytes(), Encoder().weight_bytes() * 0.55);
  for (const auto& prompt : Prompts()) {
    const std::string text = prompt.at("text").get<std::string>();
    const std::vector<float> a = half->Encode(text);
    const std::vector<float> b = Encoder().Encode(text);
    double dot = 0.0;
    for (size_t i = 0; i < a.size(); ++i) dot += a[i] * b[i];
    EXPECT_GT(dot, 0.999) << prompt.at("tag");  // cosine of unit vectors
  }
}

// A folder of the other kind (T5 v1.1's gated-gelu feed-forward, bfloat16 weights, other sizes),
// as WriteRandomSentenceT5 writes it: it loads as what it says, and a prompt in a padded batch
// gives what it gives alone.
TEST(SentenceT5Folder, GatedBFloat16FolderLoadsAndPaddingChangesNothing) {
  const fs::path folder = fs::temp_directory_path() / ("st5_gated_" + std::to_string(getpid()));
  RandomSentenceT5Options options;
  options.encoder.vocab_size = 400;
  options.encoder.d_model = 48;
  options.encoder.d_kv = 8;
  options.encoder.num_heads = 3;  // inner 24, not d_model
  options.encoder.d_ff = 72;
  options.encoder.num_layers = 3;
  options.encoder.relative_attention_num_buckets = 16;
  options.encoder.relative_attention_max_distance = 40;
  options.encoder.feed_forward_proj = "gated-gelu";
  options.encoder.gated = true;
  options.dense_out = 20;
  options.max_seq_length = 16;
  options.dtype = DType::kBFloat16;
  options.spiece_model = ModelDir() + "/spiece.model";
  WriteRandomSentenceT5(options, folder.string());
  const auto encoder = SentenceT5Encoder::Load(folder.string(), 2);
  fs::remove_all(folder);
  const T5Config& config = encoder->encoder().config();
  EXPECT_TRUE(config.gated);
  EXPECT_EQ(config.activation, T5Activation::kGeluTanh) << "gated-gelu is gelu_new";
  EXPECT_EQ(config.num_layers, 3);
  EXPECT_EQ(encoder->encoder().precision(), kernels::WeightPrecision::kBFloat16);
  EXPECT_EQ(encoder->dim(), 20);
  EXPECT_EQ(encoder->tokenizer().max_seq_length(), 16);

  const std::vector<std::string> texts = {
      "a person waves", "",
      "walks forward, turns left and sits down slowly, then stands up and waves with both "
      "hands again"};
  std::vector<std::vector<int>> ids;
  int length = 0;
  for (const std::string& text : texts) {
    ids.push_back(encoder->tokenizer().Encode(text));
    length = std::max(length, static_cast<int>(ids.back().size()));
  }
  EXPECT_EQ(ids.back().size(), 16u) << "truncated to max_seq_length";
  std::vector<int> batch_ids, mask;
  for (const auto& row : ids) {
    for (int t = 0; t < length; ++t) {
      batch_ids.push_back(t < static_cast<int>(row.size()) ? row[t] : T5Tokenizer::kPad);
      mask.push_back(t < static_cast<int>(row.size()) ? 1 : 0);
    }
  }
  const SentenceT5Stages batch =
      encoder->Run(batch_ids, mask, static_cast<int>(texts.size()), length);
  for (size_t b = 0; b < texts.size(); ++b) {
    const std::vector<float> alone = encoder->Encode(texts[b]);
    double norm = 0.0;
    for (int i = 0; i < encoder->dim(); ++i) {
      EXPECT_NEAR(batch.embedding[b * encoder->dim() + i], alone[i], 1e-5) << texts[b];
      norm += alone[i] * alone[i];
    }
    EXPECT_NEAR(norm, 1.0, 1e-5);
  }
}

}  // namespace
}  // namespace kinema::model::st5
