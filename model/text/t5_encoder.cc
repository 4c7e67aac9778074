#include "model/text/t5_encoder.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "model/text/text_encoder.h"

namespace kinema::model {
namespace {

using kernels::PackedLinear;
using kernels::WeightPrecision;

struct ActivationName {
  const char* name;
  T5Activation activation;
};
constexpr ActivationName kActivations[] = {
    {"relu", T5Activation::kRelu},          {"gelu", T5Activation::kGelu},
    {"gelu_new", T5Activation::kGeluTanh},  {"gelu_pytorch_tanh", T5Activation::kGeluTanh},
    {"gelu_fast", T5Activation::kGeluTanh}, {"silu", T5Activation::kSilu},
    {"swish", T5Activation::kSilu},
};

T5Activation ParseActivation(const std::string& name, const std::string& where) {
  for (const auto& a : kActivations) {
    if (name == a.name) return a.activation;
  }
  std::string known;
  for (const auto& a : kActivations) known += std::string(known.empty() ? "" : ", ") + a.name;
  throw TextEncoderError(where + ": activation '" + name +
                         "' is not supported (supported: " + known + ")");
}

float Activate(T5Activation activation, float x) {
  switch (activation) {
    case T5Activation::kRelu:
      return x > 0.0f ? x : 0.0f;
    case T5Activation::kGelu:
      return 0.5f * x * (1.0f + std::erf(x * 0.70710678118654752f));
    case T5Activation::kGeluTanh:
      return 0.5f * x * (1.0f + std::tanh(0.79788456080286536f * (x + 0.044715f * x * x * x)));
    case T5Activation::kSilu:
      return x / (1.0f + std::exp(-x));
  }
  return x;
}

bool IsFloating(DType dtype) {
  return dtype == DType::kFloat32 || dtype == DType::kFloat64 || dtype == DType::kFloat16 ||
         dtype == DType::kBFloat16;
}

// Takes tensor `name` from `weights` and checks that it holds floating-point numbers.
TensorData TakeFloating(TensorReader& weights, const std::string& name) {
  TensorData tensor = weights.Take(name);
  if (!IsFloating(tensor.dtype())) {
    throw WeightsError(weights.path() + ": tensor '" + name + "' is " + DTypeName(tensor.dtype()) +
                       ", expected floating point");
  }
  return tensor;
}

// One packed linear from the row-major [out, in] weights of `names`, stacked in order.
PackedLinear PackStacked(TensorReader& weights, const std::vector<std::string>& names,
                         WeightPrecision* precision) {
  std::vector<TensorData> parts;
  for (const std::string& name : names) parts.push_back(TakeFloating(weights, name));
  const DType dtype = parts.front().dtype();
  *precision = StoredPrecision(dtype);
  if (parts.size() == 1) return PackStoredWeight(parts.front());
  const int64_t in = parts.front().shape()[1];
  int64_t out = 0;
  std::vector<uint8_t> stacked;
  for (TensorData& part : parts) {
    if (part.dtype() != dtype) {
      throw WeightsError(weights.path() + ": " + names.front() +
                         " and the tensors stacked with it differ in dtype");
    }
    out += part.shape()[0];
    stacked.insert(stacked.end(), part.data(), part.data() + part.nbytes());
    part = TensorData();  // released as soon as copied
  }
  return PackStoredWeight(TensorData(dtype, {out, in}, std::move(stacked)));
}

// rms(x) * weight for each of `rows` rows of `width` values.
void RmsNorm(const float* x, int rows, int width, const std::vector<float>& weight, double epsilon,
             float* out) {
  for (int r = 0; r < rows; ++r) {
    const float* row = x + static_cast<size_t>(r) * width;
    double sum = 0.0;
    for (int i = 0; i < width; ++i) sum += static_cast<double>(row[i]) * row[i];
    const float scale = static_cast<float>(1.0 / std::sqrt(sum / width + epsilon));
    float* o = out + static_cast<size_t>(r) * width;
    for (int i = 0; i < width; ++i) o[i] = weight[i] * (row[i] * scale);
  }
}

int RequiredInt(const nlohmann::json& json, const char* key, const std::string& path) {
  if (!json.contains(key) || !json[key].is_number_integer() || json[key].get<int64_t>() <= 0 ||
      json[key].get<int64_t>() > std::numeric_limits<int>::max()) {
    throw TextEncoderError(path + ": needs \"" + key + "\", a positive integer" +
                           (json.contains(key) ? ", got " + json[key].dump() : std::string()));
  }
  return json[key].get<int>();
}

}  // namespace

T5Config T5Config::Load(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw TextEncoderError(path + ": cannot open the T5 config");
  nlohmann::json json;
  try {
    json = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw TextEncoderError(path + ": not valid JSON: " + e.what());
  }
  if (!json.is_object()) throw TextEncoderError(path + ": not a JSON object");
  if (json.contains("model_type") && json["model_type"] != "t5") {
    throw TextEncoderError(path + ": model_type is " + json["model_type"].dump() +
                           ", expected \"t5\"");
  }
  T5Config c;
  c.vocab_size = RequiredInt(json, "vocab_size", path);
  c.d_model = RequiredInt(json, "d_model", path);
  c.d_kv = RequiredInt(json, "d_kv", path);
  c.num_heads = RequiredInt(json, "num_heads", path);
  c.d_ff = RequiredInt(json, "d_ff", path);
  c.num_layers = RequiredInt(json, "num_layers", path);
  if (json.contains("relative_attention_num_buckets"))
    c.relative_attention_num_buckets = RequiredInt(json, "relative_attention_num_buckets", path);
  if (json.contains("relative_attention_max_distance"))
    c.relative_attention_max_distance = RequiredInt(json, "relative_attention_max_distance", path);
  if (c.relative_attention_num_buckets < 4) {
    throw TextEncoderError(path + ": relative_attention_num_buckets must be at least 4, got " +
                           std::to_string(c.relative_attention_num_buckets));
  }
  if (c.relative_attention_max_distance <= c.relative_attention_num_buckets / 4) {
    throw TextEncoderError(path +
                           ": relative_attention_max_distance must exceed a quarter of "
                           "the buckets, got " +
                           std::to_string(c.relative_attention_max_distance));
  }
  if (json.contains("layer_norm_epsilon")) {
    if (!json["layer_norm_epsilon"].is_number() || json["layer_norm_epsilon"].get<double>() <= 0)
      throw TextEncoderError(path + ": layer_norm_epsilon must be a positive number");
    c.layer_norm_epsilon = json["layer_norm_epsilon"].get<double>();
  }
  if (json.contains("feed_forward_proj")) {
    if (!json["feed_forward_proj"].is_string())
      throw TextEncoderError(path + ": feed_forward_proj must be a string");
    c.feed_forward_proj = json["feed_forward_proj"].get<std::string>();
  }
  // As T5Config: "ACT" or "gated-ACT"; "gated-gelu" is gelu_new for backward compatibility.
  const std::string& proj = c.feed_forward_proj;
  const size_t dash = proj.find('-');
  std::string act = proj;
  if (dash != std::string::npos) {
    if (proj.compare(0, dash, "gated") != 0 || proj.find('-', dash + 1) != std::string::npos) {
      throw TextEncoderError(path + ": feed_forward_proj '" + proj +
                             "' is not of the form 'ACT' or 'gated-ACT'");
    }
    c.gated = true;
    act = proj.substr(dash + 1);
  }
  if (proj == "gated-gelu") act = "gelu_new";
  if (json.contains("dense_act_fn")) {
    if (!json["dense_act_fn"].is_string())
      throw TextEncoderError(path + ": dense_act_fn must be a string");
    act = json["dense_act_fn"].get<std::string>();
  }
  if (json.contains("is_gated_act")) {
    if (!json["is_gated_act"].is_boolean())
      throw TextEncoderError(path + ": is_gated_act must be true or false");
    c.gated = json["is_gated_act"].get<bool>();
  }
  c.activation = ParseActivation(act, path);
  return c;
}

WeightPrecision StoredPrecision(DType dtype) {
  switch (dtype) {
    case DType::kFloat16:
      return WeightPrecision::kFloat16;
    case DType::kBFloat16:
      return WeightPrecision::kBFloat16;
    default:
      return WeightPrecision::kFloat32;
  }
}

kernels::PackedLinear PackStoredWeight(const TensorData& weight) {
  if (weight.shape().size() != 2 || !IsFloating(weight.dtype())) {
    throw WeightsError("a linear weight must be [out, in] floating point, got " +
                       std::string(DTypeName(weight.dtype())) + " " + ShapeString(weight.shape()));
  }
  const int out = static_cast<int>(weight.shape()[0]);
  const int in = static_cast<int>(weight.shape()[1]);
  const WeightPrecision precision = StoredPrecision(weight.dtype());
  if (weight.dtype() == DType::kFloat64) {
    return PackedLinear(weight.ToFloats().data(), out, in, precision);
  }
  return PackedLinear(kernels::WeightView{weight.data(), precision}, out, in, precision);
}

int RelativePositionBucket(int relative_position, int num_buckets, int max_distance) {
  const int n = num_buckets / 2;
  int bucket = relative_position > 0 ? n : 0;
  const int distance = std::abs(relative_position);
  const int max_exact = n / 2;
  if (distance < max_exact) return bucket + distance;
  // float32 throughout, as torch evaluates it: log(d / max_exact) / log(max_distance /
  // max_exact) (the second a Python double, rounded to float) * (n - max_exact), truncated.
  const float ratio = static_cast<float>(distance) / static_cast<float>(max_exact);
  const float scale = static_cast<float>(std::log(static_cast<double>(max_distance) / max_exact));
  const float large = std::log(ratio) / scale * static_cast<float>(n - max_exact);
  return bucket + std::min(max_exact + static_cast<int>(large), n - 1);
}

T5Encoder::T5Encoder(const T5Config& config, TensorReader& weights) : config_(config) {
  const T5Config& c = config_;
  const int64_t d = c.d_model;
  const int64_t inner = c.inner_dim();
  std::vector<ExpectedTensor> expected = {
      {"shared.weight", {c.vocab_size, d}},
      {"encoder.final_layer_norm.weight", {d}},
      {"encoder.block.0.layer.0.SelfAttention.relative_attention_bias.weight",
       {c.relative_attention_num_buckets, c.num_heads}},
  };
  const auto block_name = [](int i, const std::string& rest) {
    return "encoder.block." + std::to_string(i) + ".layer." + rest;
  };
  for (int i = 0; i < c.num_layers; ++i) {
    for (const char* m : {"q", "k", "v"})
      expected.push_back(
          {block_name(i, std::string("0.SelfAttention.") + m + ".weight"), {inner, d}});
    expected.push_back({block_name(i, "0.SelfAttention.o.weight"), {d, inner}});
    expected.push_back({block_name(i, "0.layer_norm.weight"), {d}});
    if (c.gated) {
      expected.push_back({block_name(i, "1.DenseReluDense.wi_0.weight"), {c.d_ff, d}});
      expected.push_back({block_name(i, "1.DenseReluDense.wi_1.weight"), {c.d_ff, d}});
    } else {
      expected.push_back({block_name(i, "1.DenseReluDense.wi.weight"), {c.d_ff, d}});
    }
    expected.push_back({block_name(i, "1.DenseReluDense.wo.weight"), {d, c.d_ff}});
    expected.push_back({block_name(i, "1.layer_norm.weight"), {d}});
  }
  // Hugging Face's state_dict also names the embedding encoder.embed_tokens.weight.
  if (weights.shapes().count("encoder.embed_tokens.weight"))
    expected.push_back({"encoder.embed_tokens.weight", {c.vocab_size, d}});
  CheckTensorShapes(weights.shapes(), expected,
                    weights.path() + " (T5 encoder, " + std::to_string(c.num_layers) +
                        " layers, d_model " + std::to_string(c.d_model) + ")");

  embedding_ = TakeFloating(weights, "shared.weight");
  if (embedding_.dtype() == DType::kFloat64)
    embedding_ = TensorData::FromFloats(embedding_.shape(), embedding_.ToFloats());
  relative_bias_ =
      TakeFloating(weights, "encoder.block.0.layer.0.SelfAttention.relative_attention_bias.weight")
          .ToFloats();
  final_norm_ = TakeFloating(weights, "encoder.final_layer_norm.weight").ToFloats();
  blocks_.resize(c.num_layers);
  for (int i = 0; i < c.num_layers; ++i) {
    Block& block = blocks_[i];
    const std::string a = block_name(i, "0.SelfAttention.");
    block.attention_norm = TakeFloating(weights, block_name(i, "0.layer_norm.weight")).ToFloats();
    block.qkv = PackStacked(weights, {a + "q.weight", a + "k.weight", a + "v.weight"}, &precision_);
    block.out = PackStacked(weights, {a + "o.weight"}, &precision_);
    block.ff_norm = TakeFloating(weights, block_name(i, "1.layer_norm.weight")).ToFloats();
    const std::string f = block_name(i, "1.DenseReluDense.");
    block.wi = c.gated ? PackStacked(weights, {f + "wi_0.weight", f + "wi_1.weight"}, &precision_)
                       : PackStacked(weights, {f + "wi.weight"}, &precision_);
    block.wo = PackStacked(weights, {f + "wo.weight"}, &precision_);
  }
}

size_t T5Encoder::weight_bytes() const {
  size_t bytes = embedding_.nbytes() + sizeof(float) * (relative_bias_.size() + final_norm_.size());
  for (const Block& b : blocks_) {
    bytes += b.qkv.weight_bytes() + b.out.weight_bytes() + b.wi.weight_bytes() +
             b.wo.weight_bytes() + sizeof(float) * (b.attention_norm.size() + b.ff_norm.size());
  }
  return bytes;
}

std::vector<float> T5Encoder::Embed(const std::vector<int>& ids) const {
  const int d = config_.d_model;
  std::vector<float> out(ids.size() * static_cast<size_t>(d));
  for (size_t t = 0; t < ids.size(); ++t) {
    const int id = ids[t];
    if (id < 0 || id >= config_.vocab_size) {
      throw std::invalid_argument("T5 encoder: token id " + std::to_string(id) +
                                  " is outside the vocabulary of " +
                                  std::to_string(config_.vocab_size));
    }
    const size_t element = DTypeSize(embedding_.dtype());
    const uint8_t* row = embedding_.data() + static_cast<size_t>(id) * d * element;
    float* o = out.data() + t * d;
    for (int i = 0; i < d; ++i) {
      uint16_t bits = 0;
      switch (embedding_.dtype()) {
        case DType::kFloat16:
          std::memcpy(&bits, row + 2 * i, 2);
          o[i] = kernels::Float16ToFloat(bits);
          break;
        case DType::kBFloat16:
          std::memcpy(&bits, row + 2 * i, 2);
          o[i] = kernels::BFloat16ToFloat(bits);
          break;
        default:
          std::memcpy(&o[i], row + 4 * i, 4);
          break;
      }
    }
  }
  return out;
}

std::vector<float> T5Encoder::PositionBias(int length) const {
  const int heads = config_.num_heads;
  std::vector<float> bias(static_cast<size_t>(heads) * length * length);
  for (int i = 0; i < length; ++i) {
    for (int j = 0; j < length; ++j) {
      const int bucket = RelativePositionBucket(j - i, config_.relative_attention_num_buckets,
                                                config_.relative_attention_max_distance);
      for (int h = 0; h < heads; ++h) {
        bias[(static_cast<size_t>(h) * length + i) * length + j] =
            relative_bias_[static_cast<size_t>(bucket) * heads + h];
      }
    }
  }
  return bias;
}

void T5Encoder::Attention(const std::vector<float>& qkv, const std::vector<int>& mask, int batch,
                          int length, const std::vector<float>& bias, int threads,
                          std::vector<float>* context) const {
  const int heads = config_.num_heads;
  const int d_kv = config_.d_kv;
  const int inner = config_.inner_dim();
  const size_t stride = 3 * static_cast<size_t>(inner);  // one token's q, k, v
  const int pairs = batch * heads;
  const int team = std::max(1, std::min(threads, pairs));
#pragma omp parallel for num_threads(team) schedule(static) if (team > 1)
  for (int pair = 0; pair < pairs; ++pair) {
    const int b = pair / heads;
    const int h = pair % heads;
    std::vector<float> p(length);
    for (int i = 0; i < length; ++i) {
      const float* q = qkv.data() + (static_cast<size_t>(b) * length + i) * stride + h * d_kv;
      const float* bias_row = bias.data() + (static_cast<size_t>(h) * length + i) * length;
      float max_score = -std::numeric_limits<float>::infinity();
      for (int j = 0; j < length; ++j) {
        if (!mask[static_cast<size_t>(b) * length + j]) continue;
        const float* k =
            qkv.data() + (static_cast<size_t>(b) * length + j) * stride + inner + h * d_kv;
        float score = 0.0f;
        for (int e = 0; e < d_kv; ++e) score += q[e] * k[e];
        p[j] = score + bias_row[j];
        max_score = std::max(max_score, p[j]);
      }
      float sum = 0.0f;
      for (int j = 0; j < length; ++j) {
        if (!mask[static_cast<size_t>(b) * length + j]) continue;
        p[j] = std::exp(p[j] - max_score);
        sum += p[j];
      }
      float* out = context->data() + (static_cast<size_t>(b) * length + i) * inner + h * d_kv;
      std::fill(out, out + d_kv, 0.0f);
      for (int j = 0; j < length; ++j) {
        if (!mask[static_cast<size_t>(b) * length + j]) continue;
        const float weight = p[j] / sum;
        const float* v =
            qkv.data() + (static_cast<size_t>(b) * length + j) * stride + 2 * inner + h * d_kv;
        for (int e = 0; e < d_kv; ++e) out[e] += weight * v[e];
      }
    }
  }
}

std::vector<float> T5Encoder::Forward(const std::vector<int>& ids, const std::vector<int>& mask,
                                      int batch, int length, int threads,
                                      std::vector<std::vector<float>>* block_outputs,
                                      const std::function<void()>& pause) const {
  if (batch <= 0 || length <= 0) {
    throw std::invalid_argument("T5 encoder: batch and length must be positive, got " +
                                std::to_string(batch) + " and " + std::to_string(length));
  }
  const size_t tokens = static_cast<size_t>(batch) * length;
  if (ids.size() != tokens || mask.size() != tokens) {
    throw std::invalid_argument("T5 encoder: " + std::to_string(ids.size()) + " ids and " +
                                std::to_string(mask.size()) + " mask values for " +
                                std::to_string(batch) + " x " + std::to_string(length));
  }
  const int rows = static_cast<int>(tokens);
  const int d = config_.d_model;
  const int inner = config_.inner_dim();
  const int ff_width = config_.gated ? 2 * config_.d_ff : config_.d_ff;
  std::vector<float> x = Embed(ids);
  const std::vector<float> bias = PositionBias(length);
  std::vector<float> h(tokens * d);
  std::vector<float> qkv(tokens * 3 * inner);
  std::vector<float> context(tokens * inner);
  std::vector<float> ff(tokens * ff_width);
  const auto step = [&pause] {
    if (pause) pause();
  };
  for (const Block& block : blocks_) {
    RmsNorm(x.data(), rows, d, block.attention_norm, config_.layer_norm_epsilon, h.data());
    step();
    block.qkv.Apply(h.data(), rows, d, qkv.data(), 3 * inner, nullptr, threads);
    Attention(qkv, mask, batch, length, bias, threads, &context);
    step();
    block.out.Apply(context.data(), rows, inner, x.data(), d, nullptr, threads,
                    /*accumulate=*/true);

    RmsNorm(x.data(), rows, d, block.ff_norm, config_.layer_norm_epsilon, h.data());
    step();
    block.wi.Apply(h.data(), rows, d, ff.data(), ff_width, nullptr, threads);
    const int d_ff = config_.d_ff;
    for (int r = 0; r < rows; ++r) {
      float* row = ff.data() + static_cast<size_t>(r) * ff_width;
      if (config_.gated) {
        for (int i = 0; i < d_ff; ++i)
          row[i] = Activate(config_.activation, row[i]) * row[d_ff + i];
      } else {
        for (int i = 0; i < d_ff; ++i) row[i] = Activate(config_.activation, row[i]);
      }
    }
    step();
    block.wo.Apply(ff.data(), rows, ff_width, x.data(), d, nullptr, threads, /*accumulate=*/true);
    if (block_outputs) block_outputs->push_back(x);
  }
  RmsNorm(x.data(), rows, d, final_norm_, config_.layer_norm_epsilon, h.data());
  return h;
}

}  // namespace kinema::model
