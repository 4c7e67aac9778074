// RetargetModel::Create: the mapping checked against the robot, and everything derived from the
// robot's rest pose.
#include "retarget/ik/retarget_model.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "retarget/ik/rotation.h"

namespace kinema::retarget {
namespace {

using msgs::SmplJoint;

std::string Names(const mjModel& m, mjtObj type, int count, const int* addresses) {
  std::string names;
  for (int i = 0; i < count; ++i) {
    const char* name = m.names + addresses[i];
    if (name[0] == '\0') continue;
    if (type == mjOBJ_BODY && i == 0) continue;  // the world
    names += (names.empty() ? "" : ", ") + std::string(name);
  }
  return names;
}

// Accumulates every problem, so one run names all of them.
class Problems {
 public:
  void Add(const std::string& problem) { list_.push_back(problem); }
  void ThrowIfAny(const std::string& source) const {
    if (list_.empty()) return;
    std::ostringstream message;
    message << source << ": the mapping does not fit the robot:";
    for (const std::string& p : list_) message << "\n  - " << p;
    throw RetargetError(message.str());
  }

 private:
  std::vector<std::string> list_;
};

// Bounding box of a foot body's primitive collision geoms in rest-frame axes (world axes in the
// rest pose), relative to the body origin. False if the body has none.
bool SoleBox(const mjModel& m, const mjData& d, int body, Eigen::Vector3d* lo,
             Eigen::Vector3d* hi) {
  bool any = false;
  lo->setConstant(INFINITY);
  hi->setConstant(-INFINITY);
  const Eigen::Vector3d origin(d.xpos + 3 * body);
  for (int g = m.body_geomadr[body]; g >= 0 && g < m.body_geomadr[body] + m.body_geomnum[body];
       ++g) {
    if (m.geom_contype[g] == 0 && m.geom_conaffinity[g] == 0) continue;
    const Eigen::Matrix3d r = ik::FromMj(d.geom_xmat + 9 * g);
    const Eigen::Vector3d c = Eigen::Vector3d(d.geom_xpos + 3 * g) - origin;
    const double* s = m.geom_size + 3 * g;
    Eigen::Vector3d half;
    switch (m.geom_type[g]) {
      case mjGEOM_SPHERE:
        half.setConstant(s[0]);
        break;
      case mjGEOM_CAPSULE:
      case mjGEOM_CYLINDER:
        for (int i = 0; i < 3; ++i) half[i] = std::abs(r(i, 2)) * s[1] + s[0];
        break;
      case mjGEOM_BOX:
      case mjGEOM_ELLIPSOID:
        half = r.cwiseAbs() * Eigen::Vector3d(s[0], s[1], s[2]);
        break;
      default:
        continue;  // planes, meshes, height fields: not measurable here
    }
    *lo = lo->cwiseMin(c - half);
    *hi = hi->cwiseMax(c + half);
    any = true;
  }
  return any;
}

}  // namespace

RetargetModel RetargetModel::Create(RobotModel robot, MappingConfig mapping) {
  RetargetModel rm(std::move(robot), std::move(mapping));
  const mjModel& m = rm.robot_.model();
  const MappingConfig& map = rm.mapping_;
  Problems problems;
  const auto body_id = [&](const std::string& name, const std::string& key) {
    const int id = mj_name2id(&m, mjOBJ_BODY, name.c_str());
    if (id <= 0) {
      problems.Add(key + ": body \"" + name + "\" is not in robot " + rm.robot_.name() +
                   " (bodies: " + Names(m, mjOBJ_BODY, m.nbody, m.name_bodyadr) + ")");
    }
    return id;
  };
  const auto joint_index = [&](const std::string& name, const std::string& key) {
    const int index = rm.robot_.JointIndex(name);
    if (index < 0) {
      problems.Add(key + ": joint \"" + name + "\" is not a hinge or slide joint of robot " +
                   rm.robot_.name() + " (joints: " + Names(m, mjOBJ_JOINT, m.njnt, m.name_jntadr) +
                   ")");
    }
    return index;
  };

  if (!map.root_body.empty() && map.root_body != rm.robot_.root_body()) {
    problems.Add("robot.root_body: \"" + map.root_body + "\" is not the floating base; robot " +
                 rm.robot_.name() + "'s free joint is on \"" + rm.robot_.root_body() + "\"");
  }
  rm.target_of_.fill(-1);
  for (const BodyTarget& t : map.targets) {
    TargetSpec spec;
    spec.smpl_joint = t.smpl_joint;
    spec.body = t.body;
    spec.body_id =
        body_id(t.body, "targets." + std::string(msgs::kSmplJointNames[t.smpl_joint]) + ".body");
    spec.point = t.position_offset;
    spec.position_weight = t.position_weight;
    spec.orientation_weight = t.orientation_weight;
    rm.target_of_[t.smpl_joint] = static_cast<int>(rm.targets_.size());
    rm.targets_.push_back(spec);
  }
  std::vector<std::pair<int, double>> rest_joints, initial_joints;
  for (const auto& [name, angle] : map.rest_pose) {
    const int j = joint_index(name, "rest_pose." + name);
    if (j >= 0) rest_joints.emplace_back(j, angle);
  }
  for (const auto& [name, angle] : map.initial_pose.joints) {
    const int j = joint_index(name, "initial_pose.joints." + name);
    if (j >= 0) initial_joints.emplace_back(j, angle);
  }
  int keyframe = -1;
  if (!map.initial_pose.keyframe.empty()) {
    keyframe = mj_name2id(&m, mjOBJ_KEY, map.initial_pose.keyframe.c_str());
    if (keyframe < 0) {
      problems.Add("initial_pose.keyframe: robot " + rm.robot_.name() + " has no keyframe \"" +
                   map.initial_pose.keyframe +
                   "\" (keyframes: " + Names(m, mjOBJ_KEY, m.nkey, m.name_keyadr) + ")");
    }
  }
  const bool with_feet = !map.feet[0].body.empty();
  std::array<int, 2> foot_bodies = {-1, -1};
  if (with_feet) {
    foot_bodies[0] = body_id(map.feet[0].body, "feet.left.body");
    foot_bodies[1] = body_id(map.feet[1].body, "feet.right.body");
  }
  problems.ThrowIfAny(map.source);

  // Limits per dof, the root's dofs, and the poses.
  const int nq = m.nq, nv = m.nv;
  rm.dof_lower_ = Eigen::VectorXd::Constant(nv, -INFINITY);
  rm.dof_upper_ = Eigen::VectorXd::Constant(nv, INFINITY);
  rm.dof_is_root_.assign(nv, false);
  rm.dof_qpos_.assign(nv, -1);
  for (int k = 0; k < 6; ++k) rm.dof_is_root_[rm.robot_.root_dof_address() + k] = true;
  for (const RobotJoint& j : rm.robot_.joints()) {
    rm.dof_lower_[j.dof_address] = j.lower;
    rm.dof_upper_[j.dof_address] = j.upper;
    rm.dof_qpos_[j.dof_address] = j.qpos_address;
  }
  const auto clamp_joints = [&](Eigen::VectorXd* q) {
    for (const RobotJoint& j : rm.robot_.joints()) {
      (*q)[j.qpos_address] = std::clamp((*q)[j.qpos_address], j.lower, j.upper);
    }
  };
  rm.rest_qpos_ = Eigen::Map<const Eigen::VectorXd>(m.qpos0, nq);
  for (const auto& [j, angle] : rest_joints)
    rm.rest_qpos_[rm.robot_.joints()[j].qpos_address] = angle;
  clamp_joints(&rm.rest_qpos_);
  rm.initial_qpos_ = Eigen::Map<const Eigen::VectorXd>(m.qpos0, nq);
  if (keyframe >= 0) {
    rm.initial_qpos_ = Eigen::Map<const Eigen::VectorXd>(m.key_qpos + keyframe * nq, nq);
  }
  if (map.initial_pose.root_height) {
    rm.initial_qpos_[rm.robot_.root_qpos_address() + 2] = *map.initial_pose.root_height;
  }
  for (const auto& [j, angle] : initial_joints) {
    rm.initial_qpos_[rm.robot_.joints()[j].qpos_address] = angle;
  }
  clamp_joints(&rm.initial_qpos_);
  Eigen::Map<Eigen::Vector4d> root_quat(rm.initial_qpos_.data() + rm.robot_.root_qpos_address() +
                                        3);
  if (!(root_quat.norm() > 1e-9)) root_quat = Eigen::Vector4d(1, 0, 0, 0);
  root_quat.normalize();

  // The rest pose: body orientations, tracked points, soles.
  UniqueMjData d = MakeData(m);
  Eigen::Map<Eigen::VectorXd>(d->qpos, nq) = rm.rest_qpos_;
  mj_kinematics(&m, d.get());
  std::array<Eigen::Vector3d, msgs::kSmplJointCount>& rest_points = rm.rest_points_;
  for (Eigen::Vector3d& p : rest_points) p.setZero();
  for (size_t i = 0; i < rm.targets_.size(); ++i) {
    TargetSpec& spec = rm.targets_[i];
    const Eigen::Matrix3d r = ik::FromMj(d->xmat + 9 * spec.body_id);
    spec.rest_rotation = r * ik::FromEulerXyz(map.targets[i].rotation_offset);
    rest_points[spec.smpl_joint] = Eigen::Vector3d(d->xpos + 3 * spec.body_id) + r * spec.point;
  }
  for (int j = 0; j < msgs::kSmplJointCount; ++j) {
    int a = msgs::kSmplParents[j];
    while (a >= 0 && rm.target_of_[a] < 0) a = msgs::kSmplParents[a];
    rm.mapped_ancestor_[j] = a;
  }
  const auto mapped = [&](std::initializer_list<int> joints) {
    for (int j : joints) {
      if (rm.target_of_[j] < 0) return false;
    }
    return true;
  };
  const auto dist = [&](int a, int b) { return (rest_points[a] - rest_points[b]).norm(); };
  if (mapped({SmplJoint::kLeftHip, SmplJoint::kLeftKnee, SmplJoint::kLeftAnkle,
              SmplJoint::kRightHip, SmplJoint::kRightKnee, SmplJoint::kRightAnkle})) {
    rm.robot_leg_length_ = 0.5 * (dist(SmplJoint::kLeftHip, SmplJoint::kLeftKnee) +
                                  dist(SmplJoint::kLeftKnee, SmplJoint::kLeftAnkle) +
                                  dist(SmplJoint::kRightHip, SmplJoint::kRightKnee) +
                                  dist(SmplJoint::kRightKnee, SmplJoint::kRightAnkle));
  }
  if (mapped({SmplJoint::kLeftShoulder, SmplJoint::kLeftElbow, SmplJoint::kLeftWrist,
              SmplJoint::kRightShoulder, SmplJoint::kRightElbow, SmplJoint::kRightWrist})) {
    rm.robot_arm_length_ = 0.5 * (dist(SmplJoint::kLeftShoulder, SmplJoint::kLeftElbow) +
                                  dist(SmplJoint::kLeftElbow, SmplJoint::kLeftWrist) +
                                  dist(SmplJoint::kRightShoulder, SmplJoint::kRightElbow) +
                                  dist(SmplJoint::kRightElbow, SmplJoint::kRightWrist));
  }
  if (mapped({SmplJoint::kPelvis, SmplJoint::kLeftShoulder, SmplJoint::kRightShoulder})) {
    rm.robot_spine_length_ =
        (rest_points[SmplJoint::kPelvis] -
         0.5 * (rest_points[SmplJoint::kLeftShoulder] + rest_points[SmplJoint::kRightShoulder]))
            .norm();
  }
  if (!map.scale.legs && !map.scale.global && !(rm.robot_leg_length_ > 1e-3)) {
    problems.Add(
        "scale.legs: auto needs targets for left_hip, left_knee, left_ankle, right_hip, "
        "right_knee and right_ankle at distinct points; give scale.legs or scale.global");
  }

  int rows = 0;
  for (const TargetSpec& t : rm.targets_) {
    rows += (t.position_weight > 0 ? 3 : 0) + (t.orientation_weight > 0 ? 3 : 0);
  }
  if (with_feet) {
    for (int side = 0; side < 2; ++side) {
      const FootConfig& fc = map.feet[side];
      FootSpec& foot = rm.feet_[side];
      foot.body_id = foot_bodies[side];
      const std::string key = side == 0 ? "feet.left" : "feet.right";
      double heel = fc.heel_x, toe = fc.toe_x, y = fc.sole_y, half = fc.half_width,
             bottom = fc.bottom_z;
      if (fc.sole_auto) {
        Eigen::Vector3d lo, hi;
        if (!SoleBox(m, *d, foot.body_id, &lo, &hi)) {
          problems.Add(key + ": body \"" + fc.body +
                       "\" has no primitive collision geom to measure its sole from; give "
                       "heel_x, toe_x, half_width and bottom_z");
          continue;
        }
        heel = lo.x();
        toe = hi.x();
        y = 0.5 * (lo.y() + hi.y());
        half = 0.5 * (hi.y() - lo.y());
        bottom = lo.z();
      }
      foot.corners_rest = {
          Eigen::Vector3d(heel, y + half, bottom), Eigen::Vector3d(heel, y - half, bottom),
          Eigen::Vector3d(toe, y + half, bottom), Eigen::Vector3d(toe, y - half, bottom)};
      const Eigen::Matrix3d r = ik::FromMj(d->xmat + 9 * foot.body_id);
      foot.rest_rotation = r;
      for (int k = 0; k < 4; ++k) foot.corners_body[k] = r.transpose() * foot.corners_rest[k];
      const double sole_z = d->xpos[3 * foot.body_id + 2] + bottom;
      const int ankle = side == 0 ? SmplJoint::kLeftAnkle : SmplJoint::kRightAnkle;
      foot.ankle_height =
          (rm.target_of_[ankle] >= 0 ? rest_points[ankle].z() : d->xpos[3 * foot.body_id + 2]) -
          sole_z;
      rows += 4 * 3;
    }
  }
  if (with_feet) rows += 2;  // the feet's separation and their soles' gap
  problems.ThrowIfAny(map.source);
  rm.max_rows_ = std::max(rows, 1);

  // Standing: the initial pose with its lowest sole corner on the ground (unless root_height is
  // given), and its pelvis point above that corner.
  if (with_feet) {
    Eigen::Map<Eigen::VectorXd>(d->qpos, nq) = rm.initial_qpos_;
    mj_kinematics(&m, d.get());
    double lowest = INFINITY;
    for (const FootSpec& foot : rm.feet_) {
      const Eigen::Matrix3d r = ik::FromMj(d->xmat + 9 * foot.body_id);
      for (const Eigen::Vector3d& corner : foot.corners_body) {
        lowest = std::min(lowest, d->xpos[3 * foot.body_id + 2] + (r * corner).z());
      }
    }
    const int pelvis = rm.target_of_[SmplJoint::kPelvis];
    if (pelvis >= 0) {
      const TargetSpec& t = rm.targets_[pelvis];
      const Eigen::Matrix3d r = ik::FromMj(d->xmat + 9 * t.body_id);
      rm.standing_pelvis_height_ = d->xpos[3 * t.body_id + 2] + (r * t.point).z() - lowest;
    }
    if (!map.initial_pose.root_height) {
      rm.initial_qpos_[rm.robot_.root_qpos_address() + 2] += map.contact.ground_height - lowest;
    }
  }
  return rm;
}

RetargetModel RetargetModel::Load(const std::string& config_path,
                                  const std::vector<std::string>& overrides,
                                  const std::string& robot_mjcf) {
  MappingConfig mapping = LoadMappingConfig(config_path, overrides);
  const std::string mjcf = robot_mjcf.empty() ? mapping.robot_mjcf : robot_mjcf;
  if (mjcf.empty()) {
    throw RetargetError(mapping.source +
                        ": no robot model: the config names none (robot.mjcf); give the MJCF "
                        "file with --robot PATH or --set robot.mjcf=PATH");
  }
  mapping.robot_mjcf = mjcf;
  return Create(RobotModel::Load(mjcf), std::move(mapping));
}

}  // namespace kinema::retarget
