#include "model/checkpoint/tensor_reader.h"

#include "model/checkpoint/torch_zip.h"
#include "model/checkpoint/weights.h"

namespace kinema::model {

TensorReader TensorReader::Open(const std::string& path, const std::string& torch_entry) {
  TensorReader reader;
  reader.path_ = path;
  if (DetectWeightsFormat(path) == WeightsFormat::kSafetensors) {
    reader.safetensors_ = std::make_shared<const SafetensorsFile>(path);
    reader.shapes_ = reader.safetensors_->shapes();
  } else {
    reader.loaded_ = ReadWeights(path, torch_entry);
    reader.shapes_ = ShapesOf(reader.loaded_);
  }
  return reader;
}

TensorData TensorReader::Take(const std::string& name) {
  if (shapes_.find(name) == shapes_.end()) throw WeightsError(path_ + ": no tensor '" + name + "'");
  if (safetensors_) return safetensors_->Read(name);
  const auto it = loaded_.find(name);
  if (it == loaded_.end()) throw WeightsError(path_ + ": tensor '" + name + "' was already read");
  TensorData tensor = std::move(it->second);
  loaded_.erase(it);
  return tensor;
}

}  // namespace kinema::model
