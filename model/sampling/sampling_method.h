// Which sampler denoises a latent: the published DDPM (exact mode) or a few-step one.
#pragma once

#include <string>

namespace kinema::model {

// All three run on the same epsilon-prediction head and schedule, with no retraining; only
// DDPM reproduces the published implementation (the parity suite's mode).
enum class SamplingMethod {
  kDdpm,       // the published ancestral sampler: a DDPM reverse step and fresh noise per step
  kDdim,       // DDIM with eta = 0: deterministic given x_T (draws no per-step noise)
  kDpmSolver,  // DPM-Solver++(2M): a second-order multistep solver of the probability-flow ODE
               // on the x0 prediction (deterministic given x_T; first order at the first and
               // the last step)
};

// "ddpm", "ddim", "dpm-solver++".
const char* SamplingMethodName(SamplingMethod method);
// The inverse of SamplingMethodName; throws std::invalid_argument naming the bad value and the
// accepted names.
SamplingMethod ParseSamplingMethod(const std::string& name);

}  // namespace kinema::model
