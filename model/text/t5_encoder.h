// The T5 encoder stack, computed as Hugging Face transformers' T5EncoderModel (v4.32) computes it
// in float32, on the CPU with the project's own kernels (no LibTorch):
//   x = shared[ids]                                   (no scaling, no absolute positions)
//   per block: x += Wo attention(rms(x) * w0)         (unscaled scores + relative position bias)
//              x += wo act(rms(x) * w1 . wi)          (or act(h wi_0) * (h wi_1) when gated)
//   last_hidden_state = rms(x) * final_layer_norm
// with rms(x) = x / sqrt(mean(x^2) + eps) and the relative position bias of block 0's table,
// bucketed once per length and shared by every block. Linear weights stay in the precision
// the file stores them in (float16 and bfloat16 in 16 bits); activations are float32.
#pragma once

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "model/checkpoint/tensor_reader.h"
#include "model/kernels/packed_linear.h"

namespace kinema::model {

// The feed-forward's activation (Hugging Face's ACT2FN names).
enum class T5Activation {
  kRelu,      // "relu": the original T5
  kGelu,      // "gelu": exact, with erf
  kGeluTanh,  // "gelu_new", "gelu_pytorch_tanh", "gelu_fast": the tanh approximation (T5 v1.1)
  kSilu,      // "silu", "swish"
};

// The encoder's sizes as config.json (Hugging Face's T5Config) gives them.
struct T5Config {
  int vocab_size = 0;
  int d_model = 0;
  int d_kv = 0;
  int num_heads = 0;
  int d_ff = 0;
  int num_layers = 0;
  int relative_attention_num_buckets = 32;
  int relative_attention_max_distance = 128;
  double layer_norm_epsilon = 1e-6;
  // From feed_forward_proj ("relu", "gated-gelu", "gated-silu", ...): "gated-gelu" means
  // gelu_new, as T5Config has it; config.json's own dense_act_fn / is_gated_act win when present,
  // as they do when transformers loads it.
  T5Activation activation = T5Activation::kRelu;
  bool gated = false;
  std::string feed_forward_proj = "relu";

  int inner_dim() const { return d_kv * num_heads; }
  // Reads a T5 config.json. Throws TextEncoderError naming the file and the bad or missing key.
  static T5Config Load(const std::string& path);
};

// The precision that holds a weight stored as `dtype` exactly (float16 and bfloat16 stay in 16
// bits; float64 becomes float32).
kernels::WeightPrecision StoredPrecision(DType dtype);

// A row-major [out, in] linear weight packed at StoredPrecision of its dtype (a 16-bit weight is
// copied bit for bit). Throws WeightsError unless it is 2-d and floating point.
kernels::PackedLinear PackStoredWeight(const TensorData& weight);

// T5's bidirectional relative position bucket of `relative_position` = key - query, evaluated in
// float32 as Hugging Face does (so that boundary cases land in the same bucket).
int RelativePositionBucket(int relative_position, int num_buckets, int max_distance);

class T5Encoder {
 public:
  // Takes every encoder tensor from `weights` (Hugging Face names: shared.weight,
  // encoder.block.N.layer.0.SelfAttention.{q,k,v,o,relative_attention_bias}.weight, ...), each
  // packed as it is read. The alias encoder.embed_tokens.weight may be present (it is not read).
  // Throws WeightsError listing every missing, unexpected or mis-shaped tensor.
  T5Encoder(const T5Config& config, TensorReader& weights);

  const T5Config& config() const { return config_; }
  // Bytes of the weights held (packed linears, embedding table, norms, bias table).
  size_t weight_bytes() const;
  // The precision of the linear weights ("float32", "float16" or "bfloat16").
  kernels::WeightPrecision precision() const { return precision_; }

  // last_hidden_state [batch, length, d_model] of `ids` [batch, length] (each id below
  // vocab_size) with `mask` [batch, length] (1: a token, 0: padding, which no query attends
  // to). If `block_outputs` is given, each block's output [batch, length, d_model] is appended
  // to it. `pause`, if set, is called before each of the four linear layers of each block (the
  // caller may block in it: each step of the computation is one layer's weights). Uses up to
  // `threads` threads. Thread-safe. Throws std::invalid_argument for bad sizes or ids.
  std::vector<float> Forward(const std::vector<int>& ids, const std::vector<int>& mask, int batch,
                             int length, int threads,
                             std::vector<std::vector<float>>* block_outputs = nullptr,
                             const std::function<void()>& pause = {}) const;
  // shared[ids]: [ids.size(), d_model].
  std::vector<float> Embed(const std::vector<int>& ids) const;
  // Block 0's bias for `length` tokens: [num_heads, length (query), length (key)].
  std::vector<float> PositionBias(int length) const;

 private:
  struct Block {
    std::vector<float> attention_norm;  // [d_model]
    kernels::PackedLinear qkv;          // [3 * inner, d_model]: q, k, v stacked
    kernels::PackedLinear out;          // [d_model, inner]
    std::vector<float> ff_norm;         // [d_model]
    kernels::PackedLinear wi;           // [d_ff, d_model], or [2 * d_ff, d_model] (wi_0; wi_1)
    kernels::PackedLinear wo;           // [d_model, d_ff]
  };

  void Attention(const std::vector<float>& qkv, const std::vector<int>& mask, int batch, int length,
                 const std::vector<float>& bias, int threads, std::vector<float>* context) const;

  T5Config config_;
  kernels::WeightPrecision precision_ = kernels::WeightPrecision::kFloat32;
  TensorData embedding_;              // [vocab, d_model]: float32, float16 or bfloat16
  std::vector<float> relative_bias_;  // [num_buckets, num_heads]
  std::vector<Block> blocks_;
  std::vector<float> final_norm_;  // [d_model]
};

}  // namespace kinema::model
