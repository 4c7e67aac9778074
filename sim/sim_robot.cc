#include "sim/sim_robot.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "msgs/strings.h"

namespace kinema::sim {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kMinContacts = 1000;  // contact list size of the kinematic collision model

// The value of the most specific entry matching `name`: the exact name, else the longest
// matching glob pattern. nullptr when none matches.
template <typename T>
const T* Lookup(const std::map<std::string, T>& table, const std::string& name) {
  const auto exact = table.find(name);
  if (exact != table.end()) return &exact->second;
  const T* best = nullptr;
  size_t best_length = 0;
  for (const auto& [pattern, value] : table) {
    if (MatchesPattern(pattern, name) && (best == nullptr || pattern.size() > best_length)) {
      best = &value;
      best_length = pattern.size();
    }
  }
  return best;
}

void ClassifyDrive(const mjModel& m, int actuator, SimJoint* joint) {
  joint->drive = JointDrive::kApplied;
  joint->actuator = -1;
  if (actuator < 0 || m.actuator_dyntype[actuator] != mjDYN_NONE) return;
  const mjtNum* gain = m.actuator_gainprm + actuator * mjNGAIN;
  const mjtNum* bias = m.actuator_biasprm + actuator * mjNBIAS;
  const double gear = m.actuator_gear[6 * actuator];
  if (gear == 0.0 || m.actuator_gaintype[actuator] != mjGAIN_FIXED) return;
  if (m.actuator_biastype[actuator] == mjBIAS_AFFINE && gain[0] > 0 && bias[0] == 0 &&
      std::abs(bias[1] + gain[0]) <= 1e-9 * gain[0]) {
    joint->drive = JointDrive::kServo;
  } else if (m.actuator_biastype[actuator] == mjBIAS_NONE && gain[0] != 0) {
    joint->drive = JointDrive::kMotor;
  } else {
    return;
  }
  joint->actuator = actuator;
  joint->gear = gear;
  joint->gain = gain[0];
}

double ActuatorTorqueLimit(const mjModel& m, const SimJoint& joint) {
  if (joint.actuator < 0) return kInf;
  const int a = joint.actuator;
  double limit = kInf;
  if (m.actuator_forcelimited[a]) {
    limit = std::max(std::abs(m.actuator_forcerange[2 * a]),
                     std::abs(m.actuator_forcerange[2 * a + 1])) *
            std::abs(joint.gear);
  }
  if (joint.drive == JointDrive::kMotor && m.actuator_ctrllimited[a]) {
    const double ctrl =
        std::max(std::abs(m.actuator_ctrlrange[2 * a]), std::abs(m.actuator_ctrlrange[2 * a + 1]));
    limit = std::min(limit, ctrl * std::abs(joint.gain * joint.gear));
  }
  return limit;
}

std::shared_ptr<const mjModel> MakeContactModel(const mjModel& scene, const std::vector<int>& feet,
                                                double margin) {
  mjModel* copy = mj_copyModel(nullptr, &scene);
  if (copy == nullptr) throw SimSetupError("mj_copyModel failed (out of memory?)");
  for (int g = 0; g < copy->ngeom; ++g) {
    if (std::find(feet.begin(), feet.end(), copy->geom_bodyid[g]) != feet.end()) {
      copy->geom_margin[g] = std::max<mjtNum>(copy->geom_margin[g], margin);
    }
  }
  copy->nconmax = std::max(copy->nconmax, kMinContacts);
  return std::shared_ptr<const mjModel>(copy, retarget::MjModelDeleter());
}

// A robot joint as the stages drive and judge it: its scene addresses and limits, its speed
// limit, its drive, PD gains and torque limit from the settings.
SimJoint MakeJoint(const mjModel& m, const std::string& name, const retarget::RobotJoint& sj,
                   const SimSettings& settings) {
  const CheckThresholds& checks = settings.checks;
  const PhysicsSettings& physics = settings.physics;
  SimJoint joint;
  joint.name = name;
  joint.qpos = sj.qpos_address;
  joint.dof = sj.dof_address;
  joint.limited = sj.limited;
  joint.lower = sj.lower;
  joint.upper = sj.upper;
  const double* speed = Lookup(checks.joint_speed_limits, joint.name);
  joint.speed_limit = speed ? *speed : checks.max_joint_speed_radps;
  ClassifyDrive(m, sj.actuator_id, &joint);
  if (joint.drive != JointDrive::kServo) {
    const std::pair<double, double>* gains = Lookup(physics.pd_gains, joint.name);
    joint.kp = gains ? gains->first : physics.pd_kp;
    joint.kd = gains ? gains->second : physics.pd_kd;
  }
  const double* torque = Lookup(physics.torque_limits, joint.name);
  joint.torque_limit = torque ? *torque : ActuatorTorqueLimit(m, joint);
  return joint;
}

}  // namespace

const char* JointDriveName(JointDrive drive) {
  switch (drive) {
    case JointDrive::kServo:
      return "servo";
    case JointDrive::kMotor:
      return "motor";
    case JointDrive::kApplied:
      return "applied";
  }
  return "?";
}

SimRobot SimRobot::Load(const SimSettings& settings) {
  if (settings.robot.mjcf.empty()) {
    throw SimSetupError(
        "robot.mjcf is not set: give the robot's MJCF file (--robot PATH or --set "
        "robot.mjcf=PATH)");
  }
  retarget::RobotModel robot = retarget::RobotModel::Load(settings.robot.mjcf);
  retarget::RobotModel scene =
      settings.robot.scene.empty() ? robot : retarget::RobotModel::Load(settings.robot.scene);
  return Make(std::move(robot), std::move(scene), settings);
}

SimRobot SimRobot::Make(retarget::RobotModel robot, retarget::RobotModel scene,
                        const SimSettings& settings) {
  SimRobot r;
  r.settings_ = std::make_shared<const SimSettings>(settings);
  r.robot_ = std::make_shared<const retarget::RobotModel>(std::move(robot));
  r.scene_ = std::make_shared<const retarget::RobotModel>(std::move(scene));
  const retarget::RobotModel& sc = *r.scene_;
  const mjModel& m = sc.model();
  const std::string source =
      settings.robot.scene.empty() ? settings.robot.mjcf : settings.robot.scene;
  const std::string where = source.empty() ? sc.name() : source;

  if (sc.root_body() != r.robot_->root_body()) {
    throw SimSetupError(where + ": the scene's floating base is \"" + sc.root_body() +
                        "\", the robot's is \"" + r.robot_->root_body() + "\"");
  }
  r.root_body_ = sc.root_body_id();
  r.root_qpos_ = sc.root_qpos_address();
  r.root_dof_ = sc.root_dof_address();
  r.qpos0_.assign(m.qpos0, m.qpos0 + m.nq);
  r.body_names_.resize(m.nbody);
  for (int b = 0; b < m.nbody; ++b) r.body_names_[b] = m.names + m.name_bodyadr[b];
  const std::vector<std::string> robot_body_names = r.FindRobotBodies();
  r.gravity_ = std::sqrt(m.opt.gravity[0] * m.opt.gravity[0] + m.opt.gravity[1] * m.opt.gravity[1] +
                         m.opt.gravity[2] * m.opt.gravity[2]);
  r.ResolveJoints(where);
  r.ResolveFeet(robot_body_names);
  r.FindGround(where);
  r.ResolveSelfCollisionPairs(robot_body_names, where);
  r.MeasureRootUpAxis();
  r.contact_model_ = MakeContactModel(m, r.feet_, settings.kinematic.foot_contact_distance_m);
  return r;
}

std::vector<std::string> SimRobot::FindRobotBodies() {
  const mjModel& m = model();
  is_robot_body_.assign(m.nbody, 0);
  std::vector<std::string> names;
  for (int b = 1; b < m.nbody; ++b) {
    int a = b;
    while (a > 0 && a != root_body_) a = m.body_parentid[a];
    if (a == root_body_) {
      is_robot_body_[b] = 1;
      robot_bodies_.push_back(b);
      names.push_back(body_names_[b]);
      total_mass_ += m.body_mass[b];
    }
  }
  return names;
}

void SimRobot::ResolveJoints(const std::string& where) {
  const retarget::RobotModel& wire = *robot_;
  std::vector<std::string> undriven;
  for (const retarget::RobotJoint& rj : wire.joints()) {
    const int index = scene_->JointIndex(rj.name);
    if (index < 0) {
      throw SimSetupError(where + ": has no joint \"" + rj.name + "\" of robot " + wire.name());
    }
    const SimJoint joint = MakeJoint(model(), rj.name, scene_->joints()[index], *settings_);
    if (joint.drive != JointDrive::kServo && joint.kp == 0.0 && joint.kd == 0.0) {
      undriven.push_back(joint.name);
    }
    joints_.push_back(joint);
  }
  const PhysicsSettings& physics = settings_->physics;
  if (!undriven.empty() && (physics.free || physics.assisted)) {
    throw SimSetupError(where + ": joints without a position actuator and without PD gains: " +
                        msgs::Join(undriven) +
                        " (set physics.pd_kp and physics.pd_kd, or physics.pd_gains per joint)");
  }
}

void SimRobot::ResolveFeet(const std::vector<std::string>& robot_body_names) {
  const mjModel& m = model();
  const std::vector<std::string>& names = settings_->robot.feet;
  if (names.empty()) {
    throw SimSetupError("robot.feet is empty: name the robot's foot bodies (one of: " +
                        msgs::Join(robot_body_names) + ")");
  }
  foot_index_.assign(m.nbody, -1);
  for (const std::string& name : names) {
    const int body = mj_name2id(&m, mjOBJ_BODY, name.c_str());
    if (body < 0 || !is_robot_body_[body]) {
      throw SimSetupError("robot.feet: \"" + name + "\" is not a body of robot " + robot_->name() +
                          " (bodies: " + msgs::Join(robot_body_names) + ")");
    }
    foot_index_[body] = static_cast<int>(feet_.size());
    feet_.push_back(body);
  }
}

// The ground: static collision geoms (on the world body or welded to it).
void SimRobot::FindGround(const std::string& where) {
  const mjModel& m = model();
  is_ground_geom_.assign(m.ngeom, 0);
  bool ground = false;
  for (int g = 0; g < m.ngeom; ++g) {
    const int body = m.geom_bodyid[g];
    if (m.body_weldid[body] == 0 && (m.geom_contype[g] | m.geom_conaffinity[g]) != 0) {
      is_ground_geom_[g] = 1;
      ground = true;
    }
  }
  if (!ground) {
    throw SimSetupError(where +
                        ": has no floor (no static collision geom); give robot.scene, an MJCF "
                        "that includes the robot and adds a floor");
  }
}

// Self-collision pairs: robot bodies at least min_tree_distance apart, not excluded.
void SimRobot::ResolveSelfCollisionPairs(const std::vector<std::string>& robot_body_names,
                                         const std::string& where) {
  const KinematicSettings& kinematic = settings_->kinematic;
  try {
    self_pairs_ = retarget::SelfCollisionPairs(
        model(), robot_bodies_,
        {kinematic.self_collision_min_tree_distance, kinematic.self_collision_exclude});
  } catch (const std::invalid_argument& e) {
    throw SimSetupError("kinematic.self_collision_exclude: " + std::string(e.what()) + " of " +
                        where + " (bodies: " + msgs::Join(robot_body_names) + ")");
  }
}

// The root's up axis: world +Z expressed in the root frame at qpos0.
void SimRobot::MeasureRootUpAxis() {
  const mjModel& m = model();
  mjtNum inverse[4], up_world[3] = {0, 0, 1}, up_local[3];
  mju_negQuat(inverse, m.qpos0 + root_qpos_ + 3);
  mju_rotVecQuat(up_local, up_world, inverse);
  for (int k = 0; k < 3; ++k) up_local_[k] = up_local[k];
}

bool SimRobot::AcceptsHash(const std::string& hash) const {
  return !hash.empty() && (hash == robot_->hash() || hash == scene_->hash());
}

std::vector<std::string> SimRobot::accepted_hashes() const {
  std::vector<std::string> hashes = {robot_->hash()};
  if (scene_->hash() != robot_->hash()) hashes.push_back(scene_->hash());
  return hashes;
}

bool SimRobot::CountsAsSelfCollision(int body_a, int body_b) const {
  return self_pairs_.Counts(body_a, body_b);
}

}  // namespace kinema::sim
