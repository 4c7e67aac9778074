#include "model/sampling/sampling_method.h"

#include <stdexcept>

namespace kinema::model {

const char* SamplingMethodName(SamplingMethod method) {
  switch (method) {
    case SamplingMethod::kDdpm:
      return "ddpm";
    case SamplingMethod::kDdim:
      return "ddim";
    case SamplingMethod::kDpmSolver:
      return "dpm-solver++";
  }
  return "?";
}

SamplingMethod ParseSamplingMethod(const std::string& name) {
  for (SamplingMethod m :
       {SamplingMethod::kDdpm, SamplingMethod::kDdim, SamplingMethod::kDpmSolver}) {
    if (name == SamplingMethodName(m)) return m;
  }
  throw std::invalid_argument("unknown sampler '" + name +
                              "' (expected ddpm, ddim or dpm-solver++)");
}

}  // namespace kinema::model
