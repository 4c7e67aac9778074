// Conversions between the plain-C++ types of model/ and ATen tensors. Included only by the
// LibTorch translation units under model/torch/.
#pragma once

#include <ATen/ATen.h>
#include <ATen/Parallel.h>

#include <cstring>
#include <string>

#include "model/checkpoint/state_dict.h"
#include "model/float_array.h"
#include "model/kernels/packed_linear.h"

namespace kinema::model::torch_impl {

// The float32 tensor of `data`, sharing its bytes when they are float32 already (the bytes
// stay alive as long as the tensor), converted otherwise.
inline at::Tensor Wrap(const TensorData& data) {
  if (data.dtype() == DType::kFloat32) {
    std::shared_ptr<const void> owner = data.owner();
    return at::from_blob(
        const_cast<uint8_t*>(data.data()), data.shape(), [owner](void*) mutable { owner.reset(); },
        at::TensorOptions().dtype(at::kFloat));
  }
  const std::vector<float> values = data.ToFloats();
  return at::tensor(values, at::kFloat).reshape(data.shape());
}

// The entry `name`, which CheckWeights has guaranteed to exist.
inline const TensorData& Entry(const StateDict& weights, const std::string& name) {
  const auto it = weights.find(name);
  if (it == weights.end()) throw WeightsError("internal: weight '" + name + "' is missing");
  return it->second;
}

inline at::Tensor Param(const StateDict& weights, const std::string& name) {
  return Wrap(Entry(weights, name));
}

// As Param, removing the entry from `weights`: the stored copy is released as soon as nothing
// else holds it, so loading needs little more memory than the model itself.
inline at::Tensor TakeParam(StateDict* weights, const std::string& name) {
  at::Tensor param = Param(*weights, name);
  weights->erase(name);
  return param;
}

// A Linear layer's weight [out, in] packed for the small-batch kernels at `precision`,
// removing the entry from `weights` (as TakeParam).
inline kernels::PackedLinear TakePackedLinear(StateDict* weights, const std::string& name,
                                              kernels::WeightPrecision precision) {
  const at::Tensor w = Wrap(Entry(*weights, name)).contiguous();
  kernels::PackedLinear packed(w.data_ptr<float>(), static_cast<int>(w.size(0)),
                               static_cast<int>(w.size(1)), precision);
  weights->erase(name);
  return packed;
}

// y [rows, out] = x [rows, in] . W^T (+ bias) (+ y if accumulate), contiguous rows, on the
// LibTorch intra-op thread count (the kernels share LibTorch's OpenMP pool).
inline void ApplyLinear(const kernels::PackedLinear& linear, const float* x, int rows, float* y,
                        const float* bias = nullptr, bool accumulate = false) {
  linear.Apply(x, rows, linear.in_features(), y, linear.out_features(), bias, at::get_num_threads(),
               accumulate);
}

inline at::Tensor FromArray(const FloatArray& array) {
  return at::tensor(array.values, at::kFloat).reshape(array.shape);
}

inline FloatArray ToArray(const at::Tensor& tensor) {
  const at::Tensor t = tensor.to(at::kFloat).contiguous();
  std::vector<float> values(static_cast<size_t>(t.numel()));
  if (!values.empty())
    std::memcpy(values.data(), t.data_ptr<float>(), values.size() * sizeof(float));
  return FloatArray(t.sizes().vec(), std::move(values));
}

}  // namespace kinema::model::torch_impl
