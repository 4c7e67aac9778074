#include "model/dataset/motion_quality.h"

#include <algorithm>
#include <cmath>

#include "model/dataset/body_plan.h"
#include "model/motion/rotation.h"

namespace kinema::model {
namespace {

using Eigen::Vector3d;

double Horizontal(const Vector3d& v) { return std::hypot(v.x(), v.z()); }

bool Fixed(FootContact c) { return c == FootContact::kFlat || c == FootContact::kToe; }

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[static_cast<size_t>(q * static_cast<double>(v.size() - 1))];
}

double LowestFootJoint(const SmplPose& pose, int side) {
  return std::min(pose.positions[7 + side].y(), pose.positions[10 + side].y());
}

}  // namespace

void KinematicQuality::Merge(const KinematicQuality& o) {
  clips += o.clips;
  frames += o.frames;
  contact_samples += o.contact_samples;
  sliding_sum += o.sliding_sum;
  max_sliding = std::max(max_sliding, o.max_sliding);
  max_contact_height = std::max(max_contact_height, o.max_contact_height);
  near_floor_samples += o.near_floor_samples;
  near_floor_sliding_sum += o.near_floor_sliding_sum;
  min_joint_height = std::min(min_joint_height, o.min_joint_height);
  max_joint_speed = std::max(max_joint_speed, o.max_joint_speed);
  max_joint_acceleration = std::max(max_joint_acceleration, o.max_joint_acceleration);
  max_angular_speed = std::max(max_angular_speed, o.max_angular_speed);
  knee_violations += o.knee_violations;
  elbow_violations += o.elbow_violations;
  range_violations += o.range_violations;
  min_pelvis_ratio = std::min(min_pelvis_ratio, o.min_pelvis_ratio);
  max_pelvis_ratio = std::max(max_pelvis_ratio, o.max_pelvis_ratio);
}

double KneeFlexion(const SmplPose& pose, int side) {
  const Vector3d thigh = pose.positions[4 + side] - pose.positions[1 + side];
  const Vector3d shank = pose.positions[7 + side] - pose.positions[4 + side];
  return std::acos(std::clamp(thigh.normalized().dot(shank.normalized()), -1.0, 1.0));
}

KinematicQuality MeasureKinematics(const std::vector<SmplPose>& poses,
                                   const std::vector<FrameContacts>& contacts,
                                   const Skeleton& skeleton, double fps,
                                   const JointLimits& limits) {
  KinematicQuality q;
  q.clips = 1;
  q.frames = static_cast<int64_t>(poses.size());
  const synthesis::BodyGeometry geometry(skeleton);
  const bool labelled = contacts.size() == poses.size();
  for (size_t i = 0; i < poses.size(); ++i) {
    const SmplPose& pose = poses[i];
    for (int j = 0; j < kJointCount; ++j) {
      q.min_joint_height = std::min(q.min_joint_height, pose.positions[j].y());
    }
    // Joint ranges.
    for (int side = 0; side < 2; ++side) {
      const Vector3d knee = AxisAngleFromMatrix(pose.local_rotations[4 + side]);
      if (knee.x() < -limits.hinge_tolerance || std::abs(knee.y()) > limits.hinge_tolerance ||
          std::abs(knee.z()) > limits.hinge_tolerance || knee.norm() > limits.knee_max) {
        ++q.knee_violations;
      }
      const Vector3d elbow = AxisAngleFromMatrix(pose.local_rotations[18 + side]);
      const double flexion = side == 0 ? -elbow.y() : elbow.y();
      if (flexion < -limits.hinge_tolerance || std::abs(elbow.x()) > limits.hinge_tolerance ||
          std::abs(elbow.z()) > limits.hinge_tolerance || elbow.norm() > limits.elbow_max) {
        ++q.elbow_violations;
      }
    }
    const auto beyond = [&](int joint, double max) {
      return AxisAngleFromMatrix(pose.local_rotations[joint]).norm() > max;
    };
    for (int j : {1, 2}) q.range_violations += beyond(j, limits.hip_max);
    for (int j : {7, 8}) q.range_violations += beyond(j, limits.ankle_max);
    for (int j : {3, 6, 9}) q.range_violations += beyond(j, limits.spine_max);
    for (int j : {12, 15}) q.range_violations += beyond(j, limits.neck_head_max);
    for (int j : {13, 14}) q.range_violations += beyond(j, limits.collar_max);
    for (int j : {20, 21}) q.range_violations += beyond(j, limits.wrist_max);

    if (i >= 1) {
      const SmplPose& prev = poses[i - 1];
      for (int j = 0; j < kJointCount; ++j) {
        q.max_joint_speed =
            std::max(q.max_joint_speed, (pose.positions[j] - prev.positions[j]).norm() * fps);
        q.max_angular_speed =
            std::max(q.max_angular_speed,
                     RotationAngleBetween(pose.local_rotations[j], prev.local_rotations[j]) * fps);
        if (i + 1 < poses.size()) {
          const Vector3d a =
              (poses[i + 1].positions[j] - 2.0 * pose.positions[j] + prev.positions[j]) * fps * fps;
          q.max_joint_acceleration = std::max(q.max_joint_acceleration, a.norm());
        }
      }
      for (int side = 0; side < 2; ++side) {
        const int toe = 10 + side, ankle = 7 + side;
        if (pose.positions[toe].y() < 0.02 && prev.positions[toe].y() < 0.02) {
          ++q.near_floor_samples;
          q.near_floor_sliding_sum += Horizontal(pose.positions[toe] - prev.positions[toe]) * fps;
        }
        if (!labelled || !Fixed(contacts[i][side]) || !Fixed(contacts[i - 1][side])) continue;
        double slide = Horizontal(pose.positions[toe] - prev.positions[toe]) * fps;
        if (contacts[i][side] == FootContact::kFlat &&
            contacts[i - 1][side] == FootContact::kFlat) {
          slide = std::max(slide, Horizontal(pose.positions[ankle] - prev.positions[ankle]) * fps);
        }
        ++q.contact_samples;
        q.sliding_sum += slide;
        q.max_sliding = std::max(q.max_sliding, slide);
        q.max_contact_height = std::max(q.max_contact_height, std::abs(pose.positions[toe].y()));
      }
    }
    if (labelled &&
        (contacts[i][0] != FootContact::kNone || contacts[i][1] != FootContact::kNone)) {
      const double ratio = pose.positions[0].y() / geometry.standing_height;
      q.min_pelvis_ratio = std::min(q.min_pelvis_ratio, ratio);
      q.max_pelvis_ratio = std::max(q.max_pelvis_ratio, ratio);
    }
  }
  return q;
}

JumpAnalysis AnalyzeJumps(const std::vector<SmplPose>& poses, double fps) {
  JumpAnalysis analysis;
  const int n = static_cast<int>(poses.size());
  if (n < 3) return analysis;
  std::array<double, 2> contact_level{};
  for (int side = 0; side < 2; ++side) {
    std::vector<double> heights;
    for (const SmplPose& pose : poses) heights.push_back(LowestFootJoint(pose, side));
    contact_level[side] = Percentile(heights, 0.1);
  }
  std::vector<bool> airborne(static_cast<size_t>(n));
  std::vector<double> standing;
  for (int i = 0; i < n; ++i) {
    const SmplPose& pose = poses[static_cast<size_t>(i)];
    bool up = true, down = true;
    for (int side = 0; side < 2; ++side) {
      const double rise = LowestFootJoint(pose, side) - contact_level[side];
      up = up && rise > 0.03;
      down = down && rise < 0.02;
    }
    airborne[static_cast<size_t>(i)] = up;
    if (down && KneeFlexion(pose, 0) < 0.45 && KneeFlexion(pose, 1) < 0.45) {
      standing.push_back(pose.positions[0].y());
    }
  }
  analysis.standing_pelvis_height =
      standing.empty() ? poses.front().positions[0].y() : Median(standing);
  const int min_frames = std::max(2, static_cast<int>(std::lround(2.0 * fps / 30.0)));
  int previous_landing = 0;
  for (int i = 0; i < n;) {
    if (!airborne[static_cast<size_t>(i)]) {
      ++i;
      continue;
    }
    int j = i;
    while (j < n && airborne[static_cast<size_t>(j)]) ++j;
    const int takeoff = i - 1, landing = j;
    if (j - i >= min_frames && takeoff >= 0 && landing < n) {
      JumpEvent e;
      e.takeoff_frame = takeoff;
      e.landing_frame = landing;
      e.flight_time = (j - i) / fps;
      double apex = -1e9, clearance = -1e9;
      for (int k = i; k < j; ++k) {
        const SmplPose& pose = poses[static_cast<size_t>(k)];
        apex = std::max(apex, pose.positions[0].y());
        clearance = std::max(clearance, std::min(LowestFootJoint(pose, 0) - contact_level[0],
                                                 LowestFootJoint(pose, 1) - contact_level[1]));
      }
      e.pelvis_rise = apex - analysis.standing_pelvis_height;
      e.foot_clearance = clearance;
      const int window = std::max(previous_landing, takeoff - static_cast<int>(fps));
      double low = 1e9;
      for (int k = window; k <= takeoff; ++k)
        low = std::min(low, poses[static_cast<size_t>(k)].positions[0].y());
      e.crouch_depth = analysis.standing_pelvis_height - low;
      const SmplPose& before = poses[static_cast<size_t>(takeoff)];
      const int settled = std::min(n - 1, landing + static_cast<int>(std::lround(0.1 * fps)));
      const SmplPose& after = poses[static_cast<size_t>(settled)];
      const Vector3d feet_before = 0.5 * (before.positions[7] + before.positions[8]);
      const Vector3d feet_after = 0.5 * (after.positions[7] + after.positions[8]);
      const Vector3d delta = feet_after - feet_before;
      e.hop_length = Horizontal(delta);
      const double yaw = -HeadingAngle(before.local_rotations[0]);
      const Vector3d local = RotationY(-yaw) * delta;
      e.hop_direction = e.hop_length > 0.05 ? std::atan2(local.x(), local.z()) : 0.0;
      double knee = 0.0;
      const int end = std::min(n - 1, landing + static_cast<int>(std::lround(0.5 * fps)));
      for (int k = landing; k <= end; ++k) {
        const SmplPose& pose = poses[static_cast<size_t>(k)];
        knee = std::max(knee, 0.5 * (KneeFlexion(pose, 0) + KneeFlexion(pose, 1)));
      }
      e.landing_knee_flexion = knee;
      analysis.jumps.push_back(e);
      previous_landing = landing;
    }
    i = j;
  }
  return analysis;
}

GaitStats MeasureGait(const std::vector<SmplPose>& poses,
                      const std::vector<FrameContacts>& contacts, double fps) {
  GaitStats stats;
  if (contacts.size() != poses.size() || poses.size() < 3) return stats;
  std::array<std::vector<int>, 2> onsets;
  int stance_frames = 0, counted_frames = 0;
  for (size_t i = 1; i < poses.size(); ++i) {
    for (int side = 0; side < 2; ++side) {
      if (contacts[i - 1][side] == FootContact::kNone && contacts[i][side] != FootContact::kNone) {
        onsets[side].push_back(static_cast<int>(i));
      }
    }
  }
  std::vector<int> all;
  for (int side = 0; side < 2; ++side)
    all.insert(all.end(), onsets[side].begin(), onsets[side].end());
  std::sort(all.begin(), all.end());
  if (all.size() < 5) return stats;
  const int first = all.front(), last = all.back();
  const double span = (last - first) / fps;
  stats.cadence = 60.0 * static_cast<double>(all.size() - 1) / span;
  double stride_sum = 0.0, oscillation_sum = 0.0;
  int strides = 0;
  for (int side = 0; side < 2; ++side) {
    const std::vector<int>& o = onsets[side];
    for (size_t k = 1; k < o.size(); ++k) {
      const int a = o[k - 1], b = o[k];
      stride_sum += Horizontal(poses[static_cast<size_t>(b)].positions[7 + side] -
                               poses[static_cast<size_t>(a)].positions[7 + side]);
      double lo = 1e9, hi = -1e9;
      for (int f = a; f <= b; ++f) {
        lo = std::min(lo, poses[static_cast<size_t>(f)].positions[0].y());
        hi = std::max(hi, poses[static_cast<size_t>(f)].positions[0].y());
        ++counted_frames;
        stance_frames += contacts[static_cast<size_t>(f)][side] != FootContact::kNone;
      }
      oscillation_sum += hi - lo;
      ++strides;
    }
  }
  if (strides < 2) return stats;
  stats.strides = strides;
  stats.stride_length = stride_sum / strides;
  stats.pelvis_oscillation = oscillation_sum / strides;
  stats.duty_factor = static_cast<double>(stance_frames) / std::max(counted_frames, 1);
  stats.speed = Horizontal(poses[static_cast<size_t>(last)].positions[0] -
                           poses[static_cast<size_t>(first)].positions[0]) /
                span;
  return stats;
}

}  // namespace kinema::model
