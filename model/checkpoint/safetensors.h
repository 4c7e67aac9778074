// safetensors (https://github.com/huggingface/safetensors), the project's native weights format:
// an 8-byte little-endian header length, a JSON header, then the raw tensors. It loads with one
// read per tensor and no parsing of tensor data (each tensor in its own buffer, so a model can
// release what it has converted); Python writes it with `safetensors.torch.save_file`. A
// truncated, corrupted or hostile file gives a WeightsError naming the file and what is wrong.
#pragma once

#include <functional>
#include <map>
#include <string>

#include "model/checkpoint/state_dict.h"

namespace kinema::model {

// A safetensors file opened for reading one tensor at a time: the header is read and every
// entry checked when it is opened, the tensor data only by Read. For models larger than half
// the memory: each tensor can be converted and released before the next is read.
class SafetensorsFile {
 public:
  // Throws WeightsError naming the file: cannot open, not safetensors, a bad header entry.
  explicit SafetensorsFile(std::string path);
  ~SafetensorsFile();
  SafetensorsFile(const SafetensorsFile&) = delete;
  SafetensorsFile& operator=(const SafetensorsFile&) = delete;

  const std::string& path() const { return path_; }
  TensorShapes shapes() const;
  DType dtype(const std::string& name) const;  // throws WeightsError for an unknown name
  const std::map<std::string, std::string>& metadata() const { return metadata_; }
  // The tensor `name` in its own buffer. Throws WeightsError naming the file and the tensor.
  TensorData Read(const std::string& name) const;

 private:
  struct Entry;
  const Entry& Find(const std::string& name) const;

  std::string path_;
  std::map<std::string, Entry> entries_;
  std::map<std::string, std::string> metadata_;
  uint64_t data_start_ = 0;
};

// Reads a safetensors file; its "__metadata__" strings go to `metadata` if given.
StateDict ReadSafetensors(const std::string& path,
                          std::map<std::string, std::string>* metadata = nullptr);

// One tensor of a file written tensor by tensor.
struct TensorSpec {
  std::string name;
  DType dtype = DType::kFloat32;
  std::vector<int64_t> shape;
};

// Writes a safetensors file holding `specs` without holding them all in memory: `make` is
// called once per spec, as it is written, and must return a tensor of that dtype and shape.
// Tensors are sorted by element size then name, so every tensor is aligned to its element size.
void WriteSafetensors(const std::string& path, const std::vector<TensorSpec>& specs,
                      const std::function<TensorData(const TensorSpec&)>& make,
                      const std::map<std::string, std::string>& metadata = {});

// Writes a safetensors file (tensors sorted by element size then name, so every tensor is
// aligned to its element size).
void WriteSafetensors(const std::string& path, const StateDict& tensors,
                      const std::map<std::string, std::string>& metadata = {});

}  // namespace kinema::model
