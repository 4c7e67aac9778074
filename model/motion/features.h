// The 272-dim motion feature frame: its layout, the matrix type that holds a sequence of frames,
// the codec's error type and .npy reading/writing of feature sequences.
//
// Layout of one frame (../shared/REPRESENTATION.md; "heading-free" = with the frame's heading
// removed, see model/motion/rotation.h HeadingAngle):
//   [0:2]     root velocity on the ground plane (x, z), heading-free frame of the previous
//             frame, m per frame; frame 0 holds 0
//   [2:8]     heading change from the previous frame, 6D of a rotation about Y; frame 0 identity
//   [8:74]    22 x (x, y, z) joint positions, heading-free, root on the x/z origin, y above the
//             floor, m
//   [74:140]  22 x (x, y, z) joint velocities, difference of consecutive heading-free positions,
//             m per frame; frame 0 holds 0
//   [140:272] 22 x 6D local joint rotations; joint 0: the global root rotation, heading-free
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>

#include "model/motion/npy.h"

namespace kinema::model {

inline constexpr int kFeatureDim = 272;
inline constexpr int kRootVelocityOffset = 0;   // 2 values
inline constexpr int kHeadingChangeOffset = 2;  // 6 values
inline constexpr int kPositionOffset = 8;       // 22 x 3
inline constexpr int kVelocityOffset = 74;      // 22 x 3
inline constexpr int kRotationOffset = 140;     // 22 x 6

// Any |feature| above this is rejected as corrupt: no real motion has a coordinate, a per-frame
// velocity or a 6D entry near a thousand kilometres, and the bound keeps every sum the decoder
// carries finite.
inline constexpr double kMaxAbsFeature = 1e6;

// [T, 272] (or [T, C] before validation) row-major: one frame per row, contiguous.
using FeatureMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// Invalid input to the codec (shapes, non-finite values, degenerate rotations, bad statistics).
// Messages name what was expected and what was found.
class CodecError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// What channel `c` (0..271) of a frame holds, e.g. "rotation of joint 4 (left_knee)".
std::string FeatureChannelName(int c);

// A 2-D float32/float64 .npy array as features [T, C]. C is not checked here (the decoder does,
// naming the source); a 1-D array of 272 values is read as one frame. Throws CodecError for other
// ranks or integer dtypes; `source` names the array in messages.
FeatureMatrix FeaturesFromNpy(const NpyArray& array, const std::string& source);

// ReadNpy + FeaturesFromNpy. Throws NpyError or CodecError.
FeatureMatrix ReadFeatures(const std::string& path);

// Writes features as float64 [T, C] .npy (what the data set uses). Throws NpyError.
void WriteFeatures(const std::string& path, const FeatureMatrix& features);

}  // namespace kinema::model
