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

// Finds the names a mapping gives in its robot, adding a problem for each one the robot lacks
// (naming the config key and the robot's names that exist).
class NameResolver {
 public:
  NameResolver(const RobotModel& robot, Problems* problems)
      : robot_(robot), m_(robot.model()), problems_(*problems) {}

  // The MuJoCo body id, <= 0 if missing (the world is not a robot body).
  int Body(const std::string& name, const std::string& key) const {
    const int id = mj_name2id(&m_, mjOBJ_BODY, name.c_str());
    if (id <= 0) {
      problems_.Add(key + ": body \"" + name + "\" is not in robot " + robot_.name() +
                    " (bodies: " + Names(m_, mjOBJ_BODY, m_.nbody, m_.name_bodyadr) + ")");
    }
    return id;
  }
  // The index into RobotModel::joints(), -1 if missing.
  int Joint(const std::string& name, const std::string& key) const {
    const int index = robot_.JointIndex(name);
    if (index < 0) {
      problems_.Add(key + ": joint \"" + name + "\" is not a hinge or slide joint of robot " +
                    robot_.name() + " (joints: " + Names(m_, mjOBJ_JOINT, m_.njnt, m_.name_jntadr) +
                    ")");
    }
    return index;
  }
  // The keyframe id, -1 if missing.
  int Keyframe(const std::string& name) const {
    const int id = mj_name2id(&m_, mjOBJ_KEY, name.c_str());
    if (id < 0) {
      problems_.Add("initial_pose.keyframe: robot " + robot_.name() + " has no keyframe \"" + name +
                    "\" (keyframes: " + Names(m_, mjOBJ_KEY, m_.nkey, m_.name_keyadr) + ")");
    }
    return id;
  }

 private:
  const RobotModel& robot_;
  const mjModel& m_;
  Problems& problems_;
};

using JointAngles = std::vector<std::pair<int, double>>;  // index into joints(), rad

// The names of the mapping's poses and feet, found in the robot.
struct PoseNames {
  JointAngles rest_joints, initial_joints;
  int keyframe = -1;
  std::array<int, 2> foot_bodies = {-1, -1};  // MuJoCo body ids, -1 without feet
};

void CheckRootBody(const RobotModel& robot, const std::string& root_body, Problems* problems) {
  if (!root_body.empty() && root_body != robot.root_body()) {
    problems->Add("robot.root_body: \"" + root_body + "\" is not the floating base; robot " +
                  robot.name() + "'s free joint is on \"" + robot.root_body() + "\"");
  }
}

// The mapped bodies in mapping order (rest_rotation still to be measured), and per SMPL joint
// the index of its target (-1 if not mapped).
std::vector<TargetSpec> ResolveTargets(const std::vector<BodyTarget>& targets,
                                       const NameResolver& names,
                                       std::array<int, msgs::kSmplJointCount>* target_of) {
  std::vector<TargetSpec> specs;
  target_of->fill(-1);
  for (const BodyTarget& t : targets) {
    TargetSpec spec;
    spec.smpl_joint = t.smpl_joint;
    spec.body = t.body;
    spec.body_id =
        names.Body(t.body, "targets." + std::string(msgs::kSmplJointNames[t.smpl_joint]) + ".body");
    spec.point = t.position_offset;
    spec.position_weight = t.position_weight;
    spec.orientation_weight = t.orientation_weight;
    (*target_of)[t.smpl_joint] = static_cast<int>(specs.size());
    specs.push_back(spec);
  }
  return specs;
}

JointAngles ResolveJointAngles(const std::map<std::string, double>& angles,
                               const std::string& section, const NameResolver& names) {
  JointAngles joints;
  for (const auto& [name, angle] : angles) {
    const int j = names.Joint(name, section + name);
    if (j >= 0) joints.emplace_back(j, angle);
  }
  return joints;
}

PoseNames ResolvePoseNames(const MappingConfig& map, const NameResolver& names) {
  PoseNames poses;
  poses.rest_joints = ResolveJointAngles(map.rest_pose, "rest_pose.", names);
  poses.initial_joints = ResolveJointAngles(map.initial_pose.joints, "initial_pose.joints.", names);
  if (!map.initial_pose.keyframe.empty())
    poses.keyframe = names.Keyframe(map.initial_pose.keyframe);
  if (!map.feet[0].body.empty()) {
    poses.foot_bodies[0] = names.Body(map.feet[0].body, "feet.left.body");
    poses.foot_bodies[1] = names.Body(map.feet[1].body, "feet.right.body");
  }
  return poses;
}

// Per dof ([nv]): `limit` (RobotJoint::lower or ::upper) of the joints' dofs, `unlimited` for
// the floating base's.
Eigen::VectorXd DofLimits(const RobotModel& robot, double RobotJoint::*limit, double unlimited) {
  Eigen::VectorXd limits = Eigen::VectorXd::Constant(robot.model().nv, unlimited);
  for (const RobotJoint& j : robot.joints()) limits[j.dof_address] = j.*limit;
  return limits;
}

std::vector<bool> RootDofs(const RobotModel& robot) {
  std::vector<bool> is_root(robot.model().nv, false);
  for (int k = 0; k < 6; ++k) is_root[robot.root_dof_address() + k] = true;
  return is_root;
}

std::vector<int> DofQposAddresses(const RobotModel& robot) {
  std::vector<int> qpos(robot.model().nv, -1);
  for (const RobotJoint& j : robot.joints()) qpos[j.dof_address] = j.qpos_address;
  return qpos;
}

void SetJoints(const RobotModel& robot, const JointAngles& joints, Eigen::VectorXd* q) {
  for (const auto& [j, angle] : joints) (*q)[robot.joints()[j].qpos_address] = angle;
}

void ClampJoints(const RobotModel& robot, Eigen::VectorXd* q) {
  for (const RobotJoint& j : robot.joints()) {
    (*q)[j.qpos_address] = std::clamp((*q)[j.qpos_address], j.lower, j.upper);
  }
}

// qpos0 with the rest pose's joints, within the limits.
Eigen::VectorXd RestQpos(const RobotModel& robot, const JointAngles& joints) {
  const mjModel& m = robot.model();
  Eigen::VectorXd q = Eigen::Map<const Eigen::VectorXd>(m.qpos0, m.nq);
  SetJoints(robot, joints, &q);
  ClampJoints(robot, &q);
  return q;
}

// qpos0 or the keyframe, then the root height and the joints given, within the limits and with
// a unit root quaternion.
Eigen::VectorXd InitialQpos(const RobotModel& robot, const InitialPose& pose,
                            const PoseNames& names) {
  const mjModel& m = robot.model();
  Eigen::VectorXd q = Eigen::Map<const Eigen::VectorXd>(m.qpos0, m.nq);
  if (names.keyframe >= 0) {
    q = Eigen::Map<const Eigen::VectorXd>(m.key_qpos + names.keyframe * m.nq, m.nq);
  }
  if (pose.root_height) q[robot.root_qpos_address() + 2] = *pose.root_height;
  SetJoints(robot, names.initial_joints, &q);
  ClampJoints(robot, &q);
  Eigen::Map<Eigen::Vector4d> root_quat(q.data() + robot.root_qpos_address() + 3);
  if (!(root_quat.norm() > 1e-9)) root_quat = Eigen::Vector4d(1, 0, 0, 0);
  root_quat.normalize();
  return q;
}

// With the robot in its rest pose (`d`): each target's rest orientation (times its rotation
// offset), and per SMPL joint the tracked point of its target (world, m; zero if not mapped).
std::array<Eigen::Vector3d, msgs::kSmplJointCount> MeasureRestTargets(
    const mjData& d, const std::vector<BodyTarget>& targets, std::vector<TargetSpec>* specs) {
  std::array<Eigen::Vector3d, msgs::kSmplJointCount> rest_points;
  for (Eigen::Vector3d& p : rest_points) p.setZero();
  for (size_t i = 0; i < specs->size(); ++i) {
    TargetSpec& spec = (*specs)[i];
    const Eigen::Matrix3d r = ik::FromMj(d.xmat + 9 * spec.body_id);
    spec.rest_rotation = r * ik::FromEulerXyz(targets[i].rotation_offset);
    rest_points[spec.smpl_joint] = Eigen::Vector3d(d.xpos + 3 * spec.body_id) + r * spec.point;
  }
  return rest_points;
}

// Per SMPL joint, the nearest strict ancestor that has a target (-1 if none).
std::array<int, msgs::kSmplJointCount> MappedAncestors(
    const std::array<int, msgs::kSmplJointCount>& target_of) {
  std::array<int, msgs::kSmplJointCount> ancestors{};
  for (int j = 0; j < msgs::kSmplJointCount; ++j) {
    int a = msgs::kSmplParents[j];
    while (a >= 0 && target_of[a] < 0) a = msgs::kSmplParents[a];
    ancestors[j] = a;
  }
  return ancestors;
}

// The robot's limb lengths between its mapped rest points, m (0 where a joint is not mapped).
struct LimbLengths {
  double legs = 0.0, arms = 0.0, spine = 0.0;
};

// The mean of the two sides' two-bone chains a -> b -> c.
double MeanChainLength(const std::array<Eigen::Vector3d, msgs::kSmplJointCount>& p, int left_a,
                       int left_b, int left_c, int right_a, int right_b, int right_c) {
  const auto dist = [&](int a, int b) { return (p[a] - p[b]).norm(); };
  return 0.5 * (dist(left_a, left_b) + dist(left_b, left_c) + dist(right_a, right_b) +
                dist(right_b, right_c));
}

LimbLengths MeasureLimbLengths(const std::array<int, msgs::kSmplJointCount>& target_of,
                               const std::array<Eigen::Vector3d, msgs::kSmplJointCount>& p) {
  const auto mapped = [&](std::initializer_list<int> joints) {
    for (int j : joints) {
      if (target_of[j] < 0) return false;
    }
    return true;
  };
  LimbLengths lengths;
  if (mapped({SmplJoint::kLeftHip, SmplJoint::kLeftKnee, SmplJoint::kLeftAnkle,
              SmplJoint::kRightHip, SmplJoint::kRightKnee, SmplJoint::kRightAnkle})) {
    lengths.legs =
        MeanChainLength(p, SmplJoint::kLeftHip, SmplJoint::kLeftKnee, SmplJoint::kLeftAnkle,
                        SmplJoint::kRightHip, SmplJoint::kRightKnee, SmplJoint::kRightAnkle);
  }
  if (mapped({SmplJoint::kLeftShoulder, SmplJoint::kLeftElbow, SmplJoint::kLeftWrist,
              SmplJoint::kRightShoulder, SmplJoint::kRightElbow, SmplJoint::kRightWrist})) {
    lengths.arms =
        MeanChainLength(p, SmplJoint::kLeftShoulder, SmplJoint::kLeftElbow, SmplJoint::kLeftWrist,
                        SmplJoint::kRightShoulder, SmplJoint::kRightElbow, SmplJoint::kRightWrist);
  }
  if (mapped({SmplJoint::kPelvis, SmplJoint::kLeftShoulder, SmplJoint::kRightShoulder})) {
    lengths.spine =
        (p[SmplJoint::kPelvis] - 0.5 * (p[SmplJoint::kLeftShoulder] + p[SmplJoint::kRightShoulder]))
            .norm();
  }
  return lengths;
}

// Without a leg scale the scale is measured, which needs the robot's legs.
void CheckLegScale(const ScaleConfig& scale, double robot_leg_length, Problems* problems) {
  if (!scale.legs && !scale.global && !(robot_leg_length > 1e-3)) {
    problems->Add(
        "scale.legs: auto needs targets for left_hip, left_knee, left_ankle, right_hip, "
        "right_knee and right_ankle at distinct points; give scale.legs or scale.global");
  }
}

// Rows of the stacked residual for the targets: three per position and per orientation.
int TargetRows(const std::vector<TargetSpec>& targets) {
  int rows = 0;
  for (const TargetSpec& t : targets) {
    rows += (t.position_weight > 0 ? 3 : 0) + (t.orientation_weight > 0 ? 3 : 0);
  }
  return rows;
}

// A foot's sole and rest orientation, with the robot in its rest pose (`d`): the sole as
// configured, or with sole_auto the box of the body's collision geoms. `ankle_z` is the rest
// height of the point the foot's ankle height is measured from. False, with a problem added,
// if the sole cannot be measured.
bool MeasureFoot(const mjModel& m, const mjData& d, const FootConfig& fc, const std::string& key,
                 double ankle_z, FootSpec* foot, Problems* problems) {
  double heel = fc.heel_x, toe = fc.toe_x, y = fc.sole_y, half = fc.half_width,
         bottom = fc.bottom_z;
  if (fc.sole_auto) {
    Eigen::Vector3d lo, hi;
    if (!SoleBox(m, d, foot->body_id, &lo, &hi)) {
      problems->Add(key + ": body \"" + fc.body +
                    "\" has no primitive collision geom to measure its sole from; give "
                    "heel_x, toe_x, half_width and bottom_z");
      return false;
    }
    heel = lo.x();
    toe = hi.x();
    y = 0.5 * (lo.y() + hi.y());
    half = 0.5 * (hi.y() - lo.y());
    bottom = lo.z();
  }
  foot->corners_rest = {
      Eigen::Vector3d(heel, y + half, bottom), Eigen::Vector3d(heel, y - half, bottom),
      Eigen::Vector3d(toe, y + half, bottom), Eigen::Vector3d(toe, y - half, bottom)};
  const Eigen::Matrix3d r = ik::FromMj(d.xmat + 9 * foot->body_id);
  foot->rest_rotation = r;
  for (int k = 0; k < 4; ++k) foot->corners_body[k] = r.transpose() * foot->corners_rest[k];
  const double sole_z = d.xpos[3 * foot->body_id + 2] + bottom;
  foot->ankle_height = ankle_z - sole_z;
  return true;
}

// The lowest sole corner of the pose in `d`, world z.
double LowestSoleCorner(const mjData& d, const std::array<FootSpec, 2>& feet) {
  double lowest = INFINITY;
  for (const FootSpec& foot : feet) {
    const Eigen::Matrix3d r = ik::FromMj(d.xmat + 9 * foot.body_id);
    for (const Eigen::Vector3d& corner : foot.corners_body) {
      lowest = std::min(lowest, d.xpos[3 * foot.body_id + 2] + (r * corner).z());
    }
  }
  return lowest;
}

// The world height of a target's tracked point in the pose of `d`, m.
double TrackedPointHeight(const mjData& d, const TargetSpec& t) {
  const Eigen::Matrix3d r = ik::FromMj(d.xmat + 9 * t.body_id);
  return d.xpos[3 * t.body_id + 2] + (r * t.point).z();
}

// The robot's bodies: the root body and every body below it.
std::vector<int> RobotBodies(const RobotModel& robot) {
  const mjModel& m = robot.model();
  std::vector<int> bodies;
  for (int b = 1; b < m.nbody; ++b) {
    int a = b;
    while (a > 0 && a != robot.root_body_id()) a = m.body_parentid[a];
    if (a == robot.root_body_id()) bodies.push_back(b);
  }
  return bodies;
}

}  // namespace

RetargetModel RetargetModel::Create(RobotModel robot, MappingConfig mapping) {
  RetargetModel rm(std::move(robot), std::move(mapping));
  const mjModel& m = rm.robot_.model();
  const MappingConfig& map = rm.mapping_;
  Problems problems;
  const NameResolver names(rm.robot_, &problems);
  CheckRootBody(rm.robot_, map.root_body, &problems);
  rm.targets_ = ResolveTargets(map.targets, names, &rm.target_of_);
  const PoseNames poses = ResolvePoseNames(map, names);
  problems.ThrowIfAny(map.source);

  rm.dof_lower_ = DofLimits(rm.robot_, &RobotJoint::lower, -INFINITY);
  rm.dof_upper_ = DofLimits(rm.robot_, &RobotJoint::upper, INFINITY);
  rm.dof_is_root_ = RootDofs(rm.robot_);
  rm.dof_qpos_ = DofQposAddresses(rm.robot_);
  rm.rest_qpos_ = RestQpos(rm.robot_, poses.rest_joints);
  rm.initial_qpos_ = InitialQpos(rm.robot_, map.initial_pose, poses);

  UniqueMjData d = MakeData(m);
  Eigen::Map<Eigen::VectorXd>(d->qpos, m.nq) = rm.rest_qpos_;
  mj_kinematics(&m, d.get());
  rm.rest_points_ = MeasureRestTargets(*d, map.targets, &rm.targets_);
  rm.mapped_ancestor_ = MappedAncestors(rm.target_of_);
  const LimbLengths lengths = MeasureLimbLengths(rm.target_of_, rm.rest_points_);
  rm.robot_leg_length_ = lengths.legs;
  rm.robot_arm_length_ = lengths.arms;
  rm.robot_spine_length_ = lengths.spine;
  CheckLegScale(map.scale, lengths.legs, &problems);
  const bool with_feet = !map.feet[0].body.empty();
  for (int side = 0; side < 2 && with_feet; ++side) {
    FootSpec& foot = rm.feet_[side];
    foot.body_id = poses.foot_bodies[side];
    const int ankle = side == 0 ? SmplJoint::kLeftAnkle : SmplJoint::kRightAnkle;
    const double ankle_z =
        rm.target_of_[ankle] >= 0 ? rm.rest_points_[ankle].z() : d->xpos[3 * foot.body_id + 2];
    MeasureFoot(m, *d, map.feet[side], side == 0 ? "feet.left" : "feet.right", ankle_z, &foot,
                &problems);
  }
  try {
    rm.self_collision_pairs_ =
        SelfCollisionPairs(m, RobotBodies(rm.robot_),
                           {map.self_collision.min_tree_distance, map.self_collision.exclude});
    if (map.self_collision.enabled) {
      rm.self_collision_ = SelfCollisionGeoms(m, rm.self_collision_pairs_);
    }
  } catch (const std::invalid_argument& e) {
    problems.Add("self_collision.exclude: " + std::string(e.what()) + " of robot " +
                 rm.robot_.name());
  }
  problems.ThrowIfAny(map.source);
  // With feet: four sole corners of three rows each, the feet's separation and their soles' gap;
  // a row per kept self-collision pair.
  rm.max_rows_ = std::max(TargetRows(rm.targets_) + (with_feet ? 2 * 4 * 3 + 2 : 0) +
                              (map.self_collision.enabled ? map.self_collision.max_rows : 0),
                          1);

  // Standing: the initial pose with its lowest sole corner on the ground (unless root_height is
  // given), and its pelvis point above that corner.
  if (with_feet) {
    Eigen::Map<Eigen::VectorXd>(d->qpos, m.nq) = rm.initial_qpos_;
    mj_kinematics(&m, d.get());
    const double lowest = LowestSoleCorner(*d, rm.feet_);
    const int pelvis = rm.target_of_[SmplJoint::kPelvis];
    if (pelvis >= 0) {
      rm.standing_pelvis_height_ = TrackedPointHeight(*d, rm.targets_[pelvis]) - lowest;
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
