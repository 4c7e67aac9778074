// BVH (Biovision hierarchy) motion files: exporting SMPL motion, and a parser for any BVH.
//
// The exporter writes what the 272 data set's reference tool writes (../shared/data/
// clip_000000.bvh): 24 joints — the 22 SMPL joints named "Pelvis", "Left_hip", ... plus
// "Left_palm" and "Right_palm" under the wrists (zero rotation) — in depth-first order with
// children by SMPL index, tab indentation, the root with "Xposition Yposition Zposition
// Zrotation Yrotation Xrotation" and every other joint with "Zrotation Yrotation Xrotation"
// (R = Rz * Ry * Rx, degrees), zero-length End Sites on the feet, head and palms, metres, Y up,
// numbers with 6 decimals. Blender, MotionBuilder and other BVH readers import it.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "model/motion/smpl_body.h"

namespace kinema::model {

// A malformed BVH (the message names the source and line) or an export that cannot be written.
class BvhError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class BvhChannel { kXposition, kYposition, kZposition, kXrotation, kYrotation, kZrotation };

struct BvhJoint {
  std::string name;
  int parent = -1;                          // index in BvhMotion::joints; -1 for the root
  Eigen::Vector3d offset;                   // from the parent, in the parent's frame, file units
  std::vector<BvhChannel> channels;         // in file order (0..6 of them)
  int first_channel = 0;                    // column of channels[0] in BvhMotion::frames
  std::optional<Eigen::Vector3d> end_site;  // the End Site's offset, if the joint has one
};

struct BvhMotion {
  std::vector<BvhJoint> joints;  // in file order (depth-first; parents before children)
  int channel_count = 0;         // sum of the joints' channels
  double frame_time = 0.0;       // s
  // [frames, channel_count] as in the file: positions in file units, rotations in degrees.
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> frames;

  int frame_count() const { return static_cast<int>(frames.rows()); }
  std::optional<int> FindJoint(std::string_view name) const;
  // Joint `joint`'s local rotation at `frame`: the product of its rotation channels in file order
  // (e.g. Zrotation Yrotation Xrotation -> Rz * Ry * Rx); identity without rotation channels.
  Eigen::Matrix3d LocalRotation(int frame, int joint) const;
  // Its position channels (x, y, z), 0 for absent ones. For the root: its world position.
  Eigen::Vector3d Translation(int frame, int joint) const;
};

// Parses BVH text. Throws BvhError naming `source` and the line for: unknown keywords or
// channel names, missing braces, more than 1024 joints or nesting deeper than 256, fewer
// values than Frames x channels (or extra values), a non-numeric or non-finite number, a frame
// time that is not > 0.
BvhMotion ParseBvh(std::string_view text, const std::string& source);
// Reads and parses a file. Throws BvhError (also when it cannot be opened).
BvhMotion ReadBvh(const std::string& path);

struct BvhExportOptions {
  // The OFFSETs, m; offsets[0] is the root's OFFSET. Neutral = the reference file's.
  Skeleton skeleton = NeutralSkeleton();
  // Root position channels. false: the pelvis world position (SmplPose::root_position), which
  // BVH readers place the root at. true: pelvis + skeleton.offsets[0], what the 272 repository's
  // exporter writes (it treats the pelvis path as SMPL `trans`; the body then sits ~0.22 m low).
  bool reference_root_position = false;
};

// BVH text for `poses` (their root_position and local_rotations) at `fps`. Throws BvhError if
// `poses` is empty, fps is not finite and > 0, or a pose holds a non-finite value.
std::string FormatBvh(const std::vector<SmplPose>& poses, double fps,
                      const BvhExportOptions& options = {});
// FormatBvh into a file. Throws BvhError (also when the file cannot be written).
void WriteBvh(const std::string& path, const std::vector<SmplPose>& poses, double fps,
              const BvhExportOptions& options = {});

// The exporter's joint names and parents: SMPL order, then Left_palm (parent 20) and Right_palm
// (parent 21).
inline constexpr int kBvhJointCount = kJointCount + 2;
std::string_view BvhJointName(int joint);
int BvhJointParent(int joint);

}  // namespace kinema::model
