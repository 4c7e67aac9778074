#include "model/evaluation/motion_measures.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "model/evaluation/probes.h"
#include "msgs/smpl_skeleton.h"

namespace kinema::model {
namespace {

constexpr double kDegrees = 180.0 / 3.14159265358979323846;
constexpr int kWrist[2] = {msgs::kLeftWrist, msgs::kRightWrist};
constexpr int kShoulder[2] = {msgs::kLeftShoulder, msgs::kRightShoulder};
constexpr int kAnkle[2] = {msgs::kLeftAnkle, msgs::kRightAnkle};

// The horizontal forward and left unit vectors of a heading (yaw about +Y, 0 faces +Z).
struct Facing {
  explicit Facing(double yaw)
      : forward(std::sin(yaw), 0.0, std::cos(yaw)), left(std::cos(yaw), 0.0, -std::sin(yaw)) {}
  Eigen::Vector3d forward, left;
};

// Counts excursions beyond `on` that come back within `off` (on > off; both in the signal's
// units, for a signal that starts within off).
class Excursions {
 public:
  Excursions(double on, double off) : on_(on), off_(off) {}
  void Add(double value) {
    if (!out_ && value >= on_) {
      out_ = true;
      ++count_;
    } else if (out_ && value <= off_) {
      out_ = false;
    }
  }
  int count() const { return count_; }

 private:
  double on_, off_;
  bool out_ = false;
  int count_ = 0;
};

// The longest run of frames for which a condition held, s.
class LongestRun {
 public:
  explicit LongestRun(double fps) : fps_(fps) {}
  void Add(bool holds) {
    run_ = holds ? run_ + 1 : 0;
    longest_ = std::max(longest_, run_);
  }
  double seconds() const { return longest_ / fps_; }

 private:
  double fps_;
  int run_ = 0, longest_ = 0;
};

// Sideways reversals of a raised wrist, with 4 cm hysteresis.
class Swings {
 public:
  void Add(double lateral) {
    constexpr double kSwing = 0.04;
    if (!started_) {
      extreme_ = lateral, started_ = true;
    } else if (direction_ == 0) {
      if (std::abs(lateral - extreme_) >= kSwing) direction_ = lateral > extreme_ ? 1 : -1;
      if (direction_ != 0) extreme_ = lateral;
    } else if (direction_ * (lateral - extreme_) > 0.0) {
      extreme_ = lateral;
    } else if (std::abs(lateral - extreme_) >= kSwing) {
      ++reversals_;
      direction_ = -direction_;
      extreme_ = lateral;
    }
  }
  int reversals() const { return reversals_; }

 private:
  bool started_ = false;
  int direction_ = 0;
  double extreme_ = 0.0;
  int reversals_ = 0;
};

// Peaks of a signal that reach `least` and stand out by `prominence` from the troughs around
// them: a peak counts once the signal has fallen `prominence` below it.
class Peaks {
 public:
  Peaks(double least, double prominence) : least_(least), prominence_(prominence) {}
  void Add(double value) {
    if (rising_) {
      top_ = std::max(top_, value);
      if (top_ - value >= prominence_) {
        if (top_ >= least_) ++count_;
        rising_ = false;
        bottom_ = value;
      }
    } else {
      bottom_ = std::min(bottom_, value);
      if (value - bottom_ >= prominence_) {
        rising_ = true;
        top_ = value;
      }
    }
  }
  int count() const { return count_; }

 private:
  double least_, prominence_;
  bool rising_ = true;
  double top_ = -1e9, bottom_ = 0.0;
  int count_ = 0;
};

// One side's arm and leg over the motion: raised and waving wrist, punches, reaches, kicks.
class SideMeasures {
 public:
  SideMeasures(int side, double fps, const SmplPose& first)
      : side_(side),
        ankle_start_(first.positions[kAnkle[side]].y()),
        raised_(fps),
        forward_(fps),
        up_(fps),
        out_(fps) {}

  void Add(const SmplPose& pose, const Facing& facing) {
    const Eigen::Vector3d arm = pose.positions[kWrist[side_]] - pose.positions[kShoulder[side_]];
    const double ahead = arm.dot(facing.forward);
    const double outward = arm.dot(facing.left) * (side_ == 0 ? 1.0 : -1.0);
    if (arm.y() >= 0.0) {
      ++waving_;
      swings_.Add(arm.dot(facing.left));
    }
    raised_.Add(arm.y() >= -0.05);
    punches_.Add(std::abs(arm.y()) < 0.25 ? ahead : 0.0);
    forward_.Add(ahead >= 0.30);
    up_.Add(arm.y() >= 0.30);
    out_.Add(outward >= 0.35);
    const Eigen::Vector3d ankle = pose.positions[kAnkle[side_]];
    const double ankle_ahead = (ankle - pose.positions[0]).dot(facing.forward);
    kicks_.Add(ankle_ahead >= 0.25 ? ankle.y() - ankle_start_ : 0.0);
    ++frames_;
  }

  void Finish(MotionMeasures* m) const {
    const int s = side_;
    m->raised_s[s] = raised_.seconds();
    m->waving[s] = frames_ ? static_cast<double>(waving_) / frames_ : 0.0;
    m->swings[s] = swings_.reversals();
    m->kicks[s] = kicks_.count();
    m->punches[s] = punches_.count();
    m->reach_forward_s[s] = forward_.seconds();
    m->reach_up_s[s] = up_.seconds();
    m->reach_out_s[s] = out_.seconds();
  }

 private:
  int side_;
  double ankle_start_;
  LongestRun raised_, forward_, up_, out_;
  Swings swings_;
  Peaks punches_{0.38, 0.12};
  Excursions kicks_{0.25, 0.10};
  int waving_ = 0, frames_ = 0;
};

}  // namespace

double Percentile(std::vector<double> values, double fraction) {
  if (values.empty()) return 0.0;
  const size_t k = std::min(values.size() - 1, static_cast<size_t>(fraction * values.size()));
  std::nth_element(values.begin(), values.begin() + k, values.end());
  return values[k];
}

MotionMeasures MeasureMotion(const std::vector<SmplPose>& poses, double fps) {
  MotionMeasures m;
  if (poses.empty()) return m;
  m.seconds = poses.size() / fps;
  const std::vector<double> yaw = UnwrappedYaw(poses);
  const Facing start(yaw.front());
  const Eigen::Vector3d travel = poses.back().root_position - poses.front().root_position;
  m.advance = travel.dot(start.forward);
  m.lateral = travel.dot(start.left);
  m.displacement = std::hypot(m.advance, m.lateral);
  m.heading_change = (yaw.back() - yaw.front()) * kDegrees;

  const double standing = StartingPelvisHeight(poses);
  Excursions jumps(0.05, 0.02), dips(0.15, 0.07), claps(-0.15, -0.25);
  SideMeasures sides[2] = {{0, fps, poses.front()}, {1, fps, poses.front()}};
  std::vector<double> speeds;
  for (size_t i = 0; i < poses.size(); ++i) {
    const SmplPose& pose = poses[i];
    const double pelvis = pose.positions[0].y();
    m.rise = std::max(m.rise, pelvis - standing);
    m.drop = std::max(m.drop, standing - pelvis);
    m.heading_extreme = std::max(m.heading_extreme, std::abs(yaw[i] - yaw.front()) * kDegrees);
    jumps.Add(pelvis - standing);
    dips.Add(standing - pelvis);
    // Closing wrists: the negated distance crosses -0.15 (15 cm) and goes back past -0.25.
    claps.Add(-(pose.positions[kWrist[0]] - pose.positions[kWrist[1]]).norm());
    if (i > 0) {
      Eigen::Vector3d step = pose.root_position - poses[i - 1].root_position;
      step.y() = 0.0;
      m.path_length += step.norm();
      const double speed = step.norm() * fps;
      if (speed >= 0.3) speeds.push_back(speed);
    }
    const Facing facing(yaw[i]);
    for (SideMeasures& side : sides) side.Add(pose, facing);
  }
  m.end_drop = standing - poses.back().positions[0].y();
  LongestRun bottom(fps);
  for (const SmplPose& pose : poses) bottom.Add(standing - pose.positions[0].y() >= m.drop - 0.06);
  m.bottom_hold_s = m.drop >= 0.15 ? bottom.seconds() : 0.0;
  m.moving_speed = Percentile(speeds, 0.8);
  m.jumps = jumps.count();
  m.dips = dips.count();
  m.claps = claps.count();
  for (const SideMeasures& side : sides) side.Finish(&m);
  return m;
}

}  // namespace kinema::model
