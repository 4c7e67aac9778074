// One stream's validation: frames in, checked and converted (FrameConverter), put in order
// (frame index or time), and fed to the stages: the kinematic checker and, as configured, the
// dynamic feasibility check and the free and the assisted physics trackers. The same class serves
// both ways of running:
//  * immediate (streaming): every accepted frame goes through every stage at once;
//  * deferred (batch): frames are collected, and Run() then feeds each stage the whole motion
//    on its own thread (stages are independent), as fast as the machine allows.
// Either way the result, for the same frames, is identical (stages are deterministic and do not
// share state).
//
// Not thread-safe: one thread adds frames and reads results (Run uses helper threads inside).
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "msgs/robot_description.h"
#include "sim/checks/dynamics_checker.h"
#include "sim/checks/kinematic_checker.h"
#include "sim/checks/physics_tracker.h"
#include "sim/frame_input.h"
#include "sim/series.h"
#include "sim/sim_robot.h"

namespace kinema::sim {

// Everything a report needs about a stream.
struct ValidationResult {
  std::string stream;
  std::string robot;       // robot name (MJCF model name)
  std::string model_hash;  // the robot's hash
  double fps = 0.0;        // nominal frame rate used for frame times
  InputCounters input;
  // Streaming: why the stream ended when not by its own end-of-stream frame without a reason
  // (e.g. "producer lost: no frames for 3.0 s", "shutdown"); empty otherwise and for files.
  std::string end_reason;
  KinematicSummary kinematic;
  std::optional<DynamicsSummary> dynamics;  // when dynamics.enabled
  std::optional<TrackingSummary> free;      // when physics.free
  std::optional<TrackingSummary> assisted;  // when physics.assisted
  std::optional<MetricSeries> kinematic_series;
  std::optional<MetricSeries> dynamics_series;
  std::optional<MetricSeries> free_series;
  std::optional<MetricSeries> assisted_series;
  std::optional<FrameStore> reference_frames;  // reference states for pictures
  std::optional<FrameStore> simulated_frames;  // free-physics states at the same frames
};

class Validation {
 public:
  enum class Mode { kImmediate, kDeferred };
  Validation(const SimRobot& robot, std::string stream, Mode mode);
  ~Validation();
  Validation(const Validation&) = delete;
  Validation& operator=(const Validation&) = delete;

  // A frame from the wire or a recording: the frame index orders it and gives its time,
  // (index - first index) / robot.fps. Returns the rejection reason (counted) or nullopt.
  std::optional<Rejection> Add(const msgs::RobotFrame& frame);
  // A frame with its own time (a file with a time column): root (x y z), (w x y z), joints
  // [joint_count] in frame order. Times must increase.
  std::optional<Rejection> AddTimed(double time_s, const double* root_position,
                                    const double* root_quaternion, const double* joints,
                                    size_t joint_count, double residual);
  // For what the caller sees before a frame exists: undecodable messages or rows, frames
  // lost in the playout buffer, late frames.
  InputCounters& input() { return input_; }
  const InputCounters& input() const { return input_; }

  // Deferred mode: runs the stages over the collected frames on up to `threads` threads.
  // Immediate mode: does nothing.
  void Run(int threads);

  uint64_t frames() const { return input_.accepted; }  // accepted so far
  double last_time() const { return last_time_; }      // time of the last accepted frame, s
  const std::string& stream() const { return stream_; }
  // The result so far (after Run in deferred mode). Allocates: call it for reports.
  ValidationResult Result() const;

 private:
  std::optional<Rejection> Accept(uint64_t index, double time_s, double residual);
  void Feed(const FrameSample& sample);

  const SimRobot& robot_;
  std::string stream_;
  Mode mode_;
  FrameConverter converter_;
  InputCounters input_;
  bool has_frame_ = false;
  uint64_t first_index_ = 0, last_index_ = 0;  // of accepted frames
  bool has_seen_ = false;
  uint64_t last_seen_ = 0;  // highest frame index seen, accepted or rejected (for `missing`)
  double first_time_ = 0.0, last_time_ = 0.0;
  std::vector<double> qpos_;  // [nq] the frame being added
  // Deferred mode: the collected frames.
  std::vector<double> motion_qpos_;  // [frames * nq]
  std::vector<double> motion_time_;
  std::vector<uint64_t> motion_index_;
  std::vector<double> motion_residual_;
  std::unique_ptr<KinematicChecker> kinematic_;
  std::unique_ptr<DynamicsChecker> dynamics_;
  std::unique_ptr<PhysicsTracker> free_;
  std::unique_ptr<PhysicsTracker> assisted_;
};

}  // namespace kinema::sim
