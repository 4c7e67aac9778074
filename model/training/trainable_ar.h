// The AR model (transformer + diffusion head) as differentiable ATen operations, for training.
//
// Inference (ar_transformer.h, diffusion_head.h) runs hand-written loops over preallocated
// buffers with a key/value cache: fast for one token at a time, but autograd cannot see through
// it. This is the same mathematics, ../shared/MODEL_SPEC.md "AR transformer" and "Diffusion
// head", written with ATen operators on whole batches of sequences, over parameters under the
// inference weights' names (so a trained TensorMap is saved and loaded by the inference code
// unchanged). tests/model/training/ar_training_test.cc checks both paths agree on the same weights.
#pragma once

#include <ATen/ATen.h>

#include "model/model_config.h"
#include "model/torch/causal_tae.h"  // TensorMap

namespace kinema::model::torch_impl {

class TrainableAr {
 public:
  // `parameters`: every key of MotionStreamer::ExpectedTransformerWeights(config), shared (the
  // optimizer updates them in place). Throws WeightsError for a missing key.
  TrainableAr(const ModelConfig& config, const TensorMap& parameters);

  // text [B, text_dim], latents [B, k, latent_dim] (k + 1 <= block_size) -> the outputs after
  // ln_f and out_proj [B, k + 1, embed_dim]; output i conditions latent i + 1. Causal: padding
  // latents after a sequence's end do not change its earlier outputs.
  at::Tensor Transformer(const at::Tensor& text, const at::Tensor& latents) const;

  // x [N, latent_dim], timesteps t [N] (int64, in [0, train_steps)), conditions c [N, embed_dim]
  // -> predicted noise [N, latent_dim].
  at::Tensor Head(const at::Tensor& x, const at::Tensor& t, const at::Tensor& c) const;

 private:
  struct Layer {
    at::Tensor rms1, rms2, c_attn, attn_proj, scale, fc1, fc2, mlp_proj;
  };
  struct Block {
    at::Tensor ln_weight, ln_bias, fc1_weight, fc1_bias, fc2_weight, fc2_bias, ada_weight, ada_bias;
  };
  at::Tensor RmsNorm(const at::Tensor& x, const at::Tensor& scale) const;
  at::Tensor Attention(const at::Tensor& x, const Layer& layer) const;

  ModelConfig config_;
  at::Tensor wte_w_, wte_b_, cond_w_, cond_b_, ln_f_, out_w_, out_b_;
  std::vector<Layer> layers_;
  at::Tensor rope_cos_, rope_sin_;  // [block_size, head_size / 2]
  // The head.
  at::Tensor time0_w_, time0_b_, time2_w_, time2_b_, hcond_w_, hcond_b_, input_w_, input_b_;
  std::vector<Block> blocks_;
  at::Tensor final_ada_w_, final_ada_b_, final_w_, final_b_;
};

}  // namespace kinema::model::torch_impl
