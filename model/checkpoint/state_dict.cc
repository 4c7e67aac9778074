#include "model/checkpoint/state_dict.h"

#include <sys/mman.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <new>
#include <set>
#include <sstream>

#include "model/kernels/packed_linear.h"

namespace kinema::model {
namespace {

template <typename T>
T Load(const uint8_t* p) {
  T value;
  std::memcpy(&value, p, sizeof(T));
  return value;
}

double ElementAsDouble(DType dtype, const uint8_t* p) {
  switch (dtype) {
    case DType::kFloat32:
      return Load<float>(p);
    case DType::kFloat64:
      return Load<double>(p);
    case DType::kFloat16:
      return kernels::Float16ToFloat(Load<uint16_t>(p));
    case DType::kBFloat16:
      return kernels::BFloat16ToFloat(Load<uint16_t>(p));
    case DType::kInt64:
      return static_cast<double>(Load<int64_t>(p));
    case DType::kInt32:
      return Load<int32_t>(p);
    case DType::kInt16:
      return Load<int16_t>(p);
    case DType::kInt8:
      return Load<int8_t>(p);
    case DType::kUint8:
      return p[0];
    case DType::kBool:
      return p[0] != 0 ? 1.0 : 0.0;
  }
  return 0.0;
}

int64_t CountElements(const std::vector<int64_t>& shape) {
  int64_t count = 1;
  for (int64_t dim : shape) {
    if (dim < 0 || (dim != 0 && count > std::numeric_limits<int64_t>::max() / dim)) {
      throw WeightsError("tensor shape " + ShapeString(shape) + " is invalid or overflows");
    }
    count *= dim;
  }
  return count;
}

// At most `limit` names, then "... and N more".
std::string JoinLimited(const std::vector<std::string>& items, size_t limit) {
  std::ostringstream out;
  for (size_t i = 0; i < items.size() && i < limit; ++i) out << "\n    " << items[i];
  if (items.size() > limit) out << "\n    ... and " << items.size() - limit << " more";
  return out.str();
}

}  // namespace

std::shared_ptr<uint8_t> AllocateTensorBytes(size_t bytes) {
  constexpr size_t kHugePage = size_t{2} << 20;
  if (bytes >= kHugePage) {
    const size_t rounded = (bytes + kHugePage - 1) / kHugePage * kHugePage;
    void* p = std::aligned_alloc(kHugePage, rounded);
    if (!p) throw std::bad_alloc();
    madvise(p, rounded, MADV_HUGEPAGE);  // a hint: ignored where huge pages are unavailable
    return std::shared_ptr<uint8_t>(static_cast<uint8_t*>(p), [](uint8_t* q) { std::free(q); });
  }
  return std::shared_ptr<uint8_t>(new uint8_t[std::max<size_t>(bytes, 1)],
                                  std::default_delete<uint8_t[]>());
}

const char* DTypeName(DType dtype) {
  switch (dtype) {
    case DType::kFloat32:
      return "float32";
    case DType::kFloat64:
      return "float64";
    case DType::kFloat16:
      return "float16";
    case DType::kBFloat16:
      return "bfloat16";
    case DType::kInt64:
      return "int64";
    case DType::kInt32:
      return "int32";
    case DType::kInt16:
      return "int16";
    case DType::kInt8:
      return "int8";
    case DType::kUint8:
      return "uint8";
    case DType::kBool:
      return "bool";
  }
  return "?";
}

int DTypeSize(DType dtype) {
  switch (dtype) {
    case DType::kFloat64:
    case DType::kInt64:
      return 8;
    case DType::kFloat32:
    case DType::kInt32:
      return 4;
    case DType::kFloat16:
    case DType::kBFloat16:
    case DType::kInt16:
      return 2;
    case DType::kInt8:
    case DType::kUint8:
    case DType::kBool:
      return 1;
  }
  return 1;
}

std::string ShapeString(const std::vector<int64_t>& shape) {
  std::ostringstream out;
  out << "[";
  for (size_t i = 0; i < shape.size(); ++i) out << (i ? ", " : "") << shape[i];
  out << "]";
  return out.str();
}

TensorData::TensorData(DType dtype, std::vector<int64_t> shape, std::vector<uint8_t> bytes)
    : dtype_(dtype), shape_(std::move(shape)) {
  const uint64_t expected = static_cast<uint64_t>(CountElements(shape_)) * DTypeSize(dtype_);
  if (expected != bytes.size()) {
    throw WeightsError("tensor of shape " + ShapeString(shape_) + " and dtype " +
                       DTypeName(dtype_) + " needs " + std::to_string(expected) + " bytes, got " +
                       std::to_string(bytes.size()));
  }
  auto owned = std::make_shared<std::vector<uint8_t>>(std::move(bytes));
  data_ = owned->data();
  nbytes_ = owned->size();
  owner_ = std::move(owned);
}

TensorData::TensorData(DType dtype, std::vector<int64_t> shape, std::shared_ptr<const void> owner,
                       const uint8_t* data, size_t nbytes)
    : dtype_(dtype),
      shape_(std::move(shape)),
      owner_(std::move(owner)),
      data_(data),
      nbytes_(nbytes) {
  const uint64_t expected = static_cast<uint64_t>(CountElements(shape_)) * DTypeSize(dtype_);
  if (expected != nbytes_) {
    throw WeightsError("tensor of shape " + ShapeString(shape_) + " and dtype " +
                       DTypeName(dtype_) + " needs " + std::to_string(expected) + " bytes, got " +
                       std::to_string(nbytes_));
  }
}

TensorData TensorData::FromFloats(std::vector<int64_t> shape, const std::vector<float>& values) {
  std::vector<uint8_t> bytes(values.size() * sizeof(float));
  if (!values.empty()) std::memcpy(bytes.data(), values.data(), bytes.size());
  return TensorData(DType::kFloat32, std::move(shape), std::move(bytes));
}

int64_t TensorData::numel() const { return CountElements(shape_); }

std::vector<float> TensorData::ToFloats() const {
  const size_t n = static_cast<size_t>(numel());
  std::vector<float> out(n);
  if (dtype_ == DType::kFloat32) {
    if (n > 0) std::memcpy(out.data(), data_, n * sizeof(float));
    return out;
  }
  const int size = DTypeSize(dtype_);
  for (size_t i = 0; i < n; ++i)
    out[i] = static_cast<float>(ElementAsDouble(dtype_, data_ + i * size));
  return out;
}

double TensorData::ScalarValue() const {
  if (numel() != 1) {
    throw WeightsError("expected a one-element tensor, got shape " + ShapeString(shape_));
  }
  return ElementAsDouble(dtype_, data_);
}

TensorShapes ShapesOf(const StateDict& weights) {
  TensorShapes shapes;
  for (const auto& [name, tensor] : weights) shapes.emplace(name, tensor.shape());
  return shapes;
}

void CheckWeights(const StateDict& weights, const std::vector<ExpectedTensor>& expected,
                  const std::string& source) {
  CheckTensorShapes(ShapesOf(weights), expected, source);
}

void CheckTensorShapes(const TensorShapes& found, const std::vector<ExpectedTensor>& expected,
                       const std::string& source) {
  std::vector<std::string> missing, unexpected, misshaped;
  std::set<std::string> wanted;
  for (const ExpectedTensor& e : expected) {
    wanted.insert(e.name);
    const auto it = found.find(e.name);
    if (it == found.end()) {
      missing.push_back(e.name + " " + ShapeString(e.shape));
    } else if (it->second != e.shape) {
      misshaped.push_back(e.name + ": expected " + ShapeString(e.shape) + ", found " +
                          ShapeString(it->second));
    }
  }
  for (const auto& [name, shape] : found) {
    if (!wanted.count(name)) unexpected.push_back(name + " " + ShapeString(shape));
  }
  if (missing.empty() && unexpected.empty() && misshaped.empty()) return;

  constexpr size_t kLimit = 40;
  std::ostringstream message;
  message << source << ": the weights do not match the model";
  if (!missing.empty())
    message << "\n  missing keys (" << missing.size() << "):" << JoinLimited(missing, kLimit);
  if (!unexpected.empty()) {
    message << "\n  unexpected keys (" << unexpected.size()
            << "):" << JoinLimited(unexpected, kLimit);
  }
  if (!misshaped.empty()) {
    message << "\n  mis-shaped keys (" << misshaped.size()
            << "):" << JoinLimited(misshaped, kLimit);
  }
  message << "\n  hint: does the model config (sizes) match these weights?";
  throw WeightsError(message.str());
}

StateDict SelectPrefix(const StateDict& weights, const std::string& prefix, bool strip) {
  StateDict out;
  for (const auto& [name, tensor] : weights) {
    if (name.compare(0, prefix.size(), prefix) == 0) {
      out.emplace(strip ? name.substr(prefix.size()) : name, tensor);
    }
  }
  return out;
}

StateDict StripModulePrefix(const StateDict& weights, const std::string& source) {
  static const std::string kModule = "module.";
  StateDict out;
  for (const auto& [name, tensor] : weights) {
    const std::string key =
        name.compare(0, kModule.size(), kModule) == 0 ? name.substr(kModule.size()) : name;
    if (!out.emplace(key, tensor).second) {
      throw WeightsError(source + ": key '" + name + "' collides with '" + key +
                         "' once the 'module.' prefix is stripped");
    }
  }
  return out;
}

}  // namespace kinema::model
