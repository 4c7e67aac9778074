#include "model/torch/ar_transformer.h"

#include <ATen/Parallel.h>

#include <cmath>
#include <stdexcept>

#include "model/torch/tensor_util.h"

namespace kinema::model::torch_impl {
namespace {

std::string LayerKey(int i, const std::string& name) {
  return "transformer.h." + std::to_string(i) + "." + name;
}

}  // namespace

std::vector<ExpectedTensor> ArTransformer::ExpectedWeights(const ModelConfig& config) {
  const TransformerConfig& t = config.transformer;
  const int64_t d = t.embed_dim;
  const int64_t h = t.ResolvedMlpHidden();
  std::vector<ExpectedTensor> out = {
      {"transformer.wte.weight", {d, config.tae.latent_dim}},
      {"transformer.wte.bias", {d}},
      {"transformer.cond_embed.weight", {d, t.text_dim}},
      {"transformer.cond_embed.bias", {d}},
      {"transformer.ln_f.scale", {d}},
      {"out_proj.weight", {d, d}},
      {"out_proj.bias", {d}},
  };
  for (int i = 0; i < t.layers; ++i) {
    out.push_back({LayerKey(i, "rms_1.scale"), {d}});
    out.push_back({LayerKey(i, "attn.scale"), {}});
    out.push_back({LayerKey(i, "attn.c_attn.weight"), {3 * d, d}});
    out.push_back({LayerKey(i, "attn.c_proj.weight"), {d, d}});
    out.push_back({LayerKey(i, "rms_2.scale"), {d}});
    out.push_back({LayerKey(i, "mlp.c_fc1.weight"), {h, d}});
    out.push_back({LayerKey(i, "mlp.c_fc2.weight"), {h, d}});
    out.push_back({LayerKey(i, "mlp.c_proj.weight"), {d, h}});
  }
  return out;
}

ArTransformer::ArTransformer(const ModelConfig& config, StateDict* weights)
    : config_(config.transformer),
      latent_dim_(config.tae.latent_dim),
      mlp_hidden_(config.transformer.ResolvedMlpHidden()) {
  const kernels::WeightPrecision precision = config.precision.transformer;
  wte_ = TakePackedLinear(weights, "transformer.wte.weight", precision);
  wte_bias_ = TakeParam(weights, "transformer.wte.bias");
  cond_ = TakePackedLinear(weights, "transformer.cond_embed.weight", precision);
  cond_bias_ = TakeParam(weights, "transformer.cond_embed.bias");
  for (int i = 0; i < config_.layers; ++i) {
    Layer layer;
    layer.rms1 = TakeParam(weights, LayerKey(i, "rms_1.scale"));
    layer.rms2 = TakeParam(weights, LayerKey(i, "rms_2.scale"));
    layer.attn = TakePackedLinear(weights, LayerKey(i, "attn.c_attn.weight"), precision);
    layer.proj = TakePackedLinear(weights, LayerKey(i, "attn.c_proj.weight"), precision);
    layer.fc1 = TakePackedLinear(weights, LayerKey(i, "mlp.c_fc1.weight"), precision);
    layer.fc2 = TakePackedLinear(weights, LayerKey(i, "mlp.c_fc2.weight"), precision);
    layer.mlp_proj = TakePackedLinear(weights, LayerKey(i, "mlp.c_proj.weight"), precision);
    // A float64 parameter used through .item(): float32 tensors multiply by it in float32.
    layer.scale = static_cast<float>(Entry(*weights, LayerKey(i, "attn.scale")).ScalarValue());
    layers_.push_back(std::move(layer));
  }
  ln_f_ = TakeParam(weights, "transformer.ln_f.scale");
  out_ = TakePackedLinear(weights, "out_proj.weight", precision);
  out_bias_ = TakeParam(weights, "out_proj.bias");

  // build_rope_cache(block_size, head_size), float32 as the reference computes it.
  const int64_t hs = config_.head_size();
  const at::Tensor exponent = at::arange(0, hs, 2, at::kFloat) / static_cast<double>(hs);
  const at::Tensor theta = at::reciprocal(at::pow(config_.rope_base, exponent));
  const at::Tensor positions = at::arange(config_.block_size, at::kFloat);
  const at::Tensor angles = at::outer(positions, theta);
  rope_ = at::view_as_real(at::polar(at::ones_like(angles), angles)).contiguous();
}

KvCache ArTransformer::NewCache(int rows) const {
  const std::vector<int64_t> shape = {rows, config_.layers, config_.heads, config_.block_size,
                                      config_.head_size()};
  return {at::zeros(shape), at::zeros(shape), rows};
}

TransformerWorkspace ArTransformer::NewWorkspace(int max_tokens) const {
  TransformerWorkspace ws;
  ws.max_tokens = max_tokens;
  const int64_t d = config_.embed_dim;
  ws.x = at::zeros({max_tokens, d});
  ws.normed = at::zeros({max_tokens, d});
  ws.qkv = at::zeros({max_tokens, 3 * d});
  ws.attention = at::zeros({max_tokens, d});
  ws.projected = at::zeros({max_tokens, d});
  ws.gate = at::zeros({max_tokens, mlp_hidden_});
  ws.up = at::zeros({max_tokens, mlp_hidden_});
  ws.text_in = at::zeros({max_tokens, config_.text_dim});
  ws.latent_in = at::zeros({max_tokens, latent_dim_});
  return ws;
}

void ArTransformer::RmsNorm(const float* x, const float* scale, float* out, int tokens) const {
  const int d = config_.embed_dim;
  for (int t = 0; t < tokens; ++t) {
    const float* row = x + static_cast<size_t>(t) * d;
    double sum = 0.0;
    for (int i = 0; i < d; ++i) sum += static_cast<double>(row[i]) * row[i];
    const float inverse = 1.0f / std::sqrt(static_cast<float>(sum / d) + config_.norm_eps);
    float* o = out + static_cast<size_t>(t) * d;
    for (int i = 0; i < d; ++i) o[i] = scale[i] * (row[i] * inverse);
  }
}

void ArTransformer::Attention(KvCache* cache, int layer, int row0, int rows, int start, int count,
                              TransformerWorkspace* ws) const {
  const int d = config_.embed_dim;
  const int heads = config_.heads;
  const int hs = config_.head_size();
  const int block = config_.block_size;
  const float scale = layers_[layer].scale;
  float* qkv = ws->qkv.data_ptr<float>();
  float* att = ws->attention.data_ptr<float>();
  const float* rope = rope_.data_ptr<float>();
  float* keys = cache->keys.data_ptr<float>();
  float* values = cache->values.data_ptr<float>();
  const auto slot = [&](float* base, int r, int h, int pos) {
    return base +
           ((((static_cast<size_t>(row0 + r) * config_.layers + layer) * heads + h) * block + pos) *
            hs);
  };
  // F.normalize(v, dim=-1) then RoPE at `pos`, in place.
  const auto norm_rope = [&](float* v, int pos) {
    double sum = 0.0;
    for (int i = 0; i < hs; ++i) sum += static_cast<double>(v[i]) * v[i];
    const float norm = std::max(static_cast<float>(std::sqrt(sum)), 1e-12f);
    for (int i = 0; i < hs; ++i) v[i] = v[i] / norm;
    const float* table = rope + static_cast<size_t>(pos) * hs;  // hs/2 pairs of (cos, sin)
    for (int i = 0; i < hs / 2; ++i) {
      const float c = table[2 * i], s = table[2 * i + 1];
      const float a = v[2 * i], b = v[2 * i + 1];
      v[2 * i] = a * c - b * s;
      v[2 * i + 1] = a * s + b * c;
    }
  };
  at::parallel_for(0, static_cast<int64_t>(rows) * heads, 1, [&](int64_t begin, int64_t end) {
    std::vector<double> weights(static_cast<size_t>(start + count));
    for (int64_t job = begin; job < end; ++job) {
      const int r = static_cast<int>(job / heads);
      const int h = static_cast<int>(job % heads);
      for (int i = 0; i < count; ++i) {
        float* token = qkv + static_cast<size_t>(r * count + i) * 3 * d;
        const int pos = start + i;
        norm_rope(token + h * hs, pos);
        norm_rope(token + d + h * hs, pos);
        std::copy(token + d + h * hs, token + d + (h + 1) * hs, slot(keys, r, h, pos));
        std::copy(token + 2 * d + h * hs, token + 2 * d + (h + 1) * hs, slot(values, r, h, pos));
      }
      for (int i = 0; i < count; ++i) {
        const float* q = qkv + static_cast<size_t>(r * count + i) * 3 * d + h * hs;
        const int pos = start + i;
        double max_logit = -INFINITY;
        for (int j = 0; j <= pos; ++j) {
          const float* k = slot(keys, r, h, j);
          double dot = 0.0;
          for (int e = 0; e < hs; ++e) dot += static_cast<double>(q[e]) * k[e];
          weights[j] = dot * scale;
          max_logit = std::max(max_logit, weights[j]);
        }
        double total = 0.0;
        for (int j = 0; j <= pos; ++j) total += weights[j] = std::exp(weights[j] - max_logit);
        float* o = att + static_cast<size_t>(r * count + i) * d + h * hs;
        for (int e = 0; e < hs; ++e) {
          double acc = 0.0;
          for (int j = 0; j <= pos; ++j) acc += weights[j] * slot(values, r, h, j)[e];
          o[e] = static_cast<float>(acc / total);
        }
      }
    }
  });
}

void ArTransformer::Forward(KvCache* cache, int row0, int rows, int start, int count,
                            const float* text, const float* latents, float* out,
                            TransformerWorkspace* ws) const {
  const int tokens = rows * count;
  if (rows < 1 || row0 < 0 || row0 + rows > cache->rows || start < 0 || count < 1 ||
      start + count > config_.block_size || tokens > ws->max_tokens || (start == 0 && !text)) {
    throw std::invalid_argument(
        "transformer: cannot process positions [" + std::to_string(start) + ", " +
        std::to_string(start + count) + ") of rows [" + std::to_string(row0) + ", " +
        std::to_string(row0 + rows) + ") (block size " + std::to_string(config_.block_size) +
        ", cache rows " + std::to_string(cache->rows) + ", workspace tokens " +
        std::to_string(ws->max_tokens) + (start == 0 && !text ? ", no text feature" : "") + ")");
  }
  const int d = config_.embed_dim;
  const int text_tokens = start == 0 ? 1 : 0;
  const int latent_count = count - text_tokens;
  float* x = ws->x.data_ptr<float>();
  float* projected = ws->projected.data_ptr<float>();
  const auto add_row = [d](float* dst, const float* a, const float* b) {
    for (int i = 0; i < d; ++i) dst[i] = a[i] + b[i];
  };
  if (text_tokens) {
    std::copy(text, text + static_cast<size_t>(rows) * config_.text_dim,
              ws->text_in.data_ptr<float>());
    ApplyLinear(cond_, ws->text_in.data_ptr<float>(), rows, projected);
    for (int r = 0; r < rows; ++r) {
      add_row(x + static_cast<size_t>(r) * count * d, projected + static_cast<size_t>(r) * d,
              cond_bias_.data_ptr<float>());
    }
  }
  if (latent_count > 0) {
    std::copy(latents, latents + static_cast<size_t>(rows) * latent_count * latent_dim_,
              ws->latent_in.data_ptr<float>());
    ApplyLinear(wte_, ws->latent_in.data_ptr<float>(), rows * latent_count, projected);
    for (int r = 0; r < rows; ++r) {
      for (int j = 0; j < latent_count; ++j) {
        add_row(x + (static_cast<size_t>(r) * count + text_tokens + j) * d,
                projected + (static_cast<size_t>(r) * latent_count + j) * d,
                wte_bias_.data_ptr<float>());
      }
    }
  }
  float* normed = ws->normed.data_ptr<float>();
  float* gate = ws->gate.data_ptr<float>();
  float* up = ws->up.data_ptr<float>();
  for (size_t l = 0; l < layers_.size(); ++l) {
    const Layer& layer = layers_[l];
    RmsNorm(x, layer.rms1.data_ptr<float>(), normed, tokens);
    ApplyLinear(layer.attn, normed, tokens, ws->qkv.data_ptr<float>());
    Attention(cache, static_cast<int>(l), row0, rows, start, count, ws);
    // The residual adds: the kernels accumulate into x.
    ApplyLinear(layer.proj, ws->attention.data_ptr<float>(), tokens, x, nullptr, true);
    RmsNorm(x, layer.rms2.data_ptr<float>(), normed, tokens);
    ApplyLinear(layer.fc1, normed, tokens, gate);
    ApplyLinear(layer.fc2, normed, tokens, up);
    for (size_t i = 0; i < static_cast<size_t>(tokens) * mlp_hidden_; ++i) {
      gate[i] = gate[i] / (1.0f + std::exp(-gate[i])) * up[i];
    }
    ApplyLinear(layer.mlp_proj, gate, tokens, x, nullptr, true);
  }
  RmsNorm(x, ln_f_.data_ptr<float>(), normed, tokens);
  ApplyLinear(out_, normed, tokens, out, out_bias_.data_ptr<float>());
}

}  // namespace kinema::model::torch_impl
