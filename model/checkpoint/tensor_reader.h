// A weights file read one tensor at a time, whatever its format: a safetensors file tensor by
// tensor from disk (model/checkpoint/safetensors.h), a torch.save file whole into memory and then
// handed out and released tensor by tensor (model/checkpoint/torch_zip.h). A model that converts
// each tensor as it takes it then holds at most one source tensor beside its own copy with
// safetensors, which is what lets a model larger than half the memory load.
#pragma once

#include <memory>
#include <string>

#include "model/checkpoint/safetensors.h"
#include "model/checkpoint/state_dict.h"

namespace kinema::model {

class TensorReader {
 public:
  // Opens `path`: a safetensors file, or a torch.save file whose state dict is the top-level
  // entry `torch_entry` ("" when the top-level object is the state dict itself, as Hugging Face's
  // pytorch_model.bin). Throws WeightsError naming the file (see ReadWeights).
  static TensorReader Open(const std::string& path, const std::string& torch_entry);

  const std::string& path() const { return path_; }
  // Every tensor's name and shape, known before any is read.
  const TensorShapes& shapes() const { return shapes_; }
  // The tensor `name`, after which this reader no longer holds it. Throws WeightsError naming
  // the file and the tensor (unknown, already taken, unreadable).
  TensorData Take(const std::string& name);

 private:
  std::string path_;
  TensorShapes shapes_;
  std::shared_ptr<const SafetensorsFile> safetensors_;  // null for a torch.save file
  StateDict loaded_;                                    // a torch.save file's tensors not yet taken
};

}  // namespace kinema::model
