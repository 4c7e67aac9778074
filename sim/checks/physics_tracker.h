// Physics tracking: the robot simulated under gravity with a free floating base, its joints
// driven towards the reference frames, to see whether the motion can be executed at all.
//
// Drive, per joint (SimRobot::joints): a position actuator gets the reference angle as ctrl;
// a motor, or a joint without a usable actuator, gets a PD torque from the per-robot gains,
// clamped to its torque limit. Between two frames the reference moves at constant velocity
// (mj_integratePos), so every physics step has its own target.
//
// Modes:
//  * kFree: nothing holds the robot up. Measured: tracking error, torque use against limits,
//    and falls: the root below physics.fall_min_root_height_m while the reference root is
//    not, or the root's up axis more than physics.fall_max_tilt_rad from the reference's.
//    After a fall the robot is put back on the reference (physics.reset_after_fall).
//  * kAssisted: a spring-damper wrench on the floating base pulls it towards the reference
//    root (gains from physics.assist_frequency_hz / assist_damping_ratio, scaled by the robot's
//    mass and its whole-body inertia about the root). The wrench needed is how far the motion
//    is from self-supporting: ~0 for a balanced motion, ~the robot's weight for a floating one.
//
// One tracker per stream and thread; it owns its mjData. Process allocates nothing.
#pragma once

#include <string>
#include <vector>

#include "retarget/mujoco_model.h"
#include "sim/frame_input.h"
#include "sim/series.h"
#include "sim/sim_robot.h"

namespace kinema::sim {

enum class TrackingMode { kFree, kAssisted };
const char* TrackingModeName(TrackingMode mode);  // "free", "assisted"

// One frame, measured after simulating up to the frame's time.
struct TrackingFrameMetrics {
  double joint_rms_error_rad = 0.0;  // RMS over joints of simulated - reference angle
  double max_joint_error_rad = 0.0;
  int worst_joint = -1;                // index into SimRobot::joints()
  double root_position_error_m = 0.0;  // |simulated root - reference root|
  double root_height_m = 0.0;          // simulated root body origin, world z
  double reference_root_height_m = 0.0;
  double tilt_error_rad = 0.0;    // angle between the simulated and the reference up axes
  double torque_ratio_max = 0.0;  // largest |joint torque| / limit over the frame's steps
  int torque_joint = -1;
  double torque_ratio_rms = 0.0;  // RMS over limited joints, averaged over the steps
  bool saturated = false;         // torque_ratio_max >= physics.saturation_ratio
  bool fell = false;              // a fall was detected at this frame
  double assist_force_n = 0.0;    // assisted: mean |force| over the frame's steps, N
  double assist_torque_nm = 0.0;  // assisted: mean |torque|, N·m
  int steps = 0;                  // physics steps since the previous frame
};

struct TrackingSummary {
  TrackingMode mode = TrackingMode::kFree;
  uint64_t frames = 0;
  uint64_t steps = 0;
  double joint_rms_mean_rad = 0.0;  // mean over frames of the per-frame RMS error
  double joint_rms_max_rad = 0.0;
  double max_joint_error_rad = 0.0;
  std::string worst_joint;
  double root_position_error_mean_m = 0.0;
  double root_position_error_max_m = 0.0;
  double torque_ratio_max = 0.0;
  std::string torque_joint;
  double torque_ratio_mean = 0.0;  // mean over frames of torque_ratio_rms
  uint64_t saturated_frames = 0;
  double saturation_fraction = 0.0;  // saturated_frames / frames
  uint64_t falls = 0;
  double first_fall_time_s = 0.0;    // NaN without a fall
  std::vector<double> fall_times_s;  // the first kMaxFallTimes falls
  double assist_force_mean_n = 0.0;
  double assist_force_max_n = 0.0;
  double assist_force_mean_ratio = 0.0;  // assist_force_mean_n / robot weight
  double assist_force_max_ratio = 0.0;
  double assist_torque_mean_nm = 0.0;
  double assist_torque_max_nm = 0.0;
  uint64_t instabilities = 0;  // MuJoCo reported a bad state (NaN, divergence): reset
  int joints_without_torque_limit = 0;
};

class PhysicsTracker {
 public:
  static constexpr size_t kMaxFallTimes = 64;

  PhysicsTracker(const SimRobot& robot, TrackingMode mode, uint64_t store_stride,
                 size_t store_capacity);
  PhysicsTracker(const PhysicsTracker&) = delete;
  PhysicsTracker& operator=(const PhysicsTracker&) = delete;

  // Simulates up to the sample's time tracking it, then measures. The first sample sets the
  // initial state (zero velocity). Allocates nothing.
  void Process(const FrameSample& sample, TrackingFrameMetrics* out);

  TrackingSummary summary() const;  // allocates (names): for reports, not per frame
  // Channels: joint_rms_error_rad, torque_ratio_max, root_height_m, reference_root_height_m,
  // assist_force_ratio, root_position_error_m.
  const MetricSeries& series() const { return series_; }
  const FrameStore& simulated_frames() const { return store_; }
  const mjData& data() const { return *data_; }
  TrackingMode mode() const { return mode_; }

 private:
  void Reset(const double* qpos, const double* qvel);
  // One physics step towards the reference interpolated at step_end_time: the joints driven,
  // the assistance wrench (assisted mode), then the torque use measured. Adds the wrench's
  // norms and the step's RMS torque ratio to the sums.
  void Step(double step_end_time, TrackingFrameMetrics* f, double* force_sum, double* torque_sum,
            double* rms_sum);
  void DriveJoints();
  void ApplyAssistWrench(double* force_sum, double* torque_sum);
  void MeasureTorqueUse(TrackingFrameMetrics* f, double* rms_sum) const;
  // The steps of Process, in order.
  void Start(const FrameSample& sample);
  void SimulateTo(const FrameSample& sample, TrackingFrameMetrics* f);
  void MeasureErrors(const FrameSample& sample, TrackingFrameMetrics* f) const;
  void DetectFall(const FrameSample& sample, TrackingFrameMetrics* f);
  void Summarize(const FrameSample& sample, const TrackingFrameMetrics& f);
  int WarningCount() const;

  const SimRobot& robot_;
  const mjModel& model_;
  TrackingMode mode_;
  retarget::UniqueMjData data_;
  TrackingSummary summary_;
  int worst_joint_ = -1, torque_joint_ = -1;
  double rms_sum_ = 0.0, root_error_sum_ = 0.0, torque_rms_sum_ = 0.0, force_sum_ = 0.0,
         torque_sum_ = 0.0;
  MetricSeries series_;
  FrameStore store_;
  bool started_ = false;
  bool fallen_ = false;
  double time_ = 0.0;           // physics time, on the stream's clock
  double previous_time_ = 0.0;  // time of the previous reference frame
  double frame_dt_ = 0.0;
  std::vector<double> previous_;                  // [nq] previous reference frame
  std::vector<double> target_;                    // [nq] reference at the current step
  std::vector<double> ref_qvel_;                  // [nv] reference velocity between the two frames
  double assist_kp_[6] = {}, assist_kd_[6] = {};  // per root dof
  int warnings_ = 0;
};

}  // namespace kinema::sim
