// Helpers the LibTorch trainers share: parameters <-> state dicts, the per-iteration random
// streams, the learning-rate schedule, and AdamW with its state as plain tensors (so that a
// checkpoint stores it in safetensors and a resumed run continues bit for bit). Included only by
// the trainers' translation units.
#pragma once

#include <ATen/ATen.h>
#include <ATen/CPUGeneratorImpl.h>

#include <cmath>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

#include "model/checkpoint/state_dict.h"
#include "model/torch/causal_tae.h"
#include "model/torch/tensor_util.h"

namespace kinema::model::torch_impl {

// Trainable float32 copies (own storage, requires_grad) of every entry of `weights`.
inline TensorMap ToParameters(const StateDict& weights) {
  TensorMap out;
  for (const auto& [name, data] : weights) {
    at::Tensor parameter = Wrap(data).to(at::kFloat).clone().contiguous();
    parameter.requires_grad_(true);
    out.emplace(name, parameter);
  }
  return out;
}

// The values of `tensors`, float32, under the same names.
inline StateDict ToStateDict(const TensorMap& tensors) {
  StateDict out;
  for (const auto& [name, tensor] : tensors) {
    const at::Tensor t = tensor.detach().to(at::kFloat).contiguous();
    std::vector<float> values(static_cast<size_t>(t.numel()));
    if (!values.empty()) std::memcpy(values.data(), t.data_ptr<float>(), values.size() * 4);
    out.emplace(name, TensorData::FromFloats(t.sizes().vec(), values));
  }
  return out;
}

// `data` rounded to float16 (how trained matrices are shipped: half the size).
inline TensorData ToFloat16(const TensorData& data) {
  const at::Tensor half = Wrap(data).to(at::kHalf).contiguous();
  const uint8_t* bytes = static_cast<const uint8_t*>(half.data_ptr());
  return TensorData(DType::kFloat16, data.shape(),
                    std::vector<uint8_t>(bytes, bytes + half.numel() * 2));
}

// Rounds `weights` as the model folder ships them: matrices and convolution kernels in float16;
// biases, norm scales and the attention scale stay float32. The export and the latent
// extraction both use it, so the AR model learns what the shipped encoder gives.
inline void RoundAsShipped(StateDict* weights) {
  for (auto& [name, tensor] : *weights) {
    if (tensor.shape().size() >= 2) tensor = ToFloat16(tensor);
  }
}

// A 64-bit seed for random stream `stream` of iteration `iteration` (splitmix64 of the three):
// every random draw of an iteration comes from these, so resuming at any iteration reproduces it.
inline uint64_t IterationSeed(uint64_t seed, int64_t iteration, uint64_t stream) {
  uint64_t z = seed * 0x9E3779B97F4A7C15ULL +
               static_cast<uint64_t>(iteration) * 0xBF58476D1CE4E5B9ULL +
               stream * 0x94D049BB133111EBULL;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}
inline at::Generator IterationGenerator(uint64_t seed, int64_t iteration, uint64_t stream) {
  return at::make_generator<at::CPUGeneratorImpl>(IterationSeed(seed, iteration, stream));
}

// Linear warm-up over `warmup` iterations, then a cosine decay to 0 at `iterations`.
// `iteration` is 0-based (the step being taken).
inline double ScheduledLearningRate(double base, int64_t iteration, int64_t warmup,
                                    int64_t iterations) {
  if (iteration < warmup) return base * static_cast<double>(iteration + 1) / (warmup + 1);
  const double span = static_cast<double>(std::max<int64_t>(1, iterations - warmup));
  const double progress = std::min(1.0, (iteration - warmup) / span);
  return base * 0.5 * (1.0 + std::cos(M_PI * progress));
}

// AdamW exactly as torch.optim.AdamW computes it (decoupled weight decay, bias-corrected
// moments, eps added to the corrected root), on tensors this class owns.
class AdamW {
 public:
  struct Options {
    double beta1 = 0.9;
    double beta2 = 0.99;
    double eps = 1e-8;
    double weight_decay = 0.0;
  };
  AdamW(const TensorMap& parameters, Options options) : options_(options) {
    for (const auto& [name, p] : parameters) {
      slots_.push_back({name, p, at::zeros_like(p.detach()), at::zeros_like(p.detach())});
    }
  }

  // One update with learning rate `lr` from the parameters' gradients (a parameter without a
  // gradient is left alone). Clears the gradients.
  void Step(double lr) {
    at::NoGradGuard no_grad;
    ++step_;
    const double correction1 = 1.0 - std::pow(options_.beta1, static_cast<double>(step_));
    const double correction2 = 1.0 - std::pow(options_.beta2, static_cast<double>(step_));
    for (Slot& s : slots_) {
      at::Tensor grad = s.parameter.grad();
      if (!grad.defined()) continue;
      at::Tensor p = s.parameter;
      if (options_.weight_decay != 0.0) p.mul_(1.0 - lr * options_.weight_decay);
      s.exp_avg.mul_(options_.beta1).add_(grad, 1.0 - options_.beta1);
      s.exp_avg_sq.mul_(options_.beta2).addcmul_(grad, grad, 1.0 - options_.beta2);
      const at::Tensor denominator =
          (s.exp_avg_sq.sqrt() / std::sqrt(correction2)).add_(options_.eps);
      p.addcdiv_(s.exp_avg, denominator, -lr / correction1);
      grad.zero_();
    }
  }

  int64_t steps() const { return step_; }
  // The moments as "exp_avg.<name>" and "exp_avg_sq.<name>".
  TensorMap State() const {
    TensorMap out;
    for (const Slot& s : slots_) {
      out.emplace("exp_avg." + s.name, s.exp_avg);
      out.emplace("exp_avg_sq." + s.name, s.exp_avg_sq);
    }
    return out;
  }
  // Restores State() and the step count. Throws WeightsError for a missing or mis-shaped entry.
  void Load(const StateDict& state, int64_t steps) {
    for (Slot& s : slots_) {
      for (auto& [key, target] :
           {std::pair<std::string, at::Tensor*>("exp_avg." + s.name, &s.exp_avg),
            {"exp_avg_sq." + s.name, &s.exp_avg_sq}}) {
        const auto it = state.find(key);
        if (it == state.end() || it->second.shape() != target->sizes().vec()) {
          throw WeightsError("optimizer state: '" + key + "' is missing or mis-shaped");
        }
        target->copy_(Wrap(it->second));
      }
    }
    step_ = steps;
  }

 private:
  struct Slot {
    std::string name;
    at::Tensor parameter, exp_avg, exp_avg_sq;
  };
  Options options_;
  std::vector<Slot> slots_;
  int64_t step_ = 0;
};

}  // namespace kinema::model::torch_impl
