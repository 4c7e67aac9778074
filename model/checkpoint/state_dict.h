// Named tensors as a checkpoint holds them, without LibTorch: the common currency between the
// checkpoint readers (model/checkpoint/weights.h) and the model implementations (model/torch/).
//
// A TensorData is an immutable, contiguous, little-endian C-order array. Its bytes are shared:
// copies are cheap, and a tensor read from a safetensors file aliases the file's buffer.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace kinema::model {

// A checkpoint that cannot be read or does not match the model: bad file, missing, unexpected
// or mis-shaped keys. The message names the file and every offending key.
class WeightsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class DType {
  kFloat32,
  kFloat64,
  kFloat16,
  kBFloat16,
  kInt64,
  kInt32,
  kInt16,
  kInt8,
  kUint8,
  kBool
};

const char* DTypeName(DType dtype);  // "float32", "float64", "float16", "bfloat16", "int64", ...
int DTypeSize(DType dtype);          // bytes per element

// "[64, 16]"; "[]" for a 0-dim tensor.
std::string ShapeString(const std::vector<int64_t>& shape);

class TensorData {
 public:
  TensorData() = default;
  // Takes `bytes` (C order, little-endian); throws WeightsError if its size does not match.
  TensorData(DType dtype, std::vector<int64_t> shape, std::vector<uint8_t> bytes);
  // Aliases `nbytes` bytes at `data`, kept alive by `owner`.
  TensorData(DType dtype, std::vector<int64_t> shape, std::shared_ptr<const void> owner,
             const uint8_t* data, size_t nbytes);
  static TensorData FromFloats(std::vector<int64_t> shape, const std::vector<float>& values);

  DType dtype() const { return dtype_; }
  const std::vector<int64_t>& shape() const { return shape_; }
  int64_t numel() const;
  const uint8_t* data() const { return data_; }
  size_t nbytes() const { return nbytes_; }
  // The owner of data(); keep it to keep the bytes alive (e.g. to wrap them without a copy).
  const std::shared_ptr<const void>& owner() const { return owner_; }

  // Every element converted to float32 (float64/16, bfloat16 and integers are converted).
  std::vector<float> ToFloats() const;
  // The single element of a one-element tensor (e.g. a 0-dim float64 parameter), as double.
  // Throws WeightsError if numel() != 1.
  double ScalarValue() const;

 private:
  DType dtype_ = DType::kFloat32;
  std::vector<int64_t> shape_;
  std::shared_ptr<const void> owner_;
  const uint8_t* data_ = nullptr;
  size_t nbytes_ = 0;
};

// `bytes` uninitialised bytes for tensor data. Buffers of 2 MiB or more are 2 MiB-aligned and
// advised to use transparent huge pages: loading a model then takes ~500x fewer page faults.
std::shared_ptr<uint8_t> AllocateTensorBytes(size_t bytes);

// Tensors by name, sorted by name.
using StateDict = std::map<std::string, TensorData>;

// One entry the model needs: its name and shape ({} for a 0-dim tensor).
struct ExpectedTensor {
  std::string name;
  std::vector<int64_t> shape;
};

// Throws WeightsError unless `weights` holds exactly the `expected` keys with the expected
// shapes. The message lists every missing, unexpected and mis-shaped key (expected vs found),
// names `source`, and hints that the model config may not match the weights.
void CheckWeights(const StateDict& weights, const std::vector<ExpectedTensor>& expected,
                  const std::string& source);

// Tensor shapes by name, as a file lists them before any tensor is read.
using TensorShapes = std::map<std::string, std::vector<int64_t>>;
// The shapes of `weights`.
TensorShapes ShapesOf(const StateDict& weights);
// CheckWeights on the shapes alone.
void CheckTensorShapes(const TensorShapes& found, const std::vector<ExpectedTensor>& expected,
                       const std::string& source);

// Returns the entries whose names start with `prefix`, with the prefix removed if `strip`.
StateDict SelectPrefix(const StateDict& weights, const std::string& prefix, bool strip);

// Removes a leading "module." (written by DataParallel) from every key. Throws WeightsError if
// stripping makes two keys collide.
StateDict StripModulePrefix(const StateDict& weights, const std::string& source);

}  // namespace kinema::model
