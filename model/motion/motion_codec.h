// Decoding and encoding the 272-dim motion representation (../shared/REPRESENTATION.md; layout
// in model/motion/features.h). Inputs are de-normalised features (see model/motion/normalizer.h).
//
// Decoding, per frame i, with H[-1] = I and the ground path r[-1] = 0:
//   H[i] = M(d[i]) H[i-1]                    heading, from the 6D heading change [2:8]
//   r[i] = r[i-1] + (H[i-1]^T (vx, 0, vz)).xz ground path of the root, from [0:2]
//   root_position = (r.x, y of joint 0 in [8:74], r.z)
//   route A: positions[j] = H[i]^T p_j + (r.x, 0, r.z)       (p_j from [8:74])
//   rotations from [140:272] (Gram-Schmidt), root: H[i]^T R_0
//   route B: fk_positions = ForwardKinematics(skeleton, root_position, rotations)
// Route A carries the true body shape of the data; route B the skeleton's (neutral by default),
// so the two differ by a few centimetres unless the skeleton is measured from the data.
//
// The whole-sequence decoder is the streaming decoder run over every frame, so decoding in
// chunks of any size gives bit-identical results.
#pragma once

#include <cstdint>
#include <vector>

#include "model/motion/features.h"
#include "model/motion/smpl_body.h"

namespace kinema::model {

// What the decoder does with a degenerate 6D rotation (a zero row, or parallel rows; see
// MatrixFrom6d in model/motion/rotation.h).
enum class DegenerateRotationPolicy {
  kThrow,   // CodecError naming the frame and the joint (the default)
  kRepair,  // MatrixFrom6d's documented fallback rotation; counted in degenerate_rotations()
};

struct DecoderConfig {
  Skeleton skeleton = NeutralSkeleton();  // route B rest offsets, m (offsets[0] is not used)
  bool forward_kinematics = true;         // fill SmplPose::fk_positions (route B); ~25% of cost
  // Route B with the body's own offsets, measured from the first decoded frame (route A
  // positions + rotations, MeasureSkeleton) instead of `skeleton`. Needs forward_kinematics.
  bool measure_skeleton = false;
  DegenerateRotationPolicy on_degenerate_rotation = DegenerateRotationPolicy::kThrow;
};

// Decodes a stream of 272-dim frames one at a time, carrying the heading and the root's ground
// path from each frame to the next. The configuration is fixed at construction; the state is
// preallocated, and DecodeFrame allocates nothing (DecodeChunk only when `poses` must grow).
//
// Errors: every check happens before any state changes, so after a CodecError the decoder is
// exactly as before the failed call and the stream can continue with the next frame.
// Threading: one decoder per stream; not safe to share between threads without a lock.
class StreamingDecoder {
 public:
  explicit StreamingDecoder(DecoderConfig config = {});

  // Starts a new sequence: the next frame is frame 0 (identity heading, root path at 0).
  void Reset();

  // Decodes the next frame. `features`: [272] de-normalised. Throws CodecError if the size is not
  // 272, a value is NaN, infinite or beyond kMaxAbsFeature, or (with kThrow) a 6D rotation is
  // degenerate. Every output field of `pose` is written.
  void DecodeFrame(const Eigen::Ref<const Eigen::RowVectorXd>& features, SmplPose* pose);

  // Decodes `features` [n, 272] as the next n frames; `poses` is resized to n. n = 0 is a no-op.
  // Throws CodecError on a wrong column count (before decoding anything) or as DecodeFrame (the
  // frames before the failing one stay decoded and consumed, the failing one is not).
  void DecodeChunk(const Eigen::Ref<const FeatureMatrix>& features, std::vector<SmplPose>* poses);

  const DecoderConfig& config() const { return config_; }
  int64_t frames_decoded() const { return frames_decoded_; }
  // Heading H of the last decoded frame (world -> heading-free frame); identity before frame 0.
  const Eigen::Matrix3d& heading() const { return heading_; }
  // The root's ground path (x, z) after the last decoded frame, m.
  const Eigen::Vector2d& ground_path() const { return ground_path_; }
  // The skeleton route B uses (measured after frame 0 when config().measure_skeleton).
  const Skeleton& skeleton() const { return skeleton_; }
  // How many 6D rotations kRepair has replaced since construction.
  int64_t degenerate_rotations() const { return degenerate_rotations_; }

 private:
  DecoderConfig config_;
  Eigen::Matrix3d heading_;
  Eigen::Vector2d ground_path_;
  int64_t frames_decoded_ = 0;
  int64_t degenerate_rotations_ = 0;
  Skeleton skeleton_;
  // Workspace: the heading change and the 22 joint rotations of the frame being decoded.
  Eigen::Matrix3d heading_change_;
  JointRotations rotations_;
};

// Decodes a whole sequence [T, 272] (T >= 1). Throws CodecError on T = 0 or as StreamingDecoder.
std::vector<SmplPose> DecodeSequence(const Eigen::Ref<const FeatureMatrix>& features,
                                     const DecoderConfig& config = {});

// Encodes consecutive frames into [T, 272] features (the codec is rate-agnostic: velocities are
// per frame; MotionStreamer expects 30 fps). Reads pose.local_rotations ([0] = global root
// rotation) and pose.positions (global joints, m; joint 0 is the root) and nothing else:
//   origin: frame 0's root on the x/z origin; floor: the lowest joint of the sequence at y = 0;
//   heading h[i] = HeadingAngle(local_rotations[0]), H[i] = RotationY(h[i]), removed from the
//   positions, velocities and root rotation; heading change RotationY(h[i] - h[i-1]).
// Throws CodecError on T = 0, a position that is not finite or beyond kMaxAbsFeature (so every
// output is finite), or a matrix that is not a rotation (non-finite, |R^T R - I| > 1e-4 or
// det < 0), naming the frame and the joint.
FeatureMatrix EncodeSequence(const std::vector<SmplPose>& poses);

}  // namespace kinema::model
