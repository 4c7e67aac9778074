// Quality metrics of a retargeted motion, accumulated frame by frame from the workspace
// (RetargetData) and the published frames. What `kinema_retarget metrics` prints and what the
// tests bound. Units are in the names: mm, deg, per frame.
//
//   position_error_*      |target − reached| of the bodies with a position weight (the targets
//                         are the scaled, proportion-corrected human joints), mm
//   scaled_error_*        the same against the scaled human joints without bone correction, mm
//   orientation_error_*   geodesic angle target vs reached, bodies with an orientation weight
//   joint_limit_violations  published joint values (float32) outside the described limits
//   foot_slide_*          horizontal motion per frame of sole corners the human has planted
//                         (heel = SMPL ankle, toe = SMPL foot joint), between two frames in
//                         which the same plant holds, mm per frame
//   contact_slide_*       the sim node's foot sliding, whatever the human does: a foot is in
//                         contact while its lowest sole corner is within contact.contact_distance
//                         of the ground, and between two frames in contact the last frame's
//                         contact corner moving horizontally slides; mean = distance slid over
//                         time in contact, max = the fastest frame, m/s
//   penetration_max_mm    deepest sole corner below the ground, any frame, either foot
//   float_*               height above the ground of planted corners, mm
//   jerk_ratio            RMS jerk of the reached body points over RMS jerk of their targets
//                         (third differences): > 1 means the retargeter adds jitter
//   joint_jerk_rms        RMS jerk of the joint positions, rad/s³
//   self_collision_*      penetrating contacts between robot bodies that must not touch
//                         (retarget/self_collision_pairs.h with the self_collision section's
//                         rule, as the sim node judges; MuJoCo collision detection on the
//                         published pose): frames with one, contacts in total, deepest, mm
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "msgs/robot_description.h"
#include "retarget/ik/retarget.h"

namespace kinema::retarget {

struct QualityMetrics {
  int64_t frames = 0;
  double position_error_mean_mm = 0, position_error_max_mm = 0;
  double scaled_error_mean_mm = 0, scaled_error_max_mm = 0;
  double orientation_error_mean_deg = 0, orientation_error_max_deg = 0;
  int64_t joint_limit_violations = 0;
  int64_t planted_corner_frames = 0;  // corner-frames in a held plant (the foot_slide sample)
  double foot_slide_mean_mm = 0, foot_slide_max_mm = 0;
  double contact_slide_mean_mps = 0, contact_slide_max_mps = 0;
  double penetration_max_mm = 0;
  double float_mean_mm = 0, float_max_mm = 0;
  double jerk_ratio = 0;
  double joint_jerk_rms = 0;  // rad/s³
  int64_t self_collision_frames = 0, self_collision_contacts = 0;
  double self_penetration_max_mm = 0;
  double iterations_mean = 0;
  double residual_mean_mm = 0;
  int64_t rejected_frames = 0;  // frames Retarget did not accept (not in the other metrics)
};

class MetricsRecorder {
 public:
  // `fps`: the frame rate of the motion (jerk and speeds). Allocates the collision workspace.
  MetricsRecorder(const RetargetModel& model, double fps);

  // After each Retarget: its result, the workspace and the frame it wrote.
  void Add(const RetargetResult& result, const RetargetData& data, const msgs::RobotFrame& frame);
  QualityMetrics Result() const;

 private:
  // The steps of Add, in order.
  void AddTargetErrors(const RetargetData& data);
  void AddJointLimitViolations(const msgs::RobotFrame& frame);
  void AddFootMetrics(const RetargetData& data);
  void AddSelfCollisions(const msgs::RobotFrame& frame);

  const RetargetModel& model_;
  double fps_;
  msgs::RobotDescription description_;
  UniqueMjData collision_;
  Eigen::VectorXd qpos_;
  QualityMetrics m_;
  double position_sum_ = 0, scaled_sum_ = 0, orientation_sum_ = 0, slide_sum_ = 0, float_sum_ = 0,
         iteration_sum_ = 0, residual_sum_ = 0;
  int64_t position_count_ = 0, orientation_count_ = 0, float_count_ = 0;
  double contact_slid_m_ = 0, contact_time_s_ = 0;
  std::array<int, 2> contact_corner_ = {-1, -1};  // per foot: last frame's contact corner, -1: none
  // History for slides and jerk.
  bool have_previous_ = false;
  std::array<FootState, 2> previous_feet_;
  std::vector<std::vector<Eigen::Vector3d>> reached_, targets_;  // [target][frame]
  std::vector<std::vector<double>> joints_;                      // [frame][joint]
};

// The metrics as an aligned two-column table ("name  value"), and as one JSON object in the
// table's order and rounding, indented by two spaces (nlohmann's dump(2)).
std::string MetricsTable(const QualityMetrics& metrics);
std::string MetricsJson(const QualityMetrics& metrics);

}  // namespace kinema::retarget
