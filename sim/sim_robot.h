// The robot as the validation sees it: the wire model (the robot MJCF, whose hash frames must
// carry and whose joint order they use), the scene it is simulated and drawn in (the same
// file, or one that includes it and adds a floor), and everything resolved once from the
// settings: foot bodies, ground geoms, which body pairs count as self-collisions, how each
// joint is driven and its limits.
//
// Immutable after Load/Make and safe to share between threads (every stage keeps its own
// mjData); copies are cheap (the MuJoCo models are shared).
#pragma once

#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "retarget/robot_model.h"
#include "retarget/self_collision_pairs.h"
#include "sim/sim_settings.h"

namespace kinema::sim {

// The robot files and the settings do not fit together: an unknown foot body, a scene whose
// joints differ from the robot's, no floor, a joint nobody drives. what() names the file, the
// value found and the valid ones.
class SimSetupError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// How the physics tracking drives a joint.
enum class JointDrive {
  kServo,    // a position actuator: ctrl = gear * q_ref (MuJoCo's <position>, or a <general>
             // with fixed gain kp and affine bias (0, -kp, -kv))
  kMotor,    // a force actuator: ctrl = PD torque / (gain * gear)
  kApplied,  // no usable actuator: the PD torque goes straight into qfrc_applied
};
const char* JointDriveName(JointDrive drive);  // "servo", "motor", "applied"

struct SimJoint {
  std::string name;
  int qpos = -1;  // address in the scene's qpos
  int dof = -1;   // address in the scene's qvel
  bool limited = false;
  double lower = 0.0;        // rad (m for slide joints); -inf when not limited
  double upper = 0.0;        // rad; +inf when not limited
  double speed_limit = 0.0;  // rad/s, from checks.max_joint_speed_radps / joint_speed_limits
  JointDrive drive = JointDrive::kApplied;
  int actuator = -1;  // scene actuator id (servo, motor), -1 for applied
  double gear = 1.0;  // actuator gear (transmission ratio)
  double gain = 1.0;  // motor: force = gain * ctrl
  double kp = 0.0;    // motor, applied: PD gains, N·m/rad and N·m·s/rad
  double kd = 0.0;
  double torque_limit = 0.0;  // N·m at the joint; +inf when unknown (left out of torque use)
};

class SimRobot {
 public:
  // Loads settings.robot.mjcf (and .scene) and resolves the settings against them. Throws
  // retarget::RobotModelError when a file does not load, SimSetupError when they do not fit.
  static SimRobot Load(const SimSettings& settings);
  // The same from loaded models; `scene` may be the robot itself.
  static SimRobot Make(retarget::RobotModel robot, retarget::RobotModel scene,
                       const SimSettings& settings);

  const SimSettings& settings() const { return *settings_; }
  // The wire model: Describe(), hash(), the joint order of frames.
  const retarget::RobotModel& robot() const { return *robot_; }
  // The scene model every stage simulates and draws.
  const mjModel& model() const { return scene_->model(); }
  // The scene with the foot geoms' margins set to kinematic.foot_contact_distance_m and room
  // for more contacts: the kinematic checker's collision model.
  const mjModel& contact_model() const { return *contact_model_; }
  // Whether frames carrying `hash` are for this robot (the robot's or the scene's hash).
  bool AcceptsHash(const std::string& hash) const;
  std::vector<std::string> accepted_hashes() const;

  int nq() const { return model().nq; }
  int nv() const { return model().nv; }
  int root_body() const { return root_body_; }  // scene body id of the floating base
  int root_qpos() const { return root_qpos_; }  // qpos[a..a+3) position, [a+3..a+7) w x y z
  int root_dof() const { return root_dof_; }    // qvel[a..a+3) linear (world), [a+3..a+6) angular
  const std::vector<SimJoint>& joints() const { return joints_; }  // frame order
  // The scene's qpos0 ([nq]); stages start every frame from it, so scene joints that are not
  // robot joints keep their default values.
  const std::vector<double>& qpos0() const { return qpos0_; }

  // Robot bodies (the root's subtree), scene body ids.
  const std::vector<int>& robot_bodies() const { return robot_bodies_; }
  bool IsRobotBody(int body) const { return is_robot_body_[body] != 0; }
  const std::vector<int>& feet() const { return feet_; }       // scene body ids, settings order
  int FootIndex(int body) const { return foot_index_[body]; }  // index into feet(), -1 if none
  bool IsGroundGeom(int geom) const { return is_ground_geom_[geom] != 0; }
  // Whether a contact between two robot bodies counts as a self-collision (not adjacent in the
  // tree, not excluded).
  bool CountsAsSelfCollision(int body_a, int body_b) const;
  const std::string& BodyName(int body) const { return body_names_[body]; }

  double total_mass() const { return total_mass_; }         // kg, robot bodies
  double weight() const { return total_mass_ * gravity_; }  // N
  // The root body's axis that points up (world +Z) at qpos0, in root coordinates.
  const double* root_up_local() const { return up_local_; }

 private:
  SimRobot() = default;
  // The steps of Make after the root, in order; `where` names the scene file in messages.
  // Each throws SimSetupError naming what does not fit.
  std::vector<std::string> FindRobotBodies();  // returns their names
  void ResolveJoints(const std::string& where);
  void ResolveFeet(const std::vector<std::string>& robot_body_names);
  void FindGround(const std::string& where);
  void ResolveSelfCollisionPairs(const std::vector<std::string>& robot_body_names,
                                 const std::string& where);
  void MeasureRootUpAxis();

  std::shared_ptr<const SimSettings> settings_;
  std::shared_ptr<const retarget::RobotModel> robot_;
  std::shared_ptr<const retarget::RobotModel> scene_;
  std::shared_ptr<const mjModel> contact_model_;
  int root_body_ = -1, root_qpos_ = -1, root_dof_ = -1;
  std::vector<SimJoint> joints_;
  std::vector<double> qpos0_;
  std::vector<int> robot_bodies_;
  std::vector<char> is_robot_body_;
  std::vector<int> feet_;
  std::vector<int> foot_index_;
  std::vector<char> is_ground_geom_;
  retarget::SelfCollisionPairs self_pairs_;
  std::vector<std::string> body_names_;
  double total_mass_ = 0.0;
  double gravity_ = 9.81;
  double up_local_[3] = {0, 0, 1};
};

}  // namespace kinema::sim
