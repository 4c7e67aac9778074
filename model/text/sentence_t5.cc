#include "model/text/sentence_t5.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "model/checkpoint/tensor_reader.h"

namespace kinema::model {
namespace {

namespace fs = std::filesystem;

constexpr char kTransformer[] = "sentence_transformers.models.Transformer";
constexpr char kPooling[] = "sentence_transformers.models.Pooling";
constexpr char kDense[] = "sentence_transformers.models.Dense";
constexpr char kNormalize[] = "sentence_transformers.models.Normalize";
constexpr char kIdentity[] = "torch.nn.modules.linear.Identity";
constexpr char kTanh[] = "torch.nn.modules.activation.Tanh";

nlohmann::json ReadJson(const fs::path& path, const std::string& what) {
  std::ifstream in(path);
  if (!in) throw TextEncoderError(path.string() + ": missing (" + what + ")");
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw TextEncoderError(path.string() + ": not valid JSON: " + e.what());
  }
}

// The module's weights: model.safetensors if there is one, else pytorch_model.bin.
TensorReader OpenModuleWeights(const fs::path& folder) {
  for (const char* name : {"model.safetensors", "pytorch_model.bin"}) {
    if (fs::is_regular_file(folder / name)) return TensorReader::Open((folder / name).string(), "");
  }
  throw TextEncoderError((folder / "model.safetensors").string() + ": missing (and no " +
                         (folder / "pytorch_model.bin").string() + " either): the weights");
}

// max_seq_length from sentence_bert_config.json, else the tokenizer's model_max_length.
int MaxSeqLength(const fs::path& folder) {
  const fs::path bert = folder / "sentence_bert_config.json";
  if (fs::exists(bert)) {
    const nlohmann::json json = ReadJson(bert, "the Transformer module's settings");
    if (json.value("do_lower_case", false)) {
      throw TextEncoderError(bert.string() +
                             ": do_lower_case true is not supported (sentence-T5 keeps case)");
    }
    if (json.contains("max_seq_length") && !json["max_seq_length"].is_null()) {
      if (!json["max_seq_length"].is_number_integer() || json["max_seq_length"].get<int>() < 1)
        throw TextEncoderError(bert.string() + ": max_seq_length must be a positive integer");
      return json["max_seq_length"].get<int>();
    }
  }
  const fs::path tokenizer = folder / "tokenizer_config.json";
  if (fs::exists(tokenizer)) {
    const nlohmann::json json = ReadJson(tokenizer, "the tokenizer's settings");
    if (json.contains("model_max_length") && json["model_max_length"].is_number_integer() &&
        json["model_max_length"].get<int64_t>() >= 1 &&
        json["model_max_length"].get<int64_t>() <= 1 << 20) {
      return json["model_max_length"].get<int>();
    }
  }
  throw TextEncoderError(bert.string() + ": missing, or without max_seq_length (and " +
                         tokenizer.string() + " gives no model_max_length)");
}

// Checks that 1_Pooling/config.json asks for mean pooling and nothing else.
void CheckPooling(const fs::path& folder) {
  const fs::path path = folder / "config.json";
  const nlohmann::json json = ReadJson(path, "the Pooling module's settings");
  if (!json.is_object() || !json.value("pooling_mode_mean_tokens", false)) {
    throw TextEncoderError(path.string() +
                           ": pooling_mode_mean_tokens must be true (sentence-T5 pools the mean)");
  }
  for (const auto& [key, value] : json.items()) {
    if (key != "pooling_mode_mean_tokens" && key.rfind("pooling_mode_", 0) == 0 &&
        value.is_boolean() && value.get<bool>()) {
      throw TextEncoderError(path.string() + ": " + key +
                             " is not supported (only mean pooling is)");
    }
  }
}

}  // namespace

std::shared_ptr<const SentenceT5Encoder> SentenceT5Encoder::Load(const std::string& folder,
                                                                 int threads) {
  const fs::path root(folder);
  if (!fs::is_directory(root))
    throw TextEncoderError(folder + ": not a folder (a sentence-transformers model folder)");
  const nlohmann::json modules = ReadJson(root / "modules.json", "the list of modules");
  if (!modules.is_array() || modules.empty())
    throw TextEncoderError((root / "modules.json").string() + ": not a list of modules");

  std::shared_ptr<SentenceT5Encoder> result(new SentenceT5Encoder());
  result->folder_ = folder;
  result->threads_ = std::max(1, threads);
  int width = 0;
  bool pooled = false;
  for (size_t i = 0; i < modules.size(); ++i) {
    const nlohmann::json& module = modules[i];
    const std::string where = (root / "modules.json").string() + ": module " + std::to_string(i);
    if (!module.is_object() || !module.contains("type") || !module["type"].is_string())
      throw TextEncoderError(where + " has no \"type\"");
    const std::string type = module["type"].get<std::string>();
    const fs::path path = root / module.value("path", std::string());
    const auto expect_order = [&](bool ok, const std::string& rule) {
      if (!ok) throw TextEncoderError(where + " (" + type + "): " + rule);
    };
    if (type == kTransformer) {
      expect_order(i == 0, "the Transformer must be the first module");
      const T5Config config = T5Config::Load((path / "config.json").string());
      result->tokenizer_ =
          std::make_unique<T5Tokenizer>((path / "spiece.model").string(), MaxSeqLength(path));
      if (result->tokenizer_->vocabulary_size() > config.vocab_size) {
        throw TextEncoderError((path / "spiece.model").string() + ": " +
                               std::to_string(result->tokenizer_->vocabulary_size()) +
                               " pieces, more than the encoder's vocab_size " +
                               std::to_string(config.vocab_size));
      }
      TensorReader weights = OpenModuleWeights(path);
      result->encoder_ = std::make_unique<T5Encoder>(config, weights);
      width = config.d_model;
    } else if (type == kPooling) {
      expect_order(result->encoder_ && !pooled, "Pooling must follow the Transformer, once");
      CheckPooling(path);
      pooled = true;
    } else if (type == kDense) {
      expect_order(pooled && !result->normalize_, "a Dense must follow Pooling");
      const nlohmann::json config = ReadJson(path / "config.json", "the Dense module's settings");
      const std::string config_file = (path / "config.json").string();
      if (!config.is_object() || !config.contains("in_features") ||
          !config.contains("out_features") || !config["in_features"].is_number_integer() ||
          !config["out_features"].is_number_integer() || config["out_features"].get<int>() < 1) {
        throw TextEncoderError(config_file + ": needs integer in_features and out_features");
      }
      if (config["in_features"].get<int>() != width) {
        throw TextEncoderError(config_file + ": in_features " + config["in_features"].dump() +
                               " does not match the " + std::to_string(width) +
                               " values the module before gives");
      }
      const int out = config["out_features"].get<int>();
      const bool bias = config.value("bias", true);
      const std::string activation = config.value("activation_function", std::string(kTanh));
      if (activation != kIdentity && activation != kTanh) {
        throw TextEncoderError(config_file + ": activation_function '" + activation +
                               "' is not supported (" + kIdentity + " or " + kTanh + ")");
      }
      TensorReader weights = OpenModuleWeights(path);
      std::vector<ExpectedTensor> expected = {{"linear.weight", {out, width}}};
      if (bias) expected.push_back({"linear.bias", {out}});
      CheckTensorShapes(weights.shapes(), expected, weights.path() + " (Dense)");
      Dense dense;
      dense.linear = PackStoredWeight(weights.Take("linear.weight"));
      if (bias) dense.bias = weights.Take("linear.bias").ToFloats();
      dense.tanh = activation == kTanh;
      result->dense_.push_back(std::move(dense));
      width = out;
    } else if (type == kNormalize) {
      expect_order(pooled && i + 1 == modules.size(), "Normalize must be the last module");
      result->normalize_ = true;
    } else {
      throw TextEncoderError(where + ": module type '" + type + "' is not supported (" +
                             kTransformer + ", " + kPooling + ", " + kDense + ", " + kNormalize +
                             ")");
    }
  }
  if (!result->encoder_ || !pooled) {
    throw TextEncoderError((root / "modules.json").string() +
                           ": needs a Transformer and a Pooling module");
  }
  result->dim_ = width;
  return result;
}

SentenceT5Stages SentenceT5Encoder::Run(const std::vector<int>& ids, const std::vector<int>& mask,
                                        int batch, int length, const EncodePause& pause) const {
  SentenceT5Stages stages;
  stages.last_hidden_state = encoder_->Forward(ids, mask, batch, length, threads_, nullptr, pause);
  const int d = encoder_->config().d_model;
  stages.mean_pooled.assign(static_cast<size_t>(batch) * d, 0.0f);
  for (int b = 0; b < batch; ++b) {
    float* pooled = stages.mean_pooled.data() + static_cast<size_t>(b) * d;
    float count = 0.0f;
    for (int t = 0; t < length; ++t) {
      if (!mask[static_cast<size_t>(b) * length + t]) continue;
      count += 1.0f;
      const float* h = stages.last_hidden_state.data() + (static_cast<size_t>(b) * length + t) * d;
      for (int i = 0; i < d; ++i) pooled[i] += h[i];
    }
    const float divisor = std::max(count, 1e-9f);
    for (int i = 0; i < d; ++i) pooled[i] /= divisor;
  }
  std::vector<float> x = stages.mean_pooled;
  int width = d;
  for (const Dense& dense : dense_) {
    const int out = dense.linear.out_features();
    std::vector<float> y(static_cast<size_t>(batch) * out);
    dense.linear.Apply(x.data(), batch, width, y.data(), out,
                       dense.bias.empty() ? nullptr : dense.bias.data(), threads_);
    if (dense.tanh) {
      for (float& v : y) v = std::tanh(v);
    }
    x = std::move(y);
    width = out;
  }
  stages.dense = x;
  if (normalize_) {
    for (int b = 0; b < batch; ++b) {
      float* row = x.data() + static_cast<size_t>(b) * width;
      double sum = 0.0;
      for (int i = 0; i < width; ++i) sum += static_cast<double>(row[i]) * row[i];
      const float norm = std::max(static_cast<float>(std::sqrt(sum)), 1e-12f);
      for (int i = 0; i < width; ++i) row[i] /= norm;
    }
  }
  stages.embedding = std::move(x);
  return stages;
}

std::vector<float> SentenceT5Encoder::Encode(const std::string& text) const {
  return EncodePausing(text, {});
}

std::vector<float> SentenceT5Encoder::EncodePausing(const std::string& text,
                                                    const EncodePause& pause) const {
  const std::vector<int> ids = tokenizer_->Encode(text);
  const std::vector<int> mask(ids.size(), 1);
  return Run(ids, mask, 1, static_cast<int>(ids.size()), pause).embedding;
}

size_t SentenceT5Encoder::weight_bytes() const {
  size_t bytes = encoder_->weight_bytes();
  for (const Dense& dense : dense_) bytes += dense.linear.weight_bytes() + 4 * dense.bias.size();
  return bytes;
}

std::string SentenceT5Encoder::name() const {
  const T5Config& c = encoder_->config();
  fs::path folder = fs::path(folder_).lexically_normal();
  if (folder.filename().empty()) folder = folder.parent_path();  // "dir/"
  return "sentence-t5 " + folder.filename().string() + " (" + std::to_string(c.num_layers) +
         " layers, d_model " + std::to_string(c.d_model) + ", " +
         kernels::WeightPrecisionName(encoder_->precision()) + " weights, " + std::to_string(dim_) +
         "-d output)";
}

void SentenceT5Encoder::PrintVocabulary(std::ostream& out) const {
  out << name() << ": any text, as SentencePiece pieces of a vocabulary of "
      << tokenizer_->vocabulary_size() << "; a prompt longer than " << tokenizer_->max_seq_length()
      << " tokens is truncated\n";
}

}  // namespace kinema::model
