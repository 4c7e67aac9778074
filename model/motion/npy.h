// Reading and writing NumPy .npy arrays (format versions 1.0, 2.0 and 3.0).
//
// Supported: little-endian or byte-order-free dtypes float32, float64, int8/16/32/64,
// uint8/16/32/64 and bool, C order. Fortran order, big-endian data and object arrays are
// rejected with an NpyError naming the file and what was found. Parsing is total: a truncated
// or malformed file is an error, never a crash or an unbounded allocation.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace kinema::model {

class NpyError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class NpyDtype {
  kFloat32,
  kFloat64,
  kInt8,
  kInt16,
  kInt32,
  kInt64,
  kUint8,
  kUint16,
  kUint32,
  kUint64,
  kBool
};

// numpy's descr for a dtype, e.g. "<f4".
const char* NpyDescr(NpyDtype dtype);
// Bytes per element.
int NpyItemSize(NpyDtype dtype);

// An n-dimensional array as stored: shape, dtype and the raw little-endian bytes in C order.
struct NpyArray {
  std::vector<int64_t> shape;  // e.g. {1287, 272}; empty for a 0-d array (one element)
  NpyDtype dtype = NpyDtype::kFloat32;
  std::vector<uint8_t> bytes;  // size() == element_count() * NpyItemSize(dtype)

  int64_t element_count() const;
  // Every element converted to double / float (integers and bools exactly where they fit).
  std::vector<double> ToDoubles() const;
  std::vector<float> ToFloats() const;
};

// Parses the bytes of a .npy file held in memory. `source` names it in error messages.
// Throws NpyError.
NpyArray ParseNpy(std::string_view bytes, const std::string& source);

// Reads a .npy file. Throws NpyError (including when the file cannot be opened).
NpyArray ReadNpy(const std::string& path);

// Serialises an array to .npy bytes (format 1.0, or 2.0 if the header needs it).
// Throws NpyError if bytes.size() does not match shape and dtype.
std::string SerializeNpy(const NpyArray& array);

// Writes C-ordered data with the given shape. Throws NpyError if the product of `shape` differs
// from data.size() or the file cannot be written.
void WriteNpy(const std::string& path, const std::vector<int64_t>& shape,
              const std::vector<float>& data);
void WriteNpy(const std::string& path, const std::vector<int64_t>& shape,
              const std::vector<double>& data);

}  // namespace kinema::model
