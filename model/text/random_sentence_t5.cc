#include "model/text/random_sentence_t5.h"

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <vector>

#include "model/checkpoint/safetensors.h"
#include "model/kernels/packed_linear.h"
#include "model/text/text_encoder.h"

namespace kinema::model {
namespace {

namespace fs = std::filesystem;

void WriteText(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::trunc);
  out << text;
  if (!out.flush()) throw TextEncoderError(path.string() + ": cannot write");
}

void WriteJson(const fs::path& path, const nlohmann::ordered_json& json) {
  WriteText(path, json.dump(2) + "\n");
}

uint64_t SplitMix(uint64_t* state) {
  uint64_t z = (*state += 0x9e3779b97f4a7c15ull);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

// A [rows, columns] tensor of `dtype`: center + U(-half_width, half_width), row r drawn from
// its own stream of (seed, tensor, r), so rows are filled in parallel with the same result.
TensorData RandomTensor(const TensorSpec& spec, uint64_t seed, float center, float half_width) {
  const int64_t rows = spec.shape.front();
  int64_t columns = 1;
  for (size_t i = 1; i < spec.shape.size(); ++i) columns *= spec.shape[i];
  const int element = DTypeSize(spec.dtype);
  std::vector<uint8_t> bytes(static_cast<size_t>(rows * columns) * element);
  uint64_t name_hash = seed;
  for (char c : spec.name) name_hash = name_hash * 1099511628211ull ^ static_cast<uint8_t>(c);
#pragma omp parallel for schedule(static)
  for (int64_t r = 0; r < rows; ++r) {
    uint64_t state = name_hash ^ (static_cast<uint64_t>(r) * 0xd1b54a32d192ed03ull);
    uint8_t* out = bytes.data() + static_cast<size_t>(r * columns) * element;
    for (int64_t c = 0; c < columns; ++c) {
      const double unit = static_cast<double>(SplitMix(&state) >> 11) * 0x1.0p-53;  // [0, 1)
      const float value = center + half_width * static_cast<float>(2.0 * unit - 1.0);
      if (spec.dtype == DType::kFloat16) {
        const uint16_t half = kernels::FloatToFloat16(value);
        std::memcpy(out + 2 * c, &half, 2);
      } else if (spec.dtype == DType::kBFloat16) {
        const uint16_t half = kernels::FloatToBFloat16(value);
        std::memcpy(out + 2 * c, &half, 2);
      } else {
        std::memcpy(out + 4 * c, &value, 4);
      }
    }
  }
  return TensorData(spec.dtype, spec.shape, std::move(bytes));
}

// Writes `specs` to `path`: names ending in layer_norm.weight are 1 + U(-0.1, 0.1), the others
// U(-a, a) with a = sqrt(3 / fan_in) (fan_in: the last dimension).
void WriteRandomTensors(const fs::path& path, const std::vector<TensorSpec>& specs, uint64_t seed) {
  WriteSafetensors(path.string(), specs, [&](const TensorSpec& spec) {
    const bool norm = spec.name.size() >= 17 &&
                      spec.name.compare(spec.name.size() - 17, 17, "layer_norm.weight") == 0;
    const float fan_in = static_cast<float>(spec.shape.back());
    return norm ? RandomTensor(spec, seed, 1.0f, 0.1f)
                : RandomTensor(spec, seed, 0.0f, std::sqrt(3.0f / fan_in));
  });
}

}  // namespace

T5Config SentenceT5XxlConfig() {
  T5Config c;
  c.vocab_size = 32128;
  c.d_model = 1024;
  c.d_kv = 128;
  c.num_heads = 128;
  c.d_ff = 65536;
  c.num_layers = 24;
  c.relative_attention_num_buckets = 32;
  c.relative_attention_max_distance = 128;
  c.feed_forward_proj = "relu";
  return c;
}

void WriteRandomSentenceT5(const RandomSentenceT5Options& options, const std::string& folder) {
  const T5Config& c = options.encoder;
  const fs::path root(folder);
  std::error_code error;
  fs::create_directories(root / "1_Pooling", error);
  if (error) throw TextEncoderError(folder + ": cannot create the folder: " + error.message());
  if (!fs::copy_file(options.spiece_model, root / "spiece.model",
                     fs::copy_options::overwrite_existing, error)) {
    throw TextEncoderError(options.spiece_model + ": cannot copy the tokenizer into " + folder +
                           ": " + error.message());
  }
  // (A read-only original stays copyable over next time.)
  fs::permissions(root / "spiece.model", fs::perms::owner_read | fs::perms::owner_write,
                  fs::perm_options::add, error);

  nlohmann::ordered_json modules = nlohmann::ordered_json::array();
  const auto add_module = [&](const std::string& path, const std::string& type) {
    const int index = static_cast<int>(modules.size());
    modules.push_back({{"idx", index},
                       {"name", std::to_string(index)},
                       {"path", path},
                       {"type", "sentence_transformers.models." + type}});
  };
  add_module("", "Transformer");
  add_module("1_Pooling", "Pooling");
  if (options.dense_out > 0) add_module("2_Dense", "Dense");
  add_module("3_Normalize", "Normalize");
  WriteJson(root / "modules.json", modules);
  WriteJson(root / "sentence_bert_config.json",
            {{"max_seq_length", options.max_seq_length}, {"do_lower_case", false}});
  WriteJson(root / "tokenizer_config.json", {{"eos_token", "</s>"},
                                             {"unk_token", "<unk>"},
                                             {"pad_token", "<pad>"},
                                             {"model_max_length", 512},
                                             {"tokenizer_class", "T5Tokenizer"}});
  WriteJson(root / "special_tokens_map.json",
            {{"eos_token", "</s>"}, {"unk_token", "<unk>"}, {"pad_token", "<pad>"}});
  const char* dtype_name = options.dtype == DType::kFloat16    ? "float16"
                           : options.dtype == DType::kBFloat16 ? "bfloat16"
                                                               : "float32";
  WriteJson(root / "config.json",
            {{"architectures", {"T5EncoderModel"}},
             {"d_ff", c.d_ff},
             {"d_kv", c.d_kv},
             {"d_model", c.d_model},
             {"eos_token_id", 1},
             {"feed_forward_proj", c.feed_forward_proj},
             {"layer_norm_epsilon", c.layer_norm_epsilon},
             {"model_type", "t5"},
             {"num_heads", c.num_heads},
             {"num_layers", c.num_layers},
             {"pad_token_id", 0},
             {"relative_attention_max_distance", c.relative_attention_max_distance},
             {"relative_attention_num_buckets", c.relative_attention_num_buckets},
             {"torch_dtype", dtype_name},
             {"vocab_size", c.vocab_size}});
  WriteJson(root / "1_Pooling/config.json", {{"word_embedding_dimension", c.d_model},
                                             {"pooling_mode_cls_token", false},
                                             {"pooling_mode_mean_tokens", true},
                                             {"pooling_mode_max_tokens", false},
                                             {"pooling_mode_mean_sqrt_len_tokens", false}});

  const int64_t d = c.d_model;
  const int64_t inner = c.inner_dim();
  const DType t = options.dtype;
  std::vector<TensorSpec> specs = {
      {"shared.weight", t, {c.vocab_size, d}},
      {"encoder.final_layer_norm.weight", t, {d}},
      {"encoder.block.0.layer.0.SelfAttention.relative_attention_bias.weight",
       t,
       {c.relative_attention_num_buckets, c.num_heads}},
  };
  for (int i = 0; i < c.num_layers; ++i) {
    const std::string block = "encoder.block." + std::to_string(i) + ".layer.";
    for (const char* m : {"q", "k", "v"})
      specs.push_back({block + "0.SelfAttention." + m + ".weight", t, {inner, d}});
    specs.push_back({block + "0.SelfAttention.o.weight", t, {d, inner}});
    specs.push_back({block + "0.layer_norm.weight", t, {d}});
    if (c.gated) {
      specs.push_back({block + "1.DenseReluDense.wi_0.weight", t, {c.d_ff, d}});
      specs.push_back({block + "1.DenseReluDense.wi_1.weight", t, {c.d_ff, d}});
    } else {
      specs.push_back({block + "1.DenseReluDense.wi.weight", t, {c.d_ff, d}});
    }
    specs.push_back({block + "1.DenseReluDense.wo.weight", t, {d, c.d_ff}});
    specs.push_back({block + "1.layer_norm.weight", t, {d}});
  }
  WriteRandomTensors(root / "model.safetensors", specs, options.seed);

  if (options.dense_out > 0) {
    fs::create_directories(root / "2_Dense", error);
    if (error) throw TextEncoderError(folder + "/2_Dense: cannot create: " + error.message());
    WriteText(root / "2_Dense/config.json",
              nlohmann::json({{"in_features", c.d_model},
                              {"out_features", options.dense_out},
                              {"bias", false},
                              {"activation_function", "torch.nn.modules.linear.Identity"}})
                  .dump());
    WriteRandomTensors(root / "2_Dense/model.safetensors",
                       {{"linear.weight", t, {options.dense_out, d}}}, options.seed + 1);
  }
}

}  // namespace kinema::model
