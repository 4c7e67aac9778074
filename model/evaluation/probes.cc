// The kinematic probes of the prompt-following evaluation (model/evaluation/evaluation.h). Each
// reads the decoded poses only, so the same rule judges generated motion and the data set's own
// clips.
#include "model/evaluation/probes.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "msgs/smpl_skeleton.h"

namespace kinema::model {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDegrees = 180.0 / kPi;
// A pelvis displacement no human motion reaches: such a probe value means broken motion.
constexpr double kImplausibleMetres = 1.0;

std::string Format(const char* format, double value) {
  char text[160];
  std::snprintf(text, sizeof(text), format, value);
  return text;
}

double Yaw(const SmplPose& pose) {
  return std::atan2(pose.root_orientation(0, 2), pose.root_orientation(2, 2));
}

// The pelvis's lowest and highest height over the motion, and the standing height both are
// measured from (StartingPelvisHeight; the extremes are at least as far out as it).
struct PelvisHeights {
  double standing = 0.0, lowest = 0.0, highest = 0.0;
};
PelvisHeights MeasurePelvisHeights(const std::vector<SmplPose>& poses) {
  PelvisHeights h;
  h.standing = StartingPelvisHeight(poses);
  h.lowest = h.highest = h.standing;
  for (const SmplPose& pose : poses) {
    h.lowest = std::min(h.lowest, pose.positions[0].y());
    h.highest = std::max(h.highest, pose.positions[0].y());
  }
  return h;
}

ProbeResult NoMotion() { return {false, 0.0, "no frames"}; }

// Walk forward: the root advances >= 1 m along the initial facing.
ProbeResult ProbeWalkForward(const std::vector<SmplPose>& poses, double fps) {
  if (poses.empty()) return NoMotion();
  const double yaw = Yaw(poses.front());
  const Eigen::Vector3d travel = poses.back().root_position - poses.front().root_position;
  const double advance = travel.x() * std::sin(yaw) + travel.z() * std::cos(yaw);
  // Faster than a sprint (10 m/s) over the whole motion is broken motion, not a walk.
  const double seconds = poses.size() / fps;
  return {advance >= 1.0 && advance <= 10.0 * seconds, advance,
          Format("advanced %.2f m along the initial facing", advance)};
}

// Turn left 90 degrees: heading change within [60, 120] degrees, to the left.
ProbeResult ProbeTurnLeft90(const std::vector<SmplPose>& poses, double /*fps*/) {
  if (poses.empty()) return NoMotion();
  const std::vector<double> yaw = UnwrappedYaw(poses);
  const double change = (yaw.back() - yaw.front()) * kDegrees;
  return {change >= 60.0 && change <= 120.0, change,
          Format("heading changed %+.0f deg (+ = left)", change)};
}

// Jump: the pelvis rises >= 10 cm above its starting (standing) height.
ProbeResult ProbeJump(const std::vector<SmplPose>& poses, double /*fps*/) {
  if (poses.empty()) return NoMotion();
  const PelvisHeights pelvis = MeasurePelvisHeights(poses);
  const double rise = pelvis.highest - pelvis.standing;
  // Above 1 m the motion is broken, not a jump (human jumps raise the pelvis < 0.8 m).
  return {rise >= 0.10 && rise <= kImplausibleMetres, rise,
          Format("pelvis rose %.3f m above standing", rise)};
}

// Wave the right hand: the right wrist above the right shoulder for >= 30 % of the frames, and
// while raised it swings sideways (relative to the shoulder, across the body's facing) with at
// least two reversals of >= 4 cm.
ProbeResult ProbeWaveRightHand(const std::vector<SmplPose>& poses, double /*fps*/) {
  if (poses.empty()) return NoMotion();
  int raised = 0, reversals = 0, direction = 0;
  double extreme = 0.0;
  bool have_extreme = false;
  for (const SmplPose& pose : poses) {
    const Eigen::Vector3d wrist = pose.positions[msgs::kRightWrist];
    const Eigen::Vector3d shoulder = pose.positions[msgs::kRightShoulder];
    if (wrist.y() <= shoulder.y()) continue;
    ++raised;
    const double yaw = Yaw(pose);
    const Eigen::Vector3d offset = wrist - shoulder;
    const double lateral = offset.x() * std::cos(yaw) - offset.z() * std::sin(yaw);
    if (!have_extreme) {
      extreme = lateral, have_extreme = true;
      continue;
    }
    // Hysteresis: a reversal counts once the hand has come back 4 cm from its last extreme.
    constexpr double kSwing = 0.04;
    if (direction == 0) {
      if (std::abs(lateral - extreme) >= kSwing) direction = lateral > extreme ? 1 : -1;
      if (direction != 0) extreme = lateral;
    } else if (direction * (lateral - extreme) > 0.0) {
      extreme = lateral;  // still moving the same way
    } else if (std::abs(lateral - extreme) >= kSwing) {
      ++reversals;
      direction = -direction;
      extreme = lateral;
    }
  }
  const double fraction = static_cast<double>(raised) / static_cast<double>(poses.size());
  char detail[160];
  std::snprintf(detail, sizeof(detail),
                "right wrist above the shoulder in %.0f%% of frames, %d sideways reversals",
                100.0 * fraction, reversals);
  return {fraction >= 0.30 && reversals >= 2, fraction, detail};
}

// Squat: the pelvis drops >= 25 cm below its starting height.
ProbeResult ProbeSquat(const std::vector<SmplPose>& poses, double /*fps*/) {
  if (poses.empty()) return NoMotion();
  const PelvisHeights pelvis = MeasurePelvisHeights(poses);
  const double drop = pelvis.standing - pelvis.lowest;
  // A pelvis cannot drop more than its own height: larger values are broken motion.
  return {drop >= 0.25 && drop <= std::min(kImplausibleMetres, pelvis.standing), drop,
          Format("pelvis dropped %.3f m below standing", drop)};
}

// Spin: the heading turns >= 300 degrees (either way) at some point of the motion.
ProbeResult ProbeSpin(const std::vector<SmplPose>& poses, double /*fps*/) {
  if (poses.empty()) return NoMotion();
  const std::vector<double> yaw = UnwrappedYaw(poses);
  double largest = 0.0;
  for (double y : yaw) largest = std::max(largest, std::abs(y - yaw.front()) * kDegrees);
  return {largest >= 300.0, largest, Format("heading turned up to %.0f deg", largest)};
}

bool AcceptWalkForward(MotionParams* params) {
  const auto* walk = std::get_if<LocomotionParams>(params);
  return walk && walk->gait == Gait::kWalk && walk->direction == TravelDirection::kForward &&
         walk->path == PathShape::kStraight;
}

bool AcceptTurnLeft90(MotionParams* params) {
  auto* turn = std::get_if<TurnParams>(params);
  if (!turn) return false;
  turn->angle = kPi / 2.0;
  turn->spin = false;
  return true;
}

bool AcceptJump(MotionParams* params) {
  auto* jump = std::get_if<JumpParams>(params);
  if (!jump || jump->distance >= 0.1) return false;  // captioned as a jump in place
  jump->turn = 0.0;
  return true;
}

bool AcceptWaveRightHand(MotionParams* params) {
  auto* wave = std::get_if<WaveParams>(params);
  if (!wave) return false;
  wave->hand = Side::kRight;
  return true;
}

bool AcceptSquat(MotionParams* params) { return std::holds_alternative<SquatParams>(*params); }

bool AcceptSpin(MotionParams* params) {
  auto* turn = std::get_if<TurnParams>(params);
  if (!turn) return false;
  turn->spin = true;
  turn->angle = turn->angle < 0.0 ? -2.0 * kPi : 2.0 * kPi;
  return true;
}

}  // namespace

double StartingPelvisHeight(const std::vector<SmplPose>& poses) {
  std::vector<double> heights;
  for (size_t i = 0; i < std::min<size_t>(5, poses.size()); ++i) {
    heights.push_back(poses[i].positions[0].y());
  }
  std::nth_element(heights.begin(), heights.begin() + heights.size() / 2, heights.end());
  return heights[heights.size() / 2];
}

std::vector<double> UnwrappedYaw(const std::vector<SmplPose>& poses) {
  std::vector<double> yaw;
  yaw.reserve(poses.size());
  for (const SmplPose& pose : poses) {
    double y = Yaw(pose);
    if (!yaw.empty()) {
      // Frames are 1/30 s apart: no body turns half a revolution between two of them.
      while (y - yaw.back() > kPi) y -= 2.0 * kPi;
      while (y - yaw.back() < -kPi) y += 2.0 * kPi;
    }
    yaw.push_back(y);
  }
  return yaw;
}

std::vector<ProbedFamily> ProbedFamilies() {
  return {
      {"walk_forward", "root advances >= 1 m along the initial facing (< 10 m/s)", "walk_forward",
       AcceptWalkForward, ProbeWalkForward},
      {"turn_left_90", "heading change within [60, 120] deg to the left", "turn_in_place",
       AcceptTurnLeft90, ProbeTurnLeft90},
      {"jump", "pelvis rises >= 10 cm (and <= 1 m) above standing", "jump_in_place", AcceptJump,
       ProbeJump},
      {"wave_right_hand",
       "right wrist above the right shoulder >= 30 % of frames, >= 2 sideways reversals", "wave",
       AcceptWaveRightHand, ProbeWaveRightHand},
      {"squat", "pelvis drops >= 25 cm (and no more than its height, <= 1 m)", "squat", AcceptSquat,
       ProbeSquat},
      {"spin", "|heading change| >= 300 deg", "spin", AcceptSpin, ProbeSpin},
  };
}

}  // namespace kinema::model
