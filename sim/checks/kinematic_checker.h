// Kinematic replay: each frame's state is set exactly (no dynamics) and MuJoCo's kinematics and
// collision detection measure what a physical robot could not do:
//  * ground penetration per body (robot geom vs static ground geom, from contact distances);
//  * bodies below the floor (body origin height below checks.min_body_height_m, world z = 0
//    being the floor) and bodies moving implausibly fast (origin speed by finite differences);
//  * self-collision: penetrating contacts between robot bodies that are not adjacent in the
//    kinematic tree (SimRobot::CountsAsSelfCollision);
//  * joint-limit margins (negative = outside the range);
//  * joint speeds and accelerations by finite differences of consecutive frames, against the
//    joints' speed limits and checks.max_joint_accel_radps2;
//  * foot sliding: horizontal speed of a foot body's origin between two consecutive frames in
//    which it is in contact (a collision geom within kinematic.foot_contact_distance_m of the
//    ground).
// Finite differences use the frames' own times, so a missing frame widens the interval
// instead of inflating the speed.
//
// One checker per stream and thread: it owns its mjData and preallocated workspace; Process
// allocates nothing.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "retarget/mujoco_model.h"
#include "sim/frame_input.h"
#include "sim/series.h"
#include "sim/sim_robot.h"

namespace kinema::sim {

// What one frame shows. Body ids are scene body ids, joints index SimRobot::joints().
struct KinematicFrameMetrics {
  double max_penetration_m = 0.0;  // deepest robot-ground penetration, 0 when none
  int penetration_body = -1;
  double min_body_height_m = 0.0;  // lowest robot body origin, world z
  int lowest_body = -1;
  double max_body_speed_mps = 0.0;  // fastest body origin since the previous frame (0 at first)
  int fastest_body = -1;
  double min_limit_margin_rad = 0.0;   // smallest distance to a joint limit (< 0: outside);
  int tightest_joint = -1;             // +inf when no joint is limited
  double max_joint_speed_radps = 0.0;  // fastest joint (finite difference)
  int fastest_joint = -1;
  double max_joint_speed_ratio = 0.0;  // largest speed / that joint's speed limit
  int speed_ratio_joint = -1;
  double max_joint_accel_radps2 = 0.0;  // largest |acceleration| (needs two previous frames)
  int accel_joint = -1;
  double max_self_penetration_m = 0.0;  // deepest self-collision contact, 0 when none
  int self_body_a = -1, self_body_b = -1;
  int feet_in_contact = 0;
  double foot_slide_speed_mps = 0.0;   // fastest sliding foot (in contact now and before)
  double foot_slide_distance_m = 0.0;  // summed horizontal motion of those feet
};

// The whole stream so far. Names are empty and times NaN until something was seen.
struct KinematicSummary {
  uint64_t frames = 0;
  double duration_s = 0.0;  // last frame time - first frame time
  double max_penetration_m = 0.0;
  std::string penetration_body;
  double penetration_time_s = 0.0;
  std::vector<std::pair<std::string, double>> body_penetration_m;  // per body with contact
  double min_body_height_m = 0.0;
  std::string lowest_body;
  uint64_t frames_below_floor = 0;  // frames with a body below checks.min_body_height_m
  double max_body_speed_mps = 0.0;
  std::string fastest_body;
  uint64_t frames_body_too_fast = 0;  // frames with a body faster than checks.max_body_speed_mps
  double min_limit_margin_rad = 0.0;
  std::string tightest_joint;
  double tightest_time_s = 0.0;
  uint64_t frames_outside_limits = 0;  // beyond checks.joint_limit_tolerance_rad
  double max_joint_speed_radps = 0.0;
  std::string fastest_joint;
  double max_joint_speed_ratio = 0.0;
  std::string speed_ratio_joint;
  uint64_t frames_joint_too_fast = 0;  // a joint above its speed limit
  double max_joint_accel_radps2 = 0.0;
  std::string accel_joint;
  double max_self_penetration_m = 0.0;
  std::string self_collision_pair;  // "body_a / body_b"
  double self_collision_time_s = 0.0;
  uint64_t frames_self_collision = 0;  // deeper than checks.max_self_penetration_m
  double foot_contact_time_s = 0.0;    // summed over feet: time in contact at both ends
  double foot_slide_distance_m = 0.0;
  double foot_slide_mean_mps = 0.0;  // distance / contact time (0 without contact)
  double foot_slide_max_mps = 0.0;
  double max_residual_m = 0.0;  // largest IK residual the frames carried
};

class KinematicChecker {
 public:
  // `store_stride`/`store_capacity` configure the reference states kept for pictures.
  KinematicChecker(const SimRobot& robot, uint64_t store_stride, size_t store_capacity);
  KinematicChecker(const KinematicChecker&) = delete;
  KinematicChecker& operator=(const KinematicChecker&) = delete;

  // Checks one frame (frames in increasing time). Allocates nothing.
  void Process(const FrameSample& sample, KinematicFrameMetrics* out);

  // The stream so far, with names resolved (allocates: call it for reports, not per frame).
  KinematicSummary summary() const;
  // Channels: max_penetration_m, min_limit_margin_rad, max_joint_speed_ratio,
  // foot_slide_speed_mps, max_self_penetration_m, min_body_height_m.
  const MetricSeries& series() const { return series_; }
  const FrameStore& reference_frames() const { return store_; }
  const mjData& data() const { return *data_; }  // state of the last frame

 private:
  // The steps of Process after the kinematics and collisions, in order. `dt` is the time since
  // the previous frame, `differences` whether finite differences are taken (a previous frame,
  // dt > 0).
  void MeasureContacts(KinematicFrameMetrics* f);
  void MeasureBodies(double dt, bool differences, KinematicFrameMetrics* f) const;
  void MeasureJoints(const FrameSample& sample, double dt, bool differences,
                     KinematicFrameMetrics* f);
  void MeasureFeet(double dt, bool differences, KinematicFrameMetrics* f);
  void RememberFrame(const FrameSample& sample, double dt, bool differences);
  void Summarize(const FrameSample& sample, const KinematicFrameMetrics& f);

  const SimRobot& robot_;
  const mjModel& model_;  // robot_.contact_model()
  retarget::UniqueMjData data_;
  KinematicSummary summary_;  // numbers only; summary() adds the names from ids_
  struct {
    int penetration_body = -1, lowest_body = -1, fastest_body = -1;
    int tightest_joint = -1, fastest_joint = -1, speed_ratio_joint = -1, accel_joint = -1;
    int self_a = -1, self_b = -1;
  } ids_;
  MetricSeries series_;
  FrameStore store_;
  bool has_previous_ = false;
  bool has_previous_speed_ = false;
  double previous_time_ = 0.0;
  double previous_dt_ = 0.0;
  double first_time_ = 0.0;
  std::vector<double> previous_xpos_;   // [nbody * 3]
  std::vector<double> previous_q_;      // [joints]
  std::vector<double> previous_qd_;     // [joints]
  std::vector<double> foot_distance_;   // [feet] nearest ground distance this frame
  std::vector<char> previous_contact_;  // [feet]
  // Sliding is measured at the foot's contact point, not its body origin: a foot rolling over
  // its toe moves its origin (the ankle) while the toe stays put. Per foot, [3] each: the
  // nearest ground contact point this frame (world), and last frame's in the foot's own frame
  // and in the world.
  std::vector<std::array<double, 3>> contact_point_;
  std::vector<std::array<double, 3>> previous_point_local_;
  std::vector<std::array<double, 3>> previous_point_world_;
  std::vector<double> body_penetration_;  // [nbody] max over the stream
};

}  // namespace kinema::sim
