// SMPL → robot retargeting: an immutable RetargetModel (a robot and its mapping config,
// retarget/ik/retarget_model.h), a preallocated RetargetData workspace per stream, and
// Retarget(), which turns one SmplFrame into one RobotFrame.
//
// Per frame (see retarget/mapping.h for every setting):
//  1. Axes: SMPL is Y up facing +Z; the robot is Z up facing +X: v_robot = C v_smpl with
//     C = [[0,0,1],[1,0,0],[0,1,0]]. On a stream's first frame the heading of the human pelvis
//     is measured and removed (align_heading) and the pelvis moved above the origin (recenter),
//     so a first frame facing any direction starts the robot facing +X.
//  2. Scale: every bone of the human is scaled by its limb's scale and the skeleton re-chained
//     from the pelvis, whose path is scaled by the leg scale (so the scaled feet stay where the
//     human's stood); a vertical offset maps the human's standing ankle height to the robot's.
//  3. Targets: each mapped body gets a position target (the scaled joint) for a point of the body
//     and an orientation target (the human joint's rotation away from SMPL's rest pose, applied
//     to the body's orientation in the robot's rest pose).
//  4. Feet: a foot part (heel = SMPL ankle, toe = SMPL foot) the human has planted (low and slow,
//     with hysteresis) pins the robot's sole corners of that part to the ground where the foot
//     landed: no sliding, no penetration, no floating — except that once the human foot has
//     turned more than contact.pivot_after from it, the planted foot pivots about its planted
//     part to follow (a turn on the spot). A sole corner below the ground is pushed up to it; a
//     foot with nothing planted keeps its corners above contact.swing_clearance (ramped in after
//     lift-off), since a scaled human swing skims the floor. The feet are kept
//     contact.foot_separation apart across their heading and their soles contact.sole_clearance
//     apart: a landing or pivoting planted foot is moved away from the other (a landing one
//     alone when the other only pivots: that one bears the weight), a foot in swing is held off
//     it by a row, so that the legs neither cross nor clash in a pivot or a spin.
//  5. Solve: Gauss–Newton over the floating base and every joint with MuJoCo's kinematics and
//     Jacobians (mj_kinematics, mj_comPos, mj_jac), warm-started from the previous frame, with
//     temporal terms (velocity and acceleration against the previous frames), a small posture
//     term and Levenberg–Marquardt damping. Each step is a box-constrained QP (BoxQp): joint
//     limits, a per-dof trust region and the joints' speed and acceleration limits from the
//     previous frames are bounds of the step, so every iterate is within the limits; nothing is
//     clamped afterwards. Collision geoms of bodies that must not touch
//     (retarget/self_collision_pairs.h) are rows of the same kind as the ground's: a pair
//     closer than self_collision.activation is kept self_collision.clearance apart
//     (retarget/ik/self_collision.h).
//
// Contract: Retarget never throws on frame content and never emits NaN, Inf or a joint outside
// its limits, whatever the input (bad input is rejected with a reason and leaves the workspace
// as it was). After Allocate (RetargetData's constructor) it allocates nothing, given a
// RobotFrame whose vectors already have the robot's joint count (Retarget sizes them on first
// use) and a stream id and hash within the strings' capacity.
//
// Threading: a RetargetModel is immutable and may be shared by any number of threads; a
// RetargetData belongs to one stream and one thread at a time.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <stdexcept>
#include <string>
#include <vector>

#include "msgs/robot_description.h"
#include "msgs/smpl_frame.h"
#include "retarget/ik/box_qp.h"
#include "retarget/ik/retarget_model.h"
#include "retarget/mapping.h"
#include "retarget/mujoco_model.h"
#include "retarget/robot_model.h"

namespace kinema::retarget {

// State of one foot during a stream.
struct FootState {
  bool heel_planted = false;  // the human's heel (SMPL ankle) is planted
  bool toe_planted = false;   // the human's toe (SMPL foot joint) is planted
  bool anchored = false;      // the robot foot has a ground pose (some part planted)
  bool anchor_moved = false;  // this frame's contacts gave it a new ground pose (landed, pivoted)
  Eigen::Vector3d anchor = Eigen::Vector3d::Zero();  // ground pose: x, y (m), yaw (rad)
  // World sole corners after the solve, m. Zero-initialised: Eigen leaves a vector's
  // coefficients uninitialised otherwise.
  std::array<Eigen::Vector3d, 4> corners = {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(),
                                            Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  double heel_height = 0.0, toe_height = 0.0;  // human, above the floor, m
  double heel_speed = 0.0, toe_speed = 0.0;    // human, m/s
  double swing_floor = 0.0;  // m above the ground: the lowest its sole corners may go now
                             // (ContactConfig::swing_clearance, ramped; 0 while planted)
  // A foot with no part planted: the sole corners that were within contact.contact_distance of
  // the ground after the last frame, held where they were (world x, y, m) until they rise out of
  // it, so that a take-off or landing does not slide while the foot still touches.
  std::array<bool, 4> held{};
  std::array<Eigen::Vector2d, 4> held_at = {Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero(),
                                            Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero()};
};

// A one-sided row of the solve, margin >= 0: the margin (m) at the current iterate and its
// Jacobian ([nv]). Below 0 it is a row of the residual; at or above it, `free`, it is watched:
// Solve adds it if a step would take it below, like a free sole corner.
struct WatchedRow {
  double margin = 0.0;
  Eigen::RowVectorXd jacobian;
  bool free = false;
};

// Outcome of one Retarget call.
enum class RetargetStatus {
  kOk,            // `out` holds the frame
  kInvalidInput,  // the frame was rejected (reason says why); `out` and the workspace unchanged
  kRecovered,     // the solver failed numerically and the previous pose was kept (not expected)
};

struct RetargetResult {
  RetargetStatus status = RetargetStatus::kOk;
  const char* reason = "";  // static text for kInvalidInput / kRecovered
  int iterations = 0;       // Gauss–Newton iterations taken
  double residual = 0.0;    // RMS position error of the position targets, m
};

// The workspace of one stream. Construction allocates everything (Allocate); Reset() makes the
// next frame a stream's first. Members are public for diagnostics and metrics and are written
// only by Retarget.
class RetargetData {
 public:
  explicit RetargetData(const RetargetModel& model);
  RetargetData(RetargetData&&) = default;
  RetargetData& operator=(RetargetData&&) = default;

  // Forgets the stream: the next frame starts from the initial pose, measures scales and the
  // heading again.
  void Reset();

  const mjModel* owner = nullptr;  // the model this workspace was allocated for
  int nq = 0, nv = 0;
  UniqueMjData mj;  // MuJoCo state; mj->qpos is the solution of the last frame

  // Stream state.
  int64_t frames = 0;       // frames retargeted since Reset
  uint64_t last_frame = 0;  // frame index of the last one
  Eigen::Matrix3d heading;  // robot axes: the rotation removing the first frame's heading
  Eigen::Vector3d origin;   // robot axes, m: subtracted from every position (recenter)
  double scale_legs = 1.0, scale_arms = 1.0, scale_spine = 1.0;  // dimensionless
  double height_offset = 0.0;                                    // m
  // [22] rest-frame corrections of the bones (bone_correction), robot axes, m.
  std::array<Eigen::Vector3d, msgs::kSmplJointCount> bone_corrections;
  std::array<Eigen::Vector3d, msgs::kSmplJointCount> chain_corrections;  // this frame's, world
  Eigen::VectorXd q_prev, q_prev2;  // [nq] the last two solutions
  Eigen::VectorXd v_prev;           // [nv] q_prev ⊖ q_prev2, per frame
  Eigen::Vector3d pelvis_target_prev = Eigen::Vector3d::Zero();  // world, m (warm start)
  // Set by the caller before a frame (the balance filter, retarget/ik/stream_retargeter.h): moves
  // the targets of the pelvis and the upper body (every target but the knees', ankles' and
  // feet') horizontally, world x y, m. Zero: the targets are the human's.
  Eigen::Vector2d body_shift = Eigen::Vector2d::Zero();

  // The human of the last frame, robot axes, m: positions (heading removed, recentred, not
  // scaled), global rotations and the scaled positions the targets come from.
  std::array<Eigen::Vector3d, msgs::kSmplJointCount> human_positions;
  std::array<Eigen::Vector3d, msgs::kSmplJointCount> human_positions_prev;
  std::array<Eigen::Matrix3d, msgs::kSmplJointCount> human_rotations;
  std::array<Eigen::Vector3d, msgs::kSmplJointCount> scaled_positions;

  // Per target ([targets]): the target and what the solution reached.
  std::vector<Eigen::Vector3d> target_positions;   // world, m
  std::vector<Eigen::Matrix3d> target_rotations;   // world
  std::vector<Eigen::Vector3d> reached_positions;  // world, m
  std::vector<double> orientation_errors;          // rad

  std::array<FootState, 2> feet;
  RetargetResult last;

  // Solver workspace.
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> jacobian;  // [rows, nv]
  Eigen::VectorXd residual;                                                         // [rows]
  Eigen::MatrixXd hessian;                                                          // [nv, nv]
  Eigen::VectorXd gradient, lower, upper, step, velocity, scratch;                  // [nv]
  Eigen::VectorXd qpos_scratch;                                                     // [nq]
  // The eight sole corners ([left 0..3, right 0..3]) at the current iterate: height above
  // their floor (m: the ground, raised by FootState::swing_floor in a swing), the Jacobian of
  // the height ([8, nv]), and whether a ground row holds it.
  Eigen::Matrix<double, 8, 1> corner_height;
  Eigen::Matrix<double, 8, Eigen::Dynamic, Eigen::RowMajor> corner_jacobian;
  std::array<bool, 8> corner_free{};  // not pinned and without a ground row yet
  // While a foot swings: the feet's separation across their heading beyond
  // contact.foot_separation, and the gap between their soles beyond contact.sole_clearance.
  WatchedRow separation, sole_gap;
  // Self-collision: the closest geom pairs at the current iterate (self_collision.max_rows of
  // them; near_count in use), their rows, and the narrow phase's contact buffer.
  std::vector<NearContact> near_contacts;
  std::vector<WatchedRow> self_rows;
  int near_count = 0;
  // near_contacts were found at the end of the last frame's solve (its final check), so the next
  // frame, which starts from that pose, begins with them instead of a detection of its own.
  bool near_from_last_frame = false;
  std::vector<mjContact> contact_scratch;
  Eigen::Matrix<double, 3, Eigen::Dynamic, Eigen::RowMajor> point_jacobian;  // [3, nv]
  BoxQp qp;
};

// Retargets one frame of `data`'s stream into `out` (every field of it is written: the stream
// id, frame index, source seq and times are copied from `frame`; seq and t_mono are left to the
// publisher). Rejects a frame with NaN/Inf, a quaternion whose norm is not within 1e-2 of 1, or a
// position beyond 1e4 m (kInvalidInput). Throws std::invalid_argument only if `data` was
// allocated for another model (a programming error).
RetargetResult Retarget(const RetargetModel& model, RetargetData& data,
                        const msgs::SmplFrame& frame, msgs::RobotFrame* out);

// The solver alone (what Retarget runs after building targets), for tests and tools: from the
// pose in data.mj->qpos, `iterations` Gauss–Newton steps towards data.target_positions and
// data.target_rotations, with the feet as data.feet says (planted corners held, every corner
// kept above the ground) and no temporal terms. Updates data.reached_positions,
// data.orientation_errors and the sole corners; returns the iterations taken.
int SolveIk(const RetargetModel& model, RetargetData& data, int iterations);

// Largest accepted |coordinate| of an input position, m.
inline constexpr double kMaxInputPosition = 1e4;

}  // namespace kinema::retarget
