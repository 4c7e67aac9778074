// safetensors (https://github.com/huggingface/safetensors), the project's native weights format:
// an 8-byte little-endian header length, a JSON header, then the raw tensors. It loads with one
// read per tensor and no parsing of tensor data (each tensor in its own buffer, so a model can
// release what it has converted); Python writes it with `safetensors.torch.save_file`. A
// truncated, corrupted or hostile file gives a WeightsError naming the file and what is wrong.
#pragma once

#include <map>
#include <string>

#include "model/checkpoint/state_dict.h"

namespace kinema::model {

// Reads a safetensors file; its "__metadata__" strings go to `metadata` if given.
StateDict ReadSafetensors(const std::string& path,
                          std::map<std::string, std::string>* metadata = nullptr);

// Writes a safetensors file (tensors sorted by element size then name, so every tensor is
// aligned to its element size).
void WriteSafetensors(const std::string& path, const StateDict& tensors,
                      const std::map<std::string, std::string>& metadata = {});

}  // namespace kinema::model
