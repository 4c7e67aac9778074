// The AR transformer of the published LLaMAHF (without its diffusion head), with a key/value
// cache.
//
// A sequence is [text token, latent 1, latent 2, ...]: position 0 is cond_embed(text feature),
// position p > 0 is wte(latent p). Forward() processes positions [start, start + count) of
// some sequences whose positions [0, start) are already in the cache, appends their keys and
// values, and returns their outputs (after ln_f and out_proj): the output at position p is the
// condition for latent p + 1. A full recomputation is Forward from start 0, so the cached and
// the uncached computation are the same code.
//
// Linear layers run on the small-batch kernels (model/kernels/), with the weights at the
// config's precision.transformer, on preallocated buffers; norms, RoPE and attention are plain
// loops over those buffers (at::parallel_for over sequences and heads).
#pragma once

#include <ATen/ATen.h>

#include <vector>

#include "model/checkpoint/state_dict.h"
#include "model/kernels/packed_linear.h"
#include "model/model_config.h"

namespace kinema::model::torch_impl {

// Keys and values of `rows` sequences, [rows, layers, heads, block_size, head_size] each, after
// QK-norm and RoPE.
struct KvCache {
  at::Tensor keys;
  at::Tensor values;
  int rows = 0;
};

// Scratch buffers for Forward on up to `max_tokens` positions (rows x count) at once.
struct TransformerWorkspace {
  int max_tokens = 0;
  at::Tensor x, normed, qkv, attention, projected;  // [max_tokens, D], [.., 3D] for qkv
  at::Tensor gate, up;                              // [max_tokens, mlp_hidden]
  at::Tensor text_in;                               // [max_tokens, text_dim]
  at::Tensor latent_in;                             // [max_tokens, latent_dim]
};

class ArTransformer {
 public:
  // `weights`: the 'trans' state dict ('module.' prefix stripped), already checked against
  // ExpectedWeights(config). Only the transformer's keys are used.
  ArTransformer(const ModelConfig& config, StateDict* weights);

  // The keys of the transformer proper (transformer.*, out_proj.*).
  static std::vector<ExpectedTensor> ExpectedWeights(const ModelConfig& config);

  KvCache NewCache(int rows) const;
  TransformerWorkspace NewWorkspace(int max_tokens) const;

  // See the file comment. Rows [row0, row0 + rows) of `cache`; `text` [rows, text_dim] is
  // required iff start == 0; `latents` [rows, count - (start == 0 ? 1 : 0), latent_dim] are the
  // latents at the new positions. `out` [rows, count, embed_dim]. Needs start + count <=
  // block_size and rows * count <= workspace.max_tokens; throws std::invalid_argument otherwise.
  void Forward(KvCache* cache, int row0, int rows, int start, int count, const float* text,
               const float* latents, float* out, TransformerWorkspace* workspace) const;

  // The RoPE table [block_size, head_size / 2, 2] (cos, sin), computed as the reference does.
  const at::Tensor& rope() const { return rope_; }
  int embed_dim() const { return config_.embed_dim; }

 private:
  struct Layer {
    at::Tensor rms1, rms2;             // [D]
    kernels::PackedLinear attn, proj;  // D -> 3D, D -> D
    kernels::PackedLinear fc1, fc2;    // D -> H
    kernels::PackedLinear mlp_proj;    // H -> D
    float scale = 0;                   // the learned attention scale
  };
  void RmsNorm(const float* x, const float* scale, float* out, int tokens) const;
  void Attention(KvCache* cache, int layer, int row0, int rows, int start, int count,
                 TransformerWorkspace* ws) const;

  TransformerConfig config_;
  int latent_dim_ = 0;
  int mlp_hidden_ = 0;
  kernels::PackedLinear wte_, cond_;  // latent -> D, text -> D
  at::Tensor wte_bias_, cond_bias_;   // [D]
  std::vector<Layer> layers_;
  at::Tensor ln_f_;            // [D]
  kernels::PackedLinear out_;  // D -> D
  at::Tensor out_bias_;        // [D]
  at::Tensor rope_;            // [block, head/2, 2]
};

}  // namespace kinema::model::torch_impl
