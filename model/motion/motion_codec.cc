#include "model/motion/motion_codec.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <utility>

#include "model/motion/rotation.h"

namespace kinema::model {
namespace {

std::string FrameText(int64_t frame) { return "frame " + std::to_string(frame); }

std::string ValueText(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  return std::to_string(v);
}

// 6D -> matrix under the configured policy; `joint` is -1 for the heading change. Returns false if
// the rotation was repaired.
bool SixD(const double* six, DegenerateRotationPolicy policy, int64_t frame, int joint,
          Eigen::Matrix3d* rotation) {
  if (MatrixFrom6d(six, rotation)) return true;
  if (policy == DegenerateRotationPolicy::kThrow) {
    const std::string what = joint < 0 ? std::string("heading change")
                                       : "rotation of joint " + std::to_string(joint) + " (" +
                                             std::string(msgs::kSmplJointNames[joint]) + ")";
    throw CodecError(FrameText(frame) + ": the 6D " + what + " (" + ValueText(six[0]) + ", " +
                     ValueText(six[1]) + ", " + ValueText(six[2]) + ", " + ValueText(six[3]) +
                     ", " + ValueText(six[4]) + ", " + ValueText(six[5]) +
                     ") is degenerate: a row is shorter than " + std::to_string(kDegenerate6dNorm) +
                     " or the rows are parallel");
  }
  return false;
}

void CheckRotation(const Eigen::Matrix3d& r, size_t frame, int joint) {
  const std::string where = FrameText(static_cast<int64_t>(frame)) + ", joint " +
                            std::to_string(joint) + " (" +
                            std::string(msgs::kSmplJointNames[joint]) + ")";
  if (!r.allFinite()) throw CodecError("EncodeSequence: " + where + ": rotation is not finite");
  const double error = (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (error > 1e-4 || r.determinant() < 0.0) {
    throw CodecError("EncodeSequence: " + where +
                     ": expected a rotation matrix (|R^T R - I| <= 1e-4, det = +1), got |R^T R - "
                     "I| = " +
                     std::to_string(error) + ", det = " + std::to_string(r.determinant()));
  }
}

}  // namespace

StreamingDecoder::StreamingDecoder(DecoderConfig config) : config_(std::move(config)) { Reset(); }

void StreamingDecoder::Reset() {
  heading_.setIdentity();
  ground_path_.setZero();
  frames_decoded_ = 0;
  skeleton_ = config_.skeleton;
}

void StreamingDecoder::DecodeFrame(const Eigen::Ref<const Eigen::RowVectorXd>& features,
                                   SmplPose* pose) {
  const int64_t frame = frames_decoded_;
  if (features.size() != kFeatureDim) {
    throw CodecError(FrameText(frame) + ": expected " + std::to_string(kFeatureDim) +
                     " feature values, got " + std::to_string(features.size()));
  }
  const double* f = features.data();
  for (int c = 0; c < kFeatureDim; ++c) {
    if (!(std::abs(f[c]) <= kMaxAbsFeature)) {
      throw CodecError(FrameText(frame) + ", channel " + std::to_string(c) + " (" +
                       FeatureChannelName(c) + "): expected a finite value within +-" +
                       ValueText(kMaxAbsFeature) + ", got " + ValueText(f[c]));
    }
  }
  // Everything that can fail happens before the state changes.
  const DegenerateRotationPolicy policy = config_.on_degenerate_rotation;
  int repaired = 0;
  repaired += !SixD(f + kHeadingChangeOffset, policy, frame, -1, &heading_change_);
  for (int j = 0; j < kJointCount; ++j) {
    repaired += !SixD(f + kRotationOffset + 6 * j, policy, frame, j, &rotations_[j]);
  }
  degenerate_rotations_ += repaired;

  const Eigen::Vector3d velocity(f[kRootVelocityOffset], 0.0, f[kRootVelocityOffset + 1]);
  const Eigen::Vector3d step = heading_.transpose() * velocity;
  ground_path_ += Eigen::Vector2d(step.x(), step.z());
  heading_ = heading_change_ * heading_;
  const Eigen::Matrix3d inverse_heading = heading_.transpose();
  const Eigen::Vector3d ground(ground_path_.x(), 0.0, ground_path_.y());

  pose->root_position = Eigen::Vector3d(ground_path_.x(), f[kPositionOffset + 1], ground_path_.y());
  for (int j = 0; j < kJointCount; ++j) {
    const Eigen::Map<const Eigen::Vector3d> local(f + kPositionOffset + 3 * j);
    pose->positions[j] = inverse_heading * local + ground;
  }
  pose->local_rotations = rotations_;
  pose->local_rotations[0] = inverse_heading * rotations_[0];
  SyncQuaternions(pose);

  if (config_.forward_kinematics) {
    if (config_.measure_skeleton && frame == 0) skeleton_ = MeasureSkeleton(*pose, skeleton_);
    ForwardKinematics(skeleton_, pose->root_position, pose->local_rotations, &pose->fk_positions);
  } else {
    pose->fk_positions = pose->positions;
  }
  ++frames_decoded_;
}

void StreamingDecoder::DecodeChunk(const Eigen::Ref<const FeatureMatrix>& features,
                                   std::vector<SmplPose>* poses) {
  if (features.cols() != kFeatureDim) {
    throw CodecError(FrameText(frames_decoded_) + ": expected " + std::to_string(kFeatureDim) +
                     " columns, got " + std::to_string(features.cols()));
  }
  poses->resize(static_cast<size_t>(features.rows()));
  for (Eigen::Index i = 0; i < features.rows(); ++i) {
    DecodeFrame(features.row(i), &(*poses)[static_cast<size_t>(i)]);
  }
}

std::vector<SmplPose> DecodeSequence(const Eigen::Ref<const FeatureMatrix>& features,
                                     const DecoderConfig& config) {
  if (features.rows() == 0) {
    throw CodecError("DecodeSequence: expected at least 1 frame, got 0");
  }
  StreamingDecoder decoder(config);
  std::vector<SmplPose> poses;
  decoder.DecodeChunk(features, &poses);
  return poses;
}

FeatureMatrix EncodeSequence(const std::vector<SmplPose>& poses) {
  const size_t n = poses.size();
  if (n == 0) throw CodecError("EncodeSequence: expected at least 1 frame, got 0");
  double floor = poses[0].positions[0].y();
  for (size_t i = 0; i < n; ++i) {
    for (int j = 0; j < kJointCount; ++j) {
      CheckRotation(poses[i].local_rotations[j], i, j);
      if (!(poses[i].positions[j].cwiseAbs().maxCoeff() <= kMaxAbsFeature)) {
        throw CodecError("EncodeSequence: " + FrameText(static_cast<int64_t>(i)) + ", joint " +
                         std::to_string(j) + ": expected a finite position within +-" +
                         ValueText(kMaxAbsFeature) + " m, got (" +
                         ValueText(poses[i].positions[j].x()) + ", " +
                         ValueText(poses[i].positions[j].y()) + ", " +
                         ValueText(poses[i].positions[j].z()) + ")");
      }
      floor = std::min(floor, poses[i].positions[j].y());
    }
  }
  const Eigen::Vector3d origin(poses[0].positions[0].x(), floor, poses[0].positions[0].z());

  FeatureMatrix x = FeatureMatrix::Zero(static_cast<Eigen::Index>(n), kFeatureDim);
  double previous_angle = 0.0;
  Eigen::Matrix3d previous_heading = Eigen::Matrix3d::Identity();
  Eigen::Vector3d previous_root = Eigen::Vector3d::Zero();
  std::array<Eigen::Vector3d, kJointCount> previous_local;
  for (size_t i = 0; i < n; ++i) {
    const SmplPose& pose = poses[i];
    double* row = x.row(static_cast<Eigen::Index>(i)).data();
    const double angle = HeadingAngle(pose.local_rotations[0]);
    const Eigen::Matrix3d heading = RotationY(angle);
    const Eigen::Vector3d root = pose.positions[0] - origin;
    if (i == 0) {
      MatrixTo6d(Eigen::Matrix3d::Identity(), row + kHeadingChangeOffset);
    } else {
      const Eigen::Vector3d v = previous_heading * (root - previous_root);
      row[kRootVelocityOffset] = v.x();
      row[kRootVelocityOffset + 1] = v.z();
      MatrixTo6d(RotationY(angle - previous_angle), row + kHeadingChangeOffset);
    }
    for (int j = 0; j < kJointCount; ++j) {
      Eigen::Vector3d p = pose.positions[j] - origin;
      p.x() -= root.x();
      p.z() -= root.z();
      const Eigen::Vector3d local = heading * p;
      Eigen::Map<Eigen::Vector3d>(row + kPositionOffset + 3 * j) = local;
      if (i > 0) {
        Eigen::Map<Eigen::Vector3d>(row + kVelocityOffset + 3 * j) = local - previous_local[j];
      }
      previous_local[j] = local;
      const Eigen::Matrix3d r =
          j == 0 ? Eigen::Matrix3d(heading * pose.local_rotations[0]) : pose.local_rotations[j];
      MatrixTo6d(r, row + kRotationOffset + 6 * j);
    }
    previous_angle = angle;
    previous_heading = heading;
    previous_root = root;
  }
  return x;
}

}  // namespace kinema::model
