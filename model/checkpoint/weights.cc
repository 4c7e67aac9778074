// DetectWeightsFormat (which reader a weights file needs, from its first bytes) and ReadWeights.
#include "model/checkpoint/weights.h"

#include <cstring>
#include <fstream>

#include "model/checkpoint/safetensors.h"
#include "model/checkpoint/torch_zip.h"

namespace kinema::model {

WeightsFormat DetectWeightsFormat(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw WeightsError(path + ": cannot open for reading");
  unsigned char head[16] = {};
  in.read(reinterpret_cast<char*>(head), sizeof(head));
  const std::streamsize n = in.gcount();
  if (n >= 4 && std::memcmp(head, "PK\x03\x04", 4) == 0) return WeightsFormat::kTorchZip;
  // Legacy torch.save: pickle protocol 2 whose first object is the magic number
  // 0x1950a86a20f9469cfc6c as LONG1.
  static const unsigned char kLegacy[] = {0x80, 0x02, 0x8a, 0x0a, 0x6c, 0xfc, 0x9c,
                                          0x46, 0xf9, 0x20, 0x6a, 0xa8, 0x50, 0x19};
  if (n >= 14 && std::memcmp(head, kLegacy, sizeof(kLegacy)) == 0)
    return WeightsFormat::kTorchLegacy;
  // safetensors: an 8-byte little-endian header length, then the JSON object.
  if (n >= 9 && head[8] == '{' && head[6] == 0 && head[7] == 0) return WeightsFormat::kSafetensors;
  return WeightsFormat::kUnknown;
}

StateDict ReadWeights(const std::string& path, const std::string& torch_entry) {
  switch (DetectWeightsFormat(path)) {
    case WeightsFormat::kTorchZip:
      return ReadTorchCheckpoint(path, torch_entry);
    case WeightsFormat::kSafetensors:
      return ReadSafetensors(path);
    case WeightsFormat::kTorchLegacy:
      throw WeightsError(path +
                         ": the legacy torch.save format (PyTorch < 1.6) is not supported; "
                         "re-save it with torch.save(torch.load(f), f2) in PyTorch >= 1.6");
    case WeightsFormat::kUnknown:
      break;
  }
  throw WeightsError(path + ": neither a torch.save zip file nor safetensors");
}

}  // namespace kinema::model
