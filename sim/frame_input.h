// Turning incoming robot frames into MuJoCo states, and counting what cannot be used.
//
// Bad input is an expected outcome, not an error: a frame for another robot (model hash), with
// the wrong joint count, with NaN/Inf or a non-unit root quaternion, or out of order is
// rejected with a reason and counted, and the counts go into the report (where any rejection
// fails the `input_valid` check). Nothing here throws on bad frames.
#pragma once

#include <cstdint>
#include <optional>

#include "msgs/robot_description.h"
#include "sim/sim_robot.h"

namespace kinema::sim {

enum class Rejection {
  kHashMismatch,   // model_hash is not the robot's (or empty)
  kJointCount,     // joint_positions has the wrong length
  kNonFinite,      // NaN or Inf in a position, joint or quaternion
  kBadQuaternion,  // root quaternion norm differs from 1 by more than 1e-3
  kOutOfOrder,     // frame index (or time) not after the previous accepted frame
};
// "hash_mismatch", "joint_count", "non_finite", "bad_quaternion", "out_of_order".
const char* RejectionName(Rejection reason);

struct InputCounters {
  uint64_t accepted = 0;
  uint64_t hash_mismatch = 0;
  uint64_t joint_count = 0;
  uint64_t non_finite = 0;
  uint64_t bad_quaternion = 0;
  uint64_t out_of_order = 0;
  uint64_t decode_errors = 0;  // messages or file rows that could not be decoded at all
  uint64_t missing = 0;        // frame indices skipped between accepted frames (lost or dropped)
  uint64_t late = 0;           // streaming: arrived after their playout time (still validated)
  uint64_t overflow = 0;       // streaming: dropped by a full playout buffer (also in `missing`)
  uint64_t first_frame = 0;    // the first frame index seen: a stream joined late starts above 0

  void Count(Rejection reason);
  uint64_t rejected() const;  // hash_mismatch + joint_count + non_finite + bad_quaternion +
                              // out_of_order + decode_errors
  // (missing + late) / (accepted + missing); 0 with no frames.
  double loss_fraction() const;
};

// One frame as the validation stages see it.
struct FrameSample {
  uint64_t index = 0;            // frame index in the stream
  double time_s = 0.0;           // since the stream's first accepted frame, s
  const double* qpos = nullptr;  // [nq] scene qpos (MuJoCo order, root quaternion normalised)
  double residual = 0.0;         // IK residual the frame carried, m (0 if unknown)
};

// Writes a frame into a scene qpos. Stateless; the robot must outlive it.
class FrameConverter {
 public:
  explicit FrameConverter(const SimRobot& robot) : robot_(robot) {}
  // Fills qpos ([nq]) from qpos0 plus the frame's root and joints, or returns why the frame
  // cannot be used (qpos is then unspecified). Allocates nothing.
  std::optional<Rejection> ToQpos(const msgs::RobotFrame& frame, double* qpos) const;
  // The same for values already in frame order: root (x y z), (w x y z), joints [n].
  std::optional<Rejection> ToQpos(const double* root_position, const double* root_quaternion,
                                  const double* joints, size_t joint_count, double* qpos) const;

 private:
  const SimRobot& robot_;
};

}  // namespace kinema::sim
