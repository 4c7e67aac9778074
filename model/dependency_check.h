// Dependency self-checks for the model library: LibTorch, the BLAS it calls, its thread pool,
// and libzip (used to read .npz data and published .pth checkpoints).
#pragma once

#include <vector>

#include "model/torch/torch_runtime.h"
#include "msgs/runtime/dependency_check.h"

namespace kinema::model {

// Applies `config` (see ApplyTorchRuntime), then checks that the thread count took effect,
// that the BLAS in use is not the reference one, and that a 1792x1792 linear layer (the
// published diffusion head's width) computes correctly; reports its time.
std::vector<msgs::DependencyCheck> CheckDependencies(const TorchRuntimeConfig& config);

}  // namespace kinema::model
