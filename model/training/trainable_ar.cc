#include "model/training/trainable_ar.h"

#include <cmath>
#include <stdexcept>

#include "model/checkpoint/state_dict.h"
#include "model/torch/tensor_util.h"
#include "model/training/training_util.h"

namespace kinema::model::torch_impl {
namespace {

const at::Tensor& Get(const TensorMap& p, const std::string& name) {
  const auto it = p.find(name);
  if (it == p.end()) throw WeightsError("trainable AR model: parameter '" + name + "' is missing");
  return it->second;
}

std::string LayerKey(int i, const std::string& name) {
  return "transformer.h." + std::to_string(i) + "." + name;
}
std::string HeadKey(const std::string& name) { return "diff_loss.net." + name; }
std::string BlockKey(int i, const std::string& name) {
  return HeadKey("res_blocks." + std::to_string(i) + "." + name);
}

constexpr double kMaxPeriod = 10000.0;
constexpr double kLayerNormEps = 1e-6;

}  // namespace

TrainableAr::TrainableAr(const ModelConfig& config, const TensorMap& p) : config_(config) {
  wte_w_ = Get(p, "transformer.wte.weight");
  wte_b_ = Get(p, "transformer.wte.bias");
  cond_w_ = Get(p, "transformer.cond_embed.weight");
  cond_b_ = Get(p, "transformer.cond_embed.bias");
  ln_f_ = Get(p, "transformer.ln_f.scale");
  out_w_ = Get(p, "out_proj.weight");
  out_b_ = Get(p, "out_proj.bias");
  for (int i = 0; i < config.transformer.layers; ++i) {
    layers_.push_back(
        {Get(p, LayerKey(i, "rms_1.scale")), Get(p, LayerKey(i, "rms_2.scale")),
         Get(p, LayerKey(i, "attn.c_attn.weight")), Get(p, LayerKey(i, "attn.c_proj.weight")),
         Get(p, LayerKey(i, "attn.scale")), Get(p, LayerKey(i, "mlp.c_fc1.weight")),
         Get(p, LayerKey(i, "mlp.c_fc2.weight")), Get(p, LayerKey(i, "mlp.c_proj.weight"))});
  }
  // The RoPE angles as ar_transformer.cc computes them (float32).
  const int64_t hs = config.transformer.head_size();
  const at::Tensor exponent = at::arange(0, hs, 2, at::kFloat) / static_cast<double>(hs);
  const at::Tensor theta = at::reciprocal(at::pow(config.transformer.rope_base, exponent));
  const at::Tensor angles = at::outer(at::arange(config.transformer.block_size, at::kFloat), theta);
  const at::Tensor table = at::view_as_real(at::polar(at::ones_like(angles), angles));
  rope_cos_ = table.select(-1, 0).contiguous();
  rope_sin_ = table.select(-1, 1).contiguous();

  time0_w_ = Get(p, HeadKey("time_embed.mlp.0.weight"));
  time0_b_ = Get(p, HeadKey("time_embed.mlp.0.bias"));
  time2_w_ = Get(p, HeadKey("time_embed.mlp.2.weight"));
  time2_b_ = Get(p, HeadKey("time_embed.mlp.2.bias"));
  hcond_w_ = Get(p, HeadKey("cond_embed.weight"));
  hcond_b_ = Get(p, HeadKey("cond_embed.bias"));
  input_w_ = Get(p, HeadKey("input_proj.weight"));
  input_b_ = Get(p, HeadKey("input_proj.bias"));
  for (int i = 0; i < config.head.blocks; ++i) {
    blocks_.push_back({Get(p, BlockKey(i, "in_ln.weight")), Get(p, BlockKey(i, "in_ln.bias")),
                       Get(p, BlockKey(i, "mlp.0.weight")), Get(p, BlockKey(i, "mlp.0.bias")),
                       Get(p, BlockKey(i, "mlp.2.weight")), Get(p, BlockKey(i, "mlp.2.bias")),
                       Get(p, BlockKey(i, "adaLN_modulation.1.weight")),
                       Get(p, BlockKey(i, "adaLN_modulation.1.bias"))});
  }
  final_ada_w_ = Get(p, HeadKey("final_layer.adaLN_modulation.1.weight"));
  final_ada_b_ = Get(p, HeadKey("final_layer.adaLN_modulation.1.bias"));
  final_w_ = Get(p, HeadKey("final_layer.linear.weight"));
  final_b_ = Get(p, HeadKey("final_layer.linear.bias"));
}

at::Tensor TrainableAr::RmsNorm(const at::Tensor& x, const at::Tensor& scale) const {
  return x * at::rsqrt(x.pow(2).mean(-1, true) + config_.transformer.norm_eps) * scale;
}

at::Tensor TrainableAr::Attention(const at::Tensor& x, const Layer& layer) const {
  const int64_t b = x.size(0), t = x.size(1), d = config_.transformer.embed_dim;
  const int64_t heads = config_.transformer.heads, hs = config_.transformer.head_size();
  const std::vector<at::Tensor> qkv = at::linear(x, layer.c_attn).split(d, -1);
  const auto heads_of = [&](const at::Tensor& v) {  // [B, T, D] -> [B, H, T, hs]
    return v.reshape({b, t, heads, hs}).transpose(1, 2);
  };
  const at::Tensor cos = rope_cos_.narrow(0, 0, t), sin = rope_sin_.narrow(0, 0, t);
  // F.normalize per head, then RoPE on consecutive channel pairs (a, b) -> (a c - b s, a s + b c).
  const auto norm_rope = [&](const at::Tensor& v) {
    const at::Tensor n = v / at::clamp_min(v.norm(2, -1, true), 1e-12);
    const at::Tensor pairs = n.reshape({b, heads, t, hs / 2, 2});
    const at::Tensor a = pairs.select(-1, 0), c = pairs.select(-1, 1);
    return at::stack({a * cos - c * sin, a * sin + c * cos}, -1).reshape({b, heads, t, hs});
  };
  const at::Tensor q = norm_rope(heads_of(qkv[0]));
  const at::Tensor k = norm_rope(heads_of(qkv[1]));
  const at::Tensor v = heads_of(qkv[2]);
  const at::Tensor mask = at::ones({t, t}, at::kBool).triu(1);
  const at::Tensor logits = at::matmul(q, k.transpose(-2, -1)) * layer.scale.to(at::kFloat);
  const at::Tensor weights = at::softmax(logits.masked_fill(mask, -INFINITY), -1);
  const at::Tensor out = at::matmul(weights, v).transpose(1, 2).reshape({b, t, d});
  return at::linear(out, layer.attn_proj);
}

at::Tensor TrainableAr::Transformer(const at::Tensor& text, const at::Tensor& latents) const {
  if (text.dim() != 2 || latents.dim() != 3 || latents.size(0) != text.size(0) ||
      latents.size(1) + 1 > config_.transformer.block_size) {
    throw std::invalid_argument("trainable transformer: expected text [B, " +
                                std::to_string(config_.transformer.text_dim) +
                                "] and latents [B, k < block_size, latent_dim]");
  }
  at::Tensor x = at::cat(
      {at::linear(text, cond_w_, cond_b_).unsqueeze(1), at::linear(latents, wte_w_, wte_b_)}, 1);
  for (const Layer& layer : layers_) {
    x = x + Attention(RmsNorm(x, layer.rms1), layer);
    const at::Tensor h = RmsNorm(x, layer.rms2);
    x = x +
        at::linear(at::silu(at::linear(h, layer.fc1)) * at::linear(h, layer.fc2), layer.mlp_proj);
  }
  return at::linear(RmsNorm(x, ln_f_), out_w_, out_b_);
}

at::Tensor TrainableAr::Head(const at::Tensor& x, const at::Tensor& t, const at::Tensor& c) const {
  const int64_t w = config_.head.width;
  const int64_t half = config_.head.frequency_dim / 2;
  const at::Tensor freqs =
      at::exp(at::arange(0, half, at::kFloat).mul(-std::log(kMaxPeriod)).div(half));
  const at::Tensor args = t.unsqueeze(1).to(at::kFloat) * freqs.unsqueeze(0);
  const at::Tensor frequencies = at::cat({at::cos(args), at::sin(args)}, -1);
  const at::Tensor time =
      at::linear(at::silu(at::linear(frequencies, time0_w_, time0_b_)), time2_w_, time2_b_);
  const at::Tensor y = at::silu(time + at::linear(c, hcond_w_, hcond_b_));
  at::Tensor h = at::linear(x, input_w_, input_b_);
  for (const Block& block : blocks_) {
    const std::vector<at::Tensor> m = at::linear(y, block.ada_weight, block.ada_bias).split(w, -1);
    const at::Tensor normed =
        at::layer_norm(h, {w}, block.ln_weight, block.ln_bias, kLayerNormEps) * (1 + m[1]) + m[0];
    const at::Tensor mlp =
        at::linear(at::silu(at::linear(normed, block.fc1_weight, block.fc1_bias)), block.fc2_weight,
                   block.fc2_bias);
    h = h + m[2] * mlp;
  }
  const std::vector<at::Tensor> m = at::linear(y, final_ada_w_, final_ada_b_).split(w, -1);
  const at::Tensor normed = at::layer_norm(h, {w}, {}, {}, kLayerNormEps) * (1 + m[1]) + m[0];
  return at::linear(normed, final_w_, final_b_);
}

}  // namespace kinema::model::torch_impl
