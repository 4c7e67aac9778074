// The conversions of kinema_convert: 272-dim features or a recording's SMPL frames to BVH, and
// AMASS .npz to 272-dim features. Each writes its output file and returns the one line the tool
// prints about it. (A recording's robot frames to CSV: retarget/batch.h.)
#pragma once

#include <optional>
#include <string>

#include "model/motion/amass.h"

namespace kinema::model {

struct BvhConversion {
  std::string input;              // .npy [T, 272] features, or a .kbag recording (motion/smpl)
  std::string output;             // the BVH file
  std::string stream;             // .kbag: the stream to export (empty: the only one)
  std::string mean, stddev;       // .npy: de-normalise with these [272] statistics (both or none)
  std::optional<double> fps_in;   // .npy: its frame rate, Hz (default 30); a .kbag has its own
  double fps_out = 0.0;           // the BVH's frame rate, Hz (0: the input's)
  bool measure_skeleton = false;  // OFFSETs from frame 0's joint positions, not the neutral ones
  bool reference_root = false;    // root channels = pelvis + root OFFSET (the 272 exporter's)
};
// Throws std::invalid_argument for options that do not apply to the input (--mean, --std or
// --fps-in with a recording, --stream with features), and the readers' errors naming the file.
// A damaged recording is converted from its intact records, and `warning` says what was skipped
// (it is left empty otherwise).
std::string ConvertToBvh(const BvhConversion& conversion, std::string* warning);

// AMASS .npz -> features .npy (float64 [T, 272]) at options.target_fps.
std::string ConvertAmassToFeatures(const std::string& input, const std::string& output,
                                   const AmassImportOptions& options);

}  // namespace kinema::model
