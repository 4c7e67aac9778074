// The diffusion head of the published model (SimpleMLPAdaLN), and the Denoiser that drives it
// for classifier-free-guided sampling.
//
// The network splits in two parts:
//  * modulations: y = time_embed(t) + cond_embed(c), then every block's and the final layer's
//    adaLN Linear(SiLU(y)). They depend on (t, c) only, not on x. time_embed(t) is tabulated for
//    every timestep at load; during sampling the modulations of all steps of a latent are one
//    batch of large GEMMs, computed once per latent.
//  * prediction: x through input_proj, the residual blocks and the final layer, given its
//    modulation rows. This is the per-step work: a few small-batch linear layers on
//    preallocated buffers and loops, with no tensor allocation.
// Every linear layer runs on the small-batch kernels (model/kernels/), its weights held at the
// config's precision.head (per-step layers) or precision.head_modulation (the rest).
// Both parts are the same code for a plain forward (tests) and for sampling.
#pragma once

#include <ATen/ATen.h>

#include <vector>

#include "model/checkpoint/state_dict.h"
#include "model/kernels/packed_linear.h"
#include "model/model_config.h"
#include "model/sampling/latent_sampler.h"

namespace kinema::model::torch_impl {

// Buffers for `rows` rows of the head.
struct HeadWorkspace {
  int rows = 0;
  at::Tensor h;        // [rows, width]: the residual stream
  at::Tensor normed;   // [rows, width]
  at::Tensor hidden;   // [rows, width]
  at::Tensor mlp_out;  // [rows, width]
  at::Tensor y;        // [rows, width]: SiLU(time_embed + cond_embed)
};

class DiffusionHead {
 public:
  // `weights`: the 'trans' state dict, already checked against ExpectedWeights(config).
  DiffusionHead(const ModelConfig& config, StateDict* weights);
  // The keys under diff_loss.net.
  static std::vector<ExpectedTensor> ExpectedWeights(const ModelConfig& config);

  int latent_dim() const { return latent_dim_; }
  int width() const { return width_; }
  // Values per modulation row: blocks * 3 * width (shift, scale, gate) + 2 * width (final).
  int64_t modulation_width() const { return static_cast<int64_t>(blocks_.size() * 3 + 2) * width_; }
  HeadWorkspace NewWorkspace(int rows) const;

  // timestep_embedding(t, frequency_dim): [n, frequency_dim], cos half first.
  at::Tensor TimestepFrequencies(const at::Tensor& timesteps) const;

  // Modulation rows for (t[i], c[i]), i < ws->rows: `c` is [rows, cond_dim], `mods` a
  // [rows, modulation_width()] tensor. t must lie in [0, train_steps).
  void Modulations(const int64_t* t, const float* c, at::Tensor* mods, HeadWorkspace* ws) const;
  // eps [rows, latent_dim] for x [rows, latent_dim] and modulation rows `mods` (rows x
  // modulation_width(), contiguous), rows = ws->rows.
  void Predict(const float* x, const float* mods, float* eps, HeadWorkspace* ws) const;

 private:
  struct Block {
    at::Tensor ln_weight, ln_bias;   // [W]
    kernels::PackedLinear fc1, fc2;  // W -> W
    at::Tensor fc1_bias, fc2_bias;   // [W]
  };
  // LayerNorm(eps 1e-6; affine if weight) of h, then * (1 + scale) + shift, into normed.
  void Modulate(const float* h, const float* weight, const float* bias, const float* shift,
                const float* scale, float* normed) const;

  int latent_dim_ = 0;
  int width_ = 0;
  int frequency_dim_ = 0;
  int train_steps_ = 0;
  at::Tensor time_table_;        // [train_steps, W]: time_embed(t)
  kernels::PackedLinear cond_;   // cond_dim -> W
  at::Tensor cond_bias_;         // [W]
  kernels::PackedLinear input_;  // latent -> W
  at::Tensor input_bias_;        // [W]
  std::vector<Block> blocks_;
  // Every block's adaLN Linear (W -> 3W) and the final layer's (W -> 2W), as one layer whose
  // output row is a modulation row; its bias [modulation_width()].
  kernels::PackedLinear modulation_;
  std::vector<float> modulation_bias_;
  kernels::PackedLinear final_;  // W -> latent
  at::Tensor final_bias_;        // [latent]
};

// Noise predictions for a stream: SetConditions computes the modulations of every step of
// the coming latent (both branches) in one batch; PredictNoise runs the head on 2 rows (x with
// the conditional and the unconditional modulations), or 1 row without guidance.
class HeadDenoiser final : public Denoiser {
 public:
  // `timesteps`: the model timestep of each sampler step (LatentSampler::timesteps()).
  // `guided`: whether the unconditional branch is computed. `head` must outlive this.
  HeadDenoiser(const DiffusionHead& head, std::vector<int64_t> timesteps, int cond_dim,
               bool guided);

  int latent_dim() const override { return head_.latent_dim(); }
  void SetConditions(const float* cond, const float* uncond) override;
  void PredictNoise(int step, const float* x, float* eps_cond, float* eps_uncond) override;

 private:
  const DiffusionHead& head_;
  std::vector<int64_t> timesteps_;
  int cond_dim_;
  int branches_;
  std::vector<int64_t> row_timesteps_;  // [steps * branches]
  std::vector<float> row_conditions_;   // [steps * branches, cond_dim]
  at::Tensor mods_;                     // [steps * branches, modulation_width]
  HeadWorkspace mods_ws_;               // steps * branches rows
  HeadWorkspace step_ws_;               // branches rows
  std::vector<float> x_rows_, eps_rows_;
};

// Noise predictions for a batch of streams' latents, as HeadDenoiser computes them for each:
// SetConditions computes the modulations of every step for every row (an item's conditional
// row, then its unconditional one if guided) in one batch; PredictNoise runs the head once on
// all rows. The buffers grow to the largest batch seen and are reused; a batch uses views of
// their first rows, so a steady batch size allocates no tensor storage.
class BatchHeadDenoiser final : public BatchDenoiser {
 public:
  // As HeadDenoiser. `head` must outlive this.
  BatchHeadDenoiser(const DiffusionHead& head, std::vector<int64_t> timesteps, int cond_dim);

  int latent_dim() const override { return head_.latent_dim(); }
  const std::vector<int64_t>& timesteps() const { return timesteps_; }
  void SetConditions(int count, const float* const* cond, const float* const* uncond) override;
  void PredictNoise(int step, const float* x, float* eps_cond, float* eps_uncond) override;

 private:
  void Reserve(int rows);  // capacity for `rows` head rows per step

  const DiffusionHead& head_;
  std::vector<int64_t> timesteps_;
  int cond_dim_;
  int capacity_ = 0;                    // head rows per step the buffers hold
  int rows_ = 0;                        // of the current batch
  std::vector<int> item_rows_;          // [count + 1]: first row of each item; guided: 2 rows
  std::vector<int64_t> row_timesteps_;  // [steps * rows]
  std::vector<float> row_conditions_;   // [steps * rows, cond_dim]
  at::Tensor mods_all_;                 // [steps * capacity, modulation_width]
  at::Tensor y_all_;                    // [steps * capacity, width]
  HeadWorkspace step_all_;              // capacity rows
  HeadWorkspace mods_ws_, step_ws_;     // views of the first rows of the above
  at::Tensor mods_;
  std::vector<float> x_rows_, eps_rows_;
};

}  // namespace kinema::model::torch_impl
