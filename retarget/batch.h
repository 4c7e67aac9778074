// Whole-motion retargeting (kinema_retarget batch / metrics) and the CSV export of its frames.
//
// The same Retarget() as the streaming node, run over every frame of one stream in order with
// one workspace; frames Retarget rejects are counted and left out of the output.
#pragma once

#include <string>
#include <vector>

#include "msgs/robot_description.h"
#include "msgs/smpl_frame.h"
#include "retarget/ik/retarget.h"
#include "retarget/metrics.h"

namespace kinema::retarget {

struct BatchResult {
  std::vector<msgs::RobotFrame> frames;  // one per accepted input frame, in order
  QualityMetrics metrics;                // filled when requested
  int64_t rejected = 0;                  // input frames Retarget rejected
  double solve_seconds = 0.0;            // wall time inside Retarget, s
};

// Retargets `frames` (one stream, in order) at `fps` (Hz; used for the metrics' jerk).
BatchResult RetargetMotion(const RetargetModel& model, const std::vector<msgs::SmplFrame>& frames,
                           double fps, bool with_metrics);

// Writes the frames as CSV: a comment line "# robot=<name> model_hash=<hash> fps=<fps>", then the
// header "time,root_x,root_y,root_z,root_qw,root_qx,root_qy,root_qz,<joint names...>" (the
// robot's joints in description order), then one row per frame: time = frame index / fps (s),
// the floating base (m, world, Z up; quaternion w x y z), joint positions (rad, m for slide
// joints). This is the layout `kinema_sim validate` reads. Throws std::runtime_error naming the
// path if it cannot be written.
void WriteRobotCsv(const std::string& path, const RobotModel& robot,
                   const std::vector<msgs::RobotFrame>& frames, double fps);
// The same for frames that come with their description instead of the robot model (a
// recording's robot/frame and robot/description, `kinema_convert csv`): robot = its robot,
// model_hash = its model_hash, the joint columns = its joint_names.
void WriteRobotCsv(const std::string& path, const msgs::RobotDescription& description,
                   const std::vector<msgs::RobotFrame>& frames, double fps);

}  // namespace kinema::retarget
