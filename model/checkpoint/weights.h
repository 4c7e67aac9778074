// Reading model weights whatever their format (torch.save zip or safetensors: model/checkpoint/
// torch_zip.h and safetensors.h), without Python and without LibTorch.
//
// Every reader is total: a truncated, corrupted or hostile file gives a WeightsError naming the
// file and what is wrong, never a crash or an unbounded allocation. (Zip entries carry CRC-32s,
// which are checked for every entry read.)
#pragma once

#include <string>

#include "model/checkpoint/state_dict.h"

namespace kinema::model {

enum class WeightsFormat {
  kTorchZip,     // torch.save, PyTorch >= 1.6
  kTorchLegacy,  // torch.save, PyTorch < 1.6 (not supported; the message says how to convert)
  kSafetensors,
  kUnknown,
};

// Looks at the first bytes of the file. Throws WeightsError if it cannot be opened.
WeightsFormat DetectWeightsFormat(const std::string& path);

// Reads `path` whatever its format: entry `torch_entry` of a torch.save file, or every tensor
// of a safetensors file. A legacy or unknown format is a WeightsError saying what was found.
StateDict ReadWeights(const std::string& path, const std::string& torch_entry);

}  // namespace kinema::model
