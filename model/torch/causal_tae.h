// The causal temporal autoencoder (the published Causal_HumanTAE) in ATen.
//
// Encoder and decoder are stacks of causal convolutions. Each causal conv left-pads its input
// with zeros by (k - 1) * dilation + 1 - stride; the implementation keeps, per conv, the last
// that-many inputs as "context" instead. A fresh context is all zeros, which is the padding,
// so decoding a whole sequence and decoding it latent by latent (DecodeStep with the context
// carried over) run the same code and give the same frames.
//
// The same code trains the TAE (model/training/tae_training.cc): built from a TensorMap of
// parameters that require gradients, outside InferenceMode, every operation here is an ATen op
// that autograd differentiates. Batches of any size run at once (a fresh context per row).
//
// Immutable after construction; all methods are const and may run concurrently. A
// DecoderState belongs to one stream.
#pragma once

#include <ATen/ATen.h>

#include <map>
#include <string>
#include <vector>

#include "model/checkpoint/state_dict.h"
#include "model/model_config.h"

namespace kinema::model::torch_impl {

// Parameters by state-dict name.
using TensorMap = std::map<std::string, at::Tensor>;

class CausalTae {
 public:
  // `weights`: the checkpoint's 'net' entry (keys tae.*), already checked against
  // ExpectedWeights(config) (see CheckWeights).
  CausalTae(const TaeConfig& config, const StateDict& weights);
  // The same from tensors, which the TAE shares (not copies): a trainer passes its parameters.
  CausalTae(const TaeConfig& config, const TensorMap& weights);

  // Every key and shape the checkpoint must hold for `config`.
  static std::vector<ExpectedTensor> ExpectedWeights(const TaeConfig& config);

  // frames [B, T, frame_dim] (normalised), T >= frames_per_latent -> mu and the clamped
  // logvar, each [B, floor-divided T', latent_dim]. Throws std::invalid_argument for a bad shape.
  void Encode(const at::Tensor& frames, at::Tensor* mu, at::Tensor* logvar) const;

  // The left context of every conv of the decoder.
  struct DecoderState {
    std::vector<at::Tensor> context;  // per conv: [1, channels, context length]
  };
  DecoderState NewDecoderState(int64_t batch = 1) const;
  // latents [B, n, latent_dim] -> frames [B, n * frames_per_latent, frame_dim] (normalised),
  // continuing from `state` (made for batch B).
  at::Tensor DecodeStep(DecoderState* state, const at::Tensor& latents) const;
  // The whole sequences at once: DecodeStep from a fresh state.
  at::Tensor Decode(const at::Tensor& latents) const;

 private:
  struct Conv {
    at::Tensor weight;  // [out, in, kernel]
    at::Tensor bias;    // [out]
    int stride = 1;
    int dilation = 1;
    int64_t context = 0;  // left padding: (kernel - 1) * dilation + 1 - stride
    int slot = -1;        // index of its context in a state
  };
  enum class OpKind { kConv, kRelu, kResidual, kUpsample };
  struct Op {
    OpKind kind;
    Conv conv;   // kConv; kResidual: the dilated k3 conv
    Conv conv2;  // kResidual: the 1x1 conv
  };
  using Stack = std::vector<Op>;

  Conv MakeConv(const TensorMap& weights, const std::string& prefix, int stride, int dilation,
                int* slots) const;
  void AddResidualStack(const TensorMap& weights, const std::string& prefix, Stack* stack,
                        int* slots) const;
  // Runs `stack` on x [1, C, n], reading and updating the contexts in `context`.
  static at::Tensor Run(const Stack& stack, std::vector<at::Tensor>* context, at::Tensor x);
  static std::vector<at::Tensor> FreshContext(const Stack& stack, int slots, int64_t batch);

  TaeConfig config_;
  Stack encoder_;
  int encoder_slots_ = 0;
  at::Tensor proj_weight_, proj_bias_;  // encoder.proj: [2 latent, width], [2 latent]
  at::Tensor decode_proj_weight_, decode_proj_bias_;
  Stack decoder_;
  int decoder_slots_ = 0;
};

}  // namespace kinema::model::torch_impl
