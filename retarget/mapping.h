// The mapping config of one robot: how SMPL motion becomes motion of that robot's bodies.
//
// One YAML file per robot (assets/robots/<robot>/retarget.yaml; the commented example is
// assets/robots/kinema_humanoid/retarget.yaml). Everything that differs between robots lives
// here, so a new MuJoCo humanoid needs a config file and no code: which robot body follows which
// SMPL joint (and which point of it), position and orientation weights, the robot pose that
// matches SMPL's rest pose (T-pose), the human → robot scale (global and per limb), the feet and
// their soles for contact handling, the initial pose, and the solver settings.
//
// Parsing checks the file on its own (types, unknown keys, SMPL joint names, value ranges);
// names of robot bodies and joints are checked against the model by RetargetModel::Create,
// which names every one the model lacks.
#pragma once

#include <Eigen/Core>
#include <array>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "msgs/runtime/config.h"

namespace kinema::retarget {

// One SMPL joint → robot body correspondence (a "target" of the IK).
struct BodyTarget {
  int smpl_joint = -1;  // msgs::SmplJoint index; the YAML key is the joint's name
  std::string body;     // robot body name
  // The point of the body that follows the (scaled) joint: body frame, m.
  Eigen::Vector3d position_offset = Eigen::Vector3d::Zero();
  // Extra rotation of the body's target, applied in the body frame after the rest-pose
  // correspondence (rest_pose below): XYZ Euler angles, rad (YAML: degrees).
  Eigen::Vector3d rotation_offset = Eigen::Vector3d::Zero();
  double position_weight = 1.0;     // 1/m: weight of the position error (0 = not tracked)
  double orientation_weight = 0.0;  // 1/rad: weight of the orientation error (0 = not tracked)
};

// Human → robot scale. Every length of the human body is multiplied by the scale of its limb;
// each limb's scale is, in order of precedence: its own value, `global`, or measured (robot
// length / human length, measured on the robot's rest pose and the stream's first frame).
// Legs: pelvis → hips → knees → ankles → feet, and the root's path (so planted feet stay
// planted). Arms: shoulders → elbows → wrists. Spine: pelvis → spine → neck → head, collars,
// shoulders.
struct ScaleConfig {
  std::optional<double> global;  // dimensionless; nullopt = measured per limb
  std::optional<double> legs;
  std::optional<double> arms;
  std::optional<double> spine;
};

// A foot: the robot body and the rectangle of its sole, for planting and ground contact.
struct FootConfig {
  std::string body;  // robot foot body
  // The sole rectangle, in axes parallel to the world's as the robot stands in its rest pose
  // (x forward, y left, z up), relative to the body origin, m. With `sole_auto` it is the
  // bounding box of the body's primitive collision geoms (box, sphere, capsule, cylinder,
  // ellipsoid) in those axes, and the four values are ignored.
  bool sole_auto = true;
  double heel_x = 0.0;      // m, rear edge
  double toe_x = 0.0;       // m, front edge
  double half_width = 0.0;  // m, half the sole's width (it is centred on y = sole_y)
  double sole_y = 0.0;      // m, lateral centre
  double bottom_z = 0.0;    // m, height of the sole (negative: below the body origin)
};

// Planted-foot detection on the human (SMPL ankle = heel, SMPL foot = toe) and the robot's
// response: planted parts of a robot sole are held still on the ground, and no sole corner goes
// below it. Heights are above `human_floor`; speeds are horizontal joint speeds (a landing
// foot's fall does not count), human metres.
struct ContactConfig {
  bool enabled = true;
  double human_floor = 0.0;       // m, ground height (Y) of the human motion
  double heel_height_on = 0.10;   // m: the ankle lower than this and
  double heel_height_off = 0.13;  // m: ... released above this
  double toe_height_on = 0.07;    // m: the same for the SMPL foot (toe) joint
  double toe_height_off = 0.09;   // m
  double speed_on = 0.40;         // m/s: planted below this speed
  double speed_off = 0.70;        // m/s: released above this speed
  double ground_height = 0.0;     // m, the robot's ground (world z)
  double plant_weight = 30.0;     // 1/m: weight of planted sole corners (x, y, z)
  double ground_weight = 30.0;    // 1/m: weight of a sole corner below the ground (z)
  // Swing clearance: a foot with no part planted keeps its sole corners at least this high
  // (m; 0: only above the ground), the bound rising from 0 over swing_ramp_s after lift-off. A
  // scaled-down human swing passes within a centimetre of the floor, which a robot's foot
  // would scuff; the bound drops back to the ground when a part plants again.
  double swing_clearance = 0.0;
  // Pivot: a planted foot whose human foot has turned more than this (rad) from the foot's
  // planted heading turns with it, about the planted part, keeping that lag (a person turning
  // on the spot pivots; holding the heading would wind the hip yaw up to its limit and snap the
  // leg round at lift-off). Below it the foot holds still (no creep from heading jitter).
  double pivot_after = 0.35;
  double swing_ramp_s = 0.1;  // s
  // m: the least distance between the two feet's body origins across their mean heading (0: not
  // enforced). While a foot swings it is held like the ground (ground_weight); two planted feet
  // are moved apart as they land or pivot. The scaled human's swing foot can pass closer to the
  // standing one than the robot's wider soles allow, and in a quick pivot the human's feet land
  // beside or across each other, or stay put on their balls while the body spins over them.
  double foot_separation = 0.0;
  // m: the least gap between the two soles' footprints on the ground (the feet section's
  // rectangles), kept like foot_separation. A foot pivoting on the spot next to the other swings
  // its toe into it while their origins stay foot_separation apart across the heading.
  double sole_clearance = 0.01;
  // m: a sole corner this close to the ground touches it (the sim node's
  // kinematic.foot_contact_distance_m). While no part of the foot is planted, touching corners
  // are held where they touched until they rise out of it, and a foot that touches when its
  // human foot plants is planted where it is: take-offs and landings do not slide.
  double contact_distance = 0.01;
};

struct SolverConfig {
  int iterations = 6;               // Gauss–Newton iterations per frame (warm-started)
  int first_frame_iterations = 60;  // on a stream's first frame (from the initial pose)
  double tolerance = 1e-5;          // rad or m: stop when the largest step is below this
  double damping = 1e-4;            // Levenberg–Marquardt damping, added to the diagonal
  double max_step = 0.3;            // rad or m: trust region of one iteration, per dof
  // Temporal terms against jitter, per frame (dofs in rad; the root in m and rad):
  double velocity_weight = 0.02;      // 1/rad: |q − q_prev|
  double acceleration_weight = 0.05;  // 1/rad: |q − 2 q_prev + q_prev2|
  double root_velocity_weight = 0.0;  // 1/m, 1/rad: the floating base
  double root_acceleration_weight = 0.0;
  double posture_weight = 0.01;  // 1/rad: pull towards the initial pose (redundancy)
  // Joint speed and acceleration limits (rad/s, rad/s²), bounds of the step from the previous
  // frames like the joint limits: a constraint that moves a light joint (a wrist) out of its way
  // in one frame would otherwise snap it round.
  double max_joint_speed = 25.0;
  double max_joint_acceleration = 900.0;
  int qp_iterations = 30;  // projected Newton iterations of the box QP
};

// The balance filter (StreamRetargeter, retarget/ik/stream_retargeter.h). A robot's mass is not
// distributed like a human's (its legs are heavier), so the human's motion retargeted as it is
// asks for a zero-moment point (ZMP) outside the feet at every step. The filter retargets each
// frame as it arrives, estimates from the robot's centre of mass how far the ZMP it needs lies
// outside the support polygon, and retargets the frame again preview_frames later with the
// pelvis and upper body shifted by the centre-of-mass correction that brings it back (the
// linear inverted pendulum's solution, which needs the future as well as the past: the reason
// for the preview). Output is delayed by preview_frames (the generation node can publish that
// far ahead, generation.publish_lead_frames, so that no delay shows).
struct BalanceConfig {
  bool enabled = false;
  int preview_frames = 6;         // frames a frame waits for (its correction looks this far ahead)
  int history_frames = 40;        // past frames whose ZMP excess still shapes a correction
  int acceleration_frames = 2;    // the centre of mass acceleration is averaged over ±this
  double gain = 1.0;              // correction applied per metre of centre-of-mass correction
  double contact_height = 0.005;  // m: a sole corner this close to the ground supports
  double max_shift = 0.12;        // m: the largest shift of the body
};

// Self-collision in the solve: a pair of the robot's collision geoms on bodies that must not touch
// (retarget/self_collision_pairs.h: min_tree_distance and exclude, as the sim node's kinematic
// check counts them) closer than `activation` is a row of the solve keeping it at least
// `clearance` apart, like the ground keeps a sole corner up: a residual row while closer than
// that, a watched inequality of the step otherwise. The `max_rows` closest pairs get rows. The
// pairs are found (MuJoCo's narrow phase) on a frame's first iteration and every
// `refresh_iterations` after; in between each is measured at the witness points it was found
// with, which move with their bodies.
struct SelfCollisionConfig {
  bool enabled = true;
  double clearance = 0.005;    // m: the least distance kept between two such geoms
  double activation = 0.03;    // m: pairs closer than this are rows of the solve
  double weight = 30.0;        // 1/m: weight of a row whose pair is closer than the clearance
  int max_rows = 16;           // the closest pairs kept
  int refresh_iterations = 6;  // Gauss–Newton iterations between two detections
  // At most this many more iterations when, after a frame's, a pair is closer than half the
  // clearance (one that closed in without being watched), each with the pairs found afresh.
  int repair_iterations = 3;
  int min_tree_distance = 2;  // bodies this close in the tree may touch (1 = parent and child)
  std::vector<std::pair<std::string, std::string>> exclude;  // more body pairs that may touch
};

// The robot pose the solver starts a stream from (and the posture term pulls towards). The
// MJCF's qpos0, then the keyframe if named, then root_height and joints if given.
struct InitialPose {
  std::string keyframe;  // MJCF <key> name; "" = none
  // m, world z of the floating base; nullopt: the lowest sole corner on the ground (with feet)
  std::optional<double> root_height;
  std::map<std::string, double> joints;  // joint name → rad (YAML: degrees)
};

struct MappingConfig {
  std::string source;               // the file it was read from (for messages)
  std::string robot_mjcf;           // robot.mjcf; a relative path resolves against the config file
  std::string root_body;            // robot.root_body: checked against the model's free-joint body
  std::vector<BodyTarget> targets;  // in SMPL joint order, at most one per joint
  std::array<FootConfig, 2> feet;   // [left, right]
  // The robot pose matching SMPL's rest pose (a T-pose facing +X): joint name → rad (YAML:
  // degrees). Joints not named are at 0. A body's target orientation is the human joint's
  // rotation away from SMPL rest applied to the body's world orientation in this pose.
  std::map<std::string, double> rest_pose;
  InitialPose initial_pose;
  ScaleConfig scale;
  // The SMPL ankle's height above the floor when standing, m: with the robot's ankle height in
  // the rest pose it sets the vertical offset of the scaled human (so standing maps to standing).
  double human_ankle_height = 0.07;
  // How much of the difference in proportions between the robot and the scaled human is
  // corrected, 0..1. Each mapped joint's bone from its nearest mapped ancestor gets the
  // difference between the robot's rest-pose bone and the scaled human's (measured on the
  // stream's first frame), turned with the human: at 1 the target skeleton has the robot's
  // proportions (hip and shoulder width, torso length), so every target is reachable; at 0 the
  // targets are the scaled human's joint positions.
  double bone_correction = 1.0;
  std::optional<double> height_offset;  // m, added to every target z; nullopt = from the above
  bool align_heading = true;            // turn each stream so its first frame faces the robot's +X
  bool recenter = true;  // move each stream so its first frame's pelvis is above x = y = 0
  ContactConfig contact;
  SolverConfig solver;
  BalanceConfig balance;
  SelfCollisionConfig self_collision;
};

// Reads a mapping from a parsed config (msgs::Config: a YAML file plus --set overrides). Throws
// msgs::ConfigError naming the source, the key and what was wrong: unknown keys (with the valid
// ones), wrong types, a target key that is not an SMPL joint name, a weight < 0, a missing
// foot body, thresholds in the wrong order, a non-positive scale.
// `source` names the config in messages (and becomes MappingConfig::source).
MappingConfig ParseMappingConfig(const msgs::Config& config, const std::string& source);

// Config::Load(path, overrides) + ParseMappingConfig. A relative robot.mjcf is made relative to
// the config file's folder (an override given with --set is taken relative to the working
// directory, like any command-line path).
MappingConfig LoadMappingConfig(const std::string& path,
                                const std::vector<std::string>& overrides = {});

}  // namespace kinema::retarget
