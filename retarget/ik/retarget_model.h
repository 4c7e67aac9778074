// The immutable half of retargeting: a robot and its mapping config, checked against each other
// and turned into the targets, feet and scales Retarget() (retarget/ik/retarget.h) works with.
// Immutable once made: any number of threads may share one.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <stdexcept>
#include <string>
#include <vector>

#include "msgs/smpl_skeleton.h"
#include "retarget/ik/self_collision.h"
#include "retarget/mapping.h"
#include "retarget/mujoco_model.h"
#include "retarget/robot_model.h"

namespace kinema::retarget {

// A mapping that does not fit its robot (a body or joint it names is missing, a foot without a
// sole, a scale that cannot be measured). what() names the config file and every problem.
class RetargetError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The derived, immutable description of one mapped body.
struct TargetSpec {
  int smpl_joint = -1;
  int body_id = -1;                 // MuJoCo body id
  std::string body;                 // its name
  Eigen::Vector3d point;            // body frame, m: the tracked point (position_offset)
  Eigen::Matrix3d rest_rotation;    // world orientation of the body in the rest pose, times the
                                    // rotation offset: the target orientation at SMPL rest
  double position_weight = 0.0;     // 1/m
  double orientation_weight = 0.0;  // 1/rad
};

// The derived description of one foot: its body and its sole's four corners.
struct FootSpec {
  int body_id = -1;
  // Corners [heel left, heel right, toe left, toe right]: in the body frame (m) and in the rest
  // frame (axes of the world in the rest pose, relative to the body origin, m).
  std::array<Eigen::Vector3d, 4> corners_body;
  std::array<Eigen::Vector3d, 4> corners_rest;
  Eigen::Matrix3d rest_rotation;  // world orientation of the body in the rest pose
  double ankle_height = 0.0;      // m: the mapped SMPL ankle point above the sole in the rest pose
};

class RetargetModel {
 public:
  // Checks `mapping` against `robot` and derives everything the solver needs (rest-pose
  // orientations, soles, limits, the initial pose). Throws RetargetError listing every body or
  // joint the mapping names that the robot lacks (with the robot's names that exist), a root
  // body that is not the free joint's, a foot whose sole cannot be measured, a missing keyframe.
  static RetargetModel Create(RobotModel robot, MappingConfig mapping);
  // LoadMappingConfig(config_path, overrides), then the robot from `robot_mjcf` if it is not
  // empty, else from the config's robot.mjcf. Throws msgs::ConfigError, RobotModelError or
  // RetargetError; a missing robot path is a RetargetError saying how to give one.
  static RetargetModel Load(const std::string& config_path,
                            const std::vector<std::string>& overrides = {},
                            const std::string& robot_mjcf = "");

  const RobotModel& robot() const { return robot_; }
  const mjModel& mj() const { return robot_.model(); }
  const MappingConfig& mapping() const { return mapping_; }
  const std::vector<TargetSpec>& targets() const { return targets_; }
  const std::array<FootSpec, 2>& feet() const { return feet_; }
  bool has_feet() const { return feet_[0].body_id >= 0; }
  // Index into targets() of the target of an SMPL joint, -1 if the joint is not mapped.
  int TargetOf(int smpl_joint) const { return target_of_[smpl_joint]; }

  const Eigen::VectorXd& initial_qpos() const { return initial_qpos_; }  // [nq]
  const Eigen::VectorXd& rest_qpos() const { return rest_qpos_; }        // [nq]
  // Per dof ([nv]): joint limits (±inf for the floating base and unlimited joints).
  const Eigen::VectorXd& dof_lower() const { return dof_lower_; }
  const Eigen::VectorXd& dof_upper() const { return dof_upper_; }
  // Per dof ([nv]): true for the floating base's six.
  const std::vector<bool>& dof_is_root() const { return dof_is_root_; }
  // Per dof ([nv]): the qpos index of a hinge or slide dof, -1 for the floating base's.
  const std::vector<int>& dof_qpos() const { return dof_qpos_; }
  // Robot lengths for measured scales, m (0 when the mapping does not allow measuring one).
  double robot_leg_length() const { return robot_leg_length_; }
  double robot_arm_length() const { return robot_arm_length_; }
  double robot_spine_length() const { return robot_spine_length_; }
  // The pelvis target's point above the lowest sole corner in the initial pose, m (0 if the
  // pelvis is not mapped or there are no feet): what a standing human's pelvis maps to.
  double standing_pelvis_height() const { return standing_pelvis_height_; }
  // The body pairs that must not touch (self_collision.min_tree_distance and exclude), what the
  // metrics count; and the collision-geom pairs on them the solve keeps apart (none when
  // self_collision.enabled is off).
  const SelfCollisionPairs& self_collision_pairs() const { return self_collision_pairs_; }
  const SelfCollisionGeoms& self_collision() const { return self_collision_; }
  // Rows of the stacked residual at most (targets, sole corners, self-collision).
  int max_rows() const { return max_rows_; }
  // Per SMPL joint ([22]): the tracked point of its target in the rest pose (world, m; zero if
  // not mapped), and the nearest strict ancestor that is mapped (-1 if none).
  const std::array<Eigen::Vector3d, msgs::kSmplJointCount>& rest_points() const {
    return rest_points_;
  }
  const std::array<int, msgs::kSmplJointCount>& mapped_ancestor() const { return mapped_ancestor_; }

 private:
  RetargetModel(RobotModel robot, MappingConfig mapping)
      : robot_(std::move(robot)), mapping_(std::move(mapping)) {}
  RobotModel robot_;
  MappingConfig mapping_;
  std::vector<TargetSpec> targets_;
  std::array<int, msgs::kSmplJointCount> target_of_{};
  std::array<FootSpec, 2> feet_;
  Eigen::VectorXd initial_qpos_, rest_qpos_, dof_lower_, dof_upper_;
  std::vector<bool> dof_is_root_;
  std::vector<int> dof_qpos_;
  double robot_leg_length_ = 0.0, robot_arm_length_ = 0.0, robot_spine_length_ = 0.0;
  double standing_pelvis_height_ = 0.0;
  SelfCollisionPairs self_collision_pairs_;
  SelfCollisionGeoms self_collision_;
  int max_rows_ = 0;
  std::array<Eigen::Vector3d, msgs::kSmplJointCount> rest_points_;
  std::array<int, msgs::kSmplJointCount> mapped_ancestor_{};
};

}  // namespace kinema::retarget
