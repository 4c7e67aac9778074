// torch.save's zip format (PyTorch >= 1.6; the published MotionStreamer checkpoints): a zip
// archive `<name>/data.pkl` + `<name>/data/<key>` (one raw little-endian storage per key). The
// pickle is interpreted by model/checkpoint/pickle.h; only the storages of the selected entry are
// read. LibTorch 1.13's own torch::pickle_load cannot read these files. Every reader is total: a
// truncated, corrupted or hostile file gives a WeightsError naming the file and what is wrong.
// Zip entries carry CRC-32s, which are checked for every entry read.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "model/checkpoint/state_dict.h"

namespace kinema::model {

// The state dict stored under top-level key `entry` of a torch.save file, e.g. "net" (Causal
// TAE) or "trans" (AR model). Other top-level entries (optimizer, scheduler, ...) are parsed
// and skipped. Keys are returned as stored (see StripModulePrefix).
// Throws WeightsError: not a readable zip, CRC mismatch, malformed pickle, no such entry (the
// message lists the top-level keys), an entry that is not a dict of tensors, unsupported dtype,
// a storage too small for its tensor.
StateDict ReadTorchCheckpoint(const std::string& path, const std::string& entry);

// The top-level keys of a torch.save file whose top-level object is a dict.
std::vector<std::string> ListTorchCheckpointEntries(const std::string& path);

// Writes a torch.save-compatible zip file holding {key: OrderedDict(name -> tensor)} for each
// (key, state dict) pair, e.g. {"net": ...}; torch.load reads it. Used to make test and
// benchmark checkpoints; the archive folder is "archive". Throws WeightsError on I/O failure.
void WriteTorchCheckpoint(const std::string& path,
                          const std::vector<std::pair<std::string, StateDict>>& entries);

}  // namespace kinema::model
