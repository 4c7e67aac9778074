#include "retarget/mapping_draft/humanoid_structure.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <functional>
#include <sstream>

#include "msgs/smpl_skeleton.h"
#include "retarget/mapping_draft/geometry.h"

namespace kinema::mapping_draft {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;
using msgs::SmplJoint;
using UniqueData = retarget::UniqueMjData;

constexpr double kDegree = M_PI / 180.0;

std::string BodyName(const mjModel& m, int body) { return m.names + m.name_bodyadr[body]; }
std::string JointName(const mjModel& m, int joint) { return m.names + m.name_jntadr[joint]; }

std::string Fixed(double value, int digits) {
  std::ostringstream out;
  out.setf(std::ios::fixed);
  out.precision(digits);
  out << value;
  return out.str();
}

// The model at qpos0 and the poses the drafter tries, with the tree's bookkeeping.
class Skeleton {
 public:
  Skeleton(const mjModel& m, int root) : m_(m), root_(root), data_(retarget::MakeData(m)) {
    children_.resize(m.nbody);
    for (int b = 1; b < m.nbody; ++b) children_[m.body_parentid[b]].push_back(b);
    qpos0_ = Eigen::Map<const Eigen::VectorXd>(m.qpos0, m.nq);
    SetPose(qpos0_);
  }

  const mjData& d() const { return *data_; }
  const Eigen::VectorXd& qpos0() const { return qpos0_; }

  void SetPose(const Eigen::VectorXd& qpos) {
    Eigen::Map<Eigen::VectorXd>(data_->qpos, m_.nq) = qpos;
    mj_kinematics(&m_, data_.get());
  }

  bool IsBelow(int body, int ancestor) const {
    for (int b = body; b > 0; b = m_.body_parentid[b]) {
      if (b == ancestor) return true;
    }
    return false;
  }
  // Bodies from the root (exclusive) down to `body` (inclusive).
  std::vector<int> PathFromRoot(int body) const {
    std::vector<int> path;
    for (int b = body; b != root_ && b > 0; b = m_.body_parentid[b]) path.push_back(b);
    std::reverse(path.begin(), path.end());
    return path;
  }
  int CommonAncestor(int a, int b) const {
    while (!IsBelow(b, a)) a = m_.body_parentid[a];
    return a;
  }
  // Leaf bodies of the root's subtree.
  std::vector<int> Leaves() const {
    std::vector<int> leaves;
    for (int b = 1; b < m_.nbody; ++b) {
      if (b != root_ && IsBelow(b, root_) && children_[b].empty()) leaves.push_back(b);
    }
    return leaves;
  }
  // Hinge joints of the bodies in `path`, in order.
  std::vector<int> Hinges(const std::vector<int>& path) const {
    std::vector<int> hinges;
    for (int b : path) {
      for (int j = m_.body_jntadr[b]; j >= 0 && j < m_.body_jntadr[b] + m_.body_jntnum[b]; ++j) {
        if (m_.jnt_type[j] == mjJNT_HINGE) hinges.push_back(j);
      }
    }
    return hinges;
  }

  Vector3d Position(int body) const { return Vector3d(data_->xpos + 3 * body); }
  Matrix3d Rotation(int body) const { return RowMajor(data_->xmat + 9 * body); }
  Vector3d Anchor(int joint) const { return Vector3d(data_->xanchor + 3 * joint); }
  Vector3d Axis(int joint) const { return Vector3d(data_->xaxis + 3 * joint); }
  Vector3d World(const BodyPoint& p) const {
    return Position(p.body) + Rotation(p.body) * p.offset;
  }
  BodyPoint PointOn(int body, const Vector3d& world) const {
    return {body, Rotation(body).transpose() * (world - Position(body))};
  }
  // The lateral axis of the floating base: +y, the left.
  Vector3d Left() const { return Rotation(root_).col(1); }
  double Lateral(const Vector3d& p) const { return (p - Position(root_)).dot(Left()); }

 private:
  const mjModel& m_;
  int root_;
  retarget::UniqueMjData data_;
  std::vector<std::vector<int>> children_;
  Eigen::VectorXd qpos0_;
};

// The joint's range (rad), or +-pi for an unlimited hinge.
std::pair<double, double> Range(const mjModel& m, int joint) {
  if (m.jnt_limited[joint]) return {m.jnt_range[2 * joint], m.jnt_range[2 * joint + 1]};
  return {-M_PI, M_PI};
}

// The value of joint `joint` in [lower, upper] (and within its range) minimising cost(q) with
// the other joints of `q` held: a 1-degree grid, then refined to a tenth of a degree. Of equal
// costs, the value nearest the joint's value in `q`.
double Minimise(const mjModel& m, int joint, Eigen::VectorXd q, double lower, double upper,
                const std::function<double(const Eigen::VectorXd&)>& cost) {
  const auto [lo, hi] = Range(m, joint);
  lower = std::max(lower, lo);
  upper = std::min(upper, hi);
  const int a = m.jnt_qposadr[joint];
  const double start = std::clamp(q[a], lower, upper);
  double best = start, best_cost = INFINITY;
  for (double step : {kDegree, 0.1 * kDegree}) {
    const double from = step == kDegree ? lower : std::max(lower, best - kDegree);
    const double to = step == kDegree ? upper : std::min(upper, best + kDegree);
    for (double v = from; v <= to + 1e-12; v += step) {
      q[a] = v;
      const double c = cost(q);
      const bool tie = std::abs(c - best_cost) <= 1e-9;
      if ((c < best_cost && !tie) || (tie && std::abs(v - start) < std::abs(best - start))) {
        best_cost = std::min(c, best_cost);
        best = v;
      }
    }
  }
  return best;
}

double AngleBetween(const Vector3d& a, const Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

// The angle between two segments of a limb seen along a joint's axis (how far the joint has
// them from a straight line), rad.
double BendAbout(const Vector3d& axis, const Vector3d& a, const Vector3d& b) {
  const Vector3d n = axis.normalized();
  return AngleBetween(a - a.dot(n) * n, b - b.dot(n) * n);
}

// The point nearest (least squares) to the lines of the given hinges' axes, pulled gently
// towards `fallback` (so one axis, or parallel ones, give their point nearest it).
Vector3d AxesMeet(const Skeleton& s, const std::vector<int>& hinges, const Vector3d& fallback) {
  constexpr double kPull = 1e-3;
  Matrix3d a = kPull * Matrix3d::Identity();
  Vector3d b = kPull * fallback;
  for (int j : hinges) {
    const Vector3d axis = s.Axis(j).normalized();
    const Matrix3d p = Matrix3d::Identity() - axis * axis.transpose();
    a += p;
    b += p * s.Anchor(j);
  }
  return a.ldlt().solve(b);
}

// The hinge of `hinges` that flexes a limb running from `start` to `end`: in its middle, its
// axis nearest the perpendicular to the limb and to the forward direction. -1 if none is.
int FlexionJoint(const Skeleton& s, const std::vector<int>& hinges, const Vector3d& start,
                 const Vector3d& end, double* alignment) {
  const Vector3d limb = end - start;
  const Vector3d normal = limb.cross(Vector3d::UnitX()).normalized();
  int best = -1;
  double best_score = -INFINITY;
  for (int j : hinges) {
    const double t = (s.Anchor(j) - start).dot(limb) / limb.squaredNorm();
    const double align = std::abs(s.Axis(j).normalized().dot(normal));
    if (t < 0.2 || t > 0.8 || align < 0.7) continue;
    const double score = align - std::abs(t - 0.5);
    if (score > best_score) {
      best_score = score;
      best = j;
      *alignment = align;
    }
  }
  return best;
}

// Of `hinges`, the one whose axis is nearest parallel to `axis` (at least 45 degrees), -1 if
// none.
int ParallelHinge(const Skeleton& s, const std::vector<int>& hinges, const Vector3d& axis) {
  int best = -1;
  double best_dot = std::cos(45 * kDegree);
  for (int j : hinges) {
    const double dot = std::abs(s.Axis(j).normalized().dot(axis.normalized()));
    if (dot > best_dot) {
      best_dot = dot;
      best = j;
    }
  }
  return best;
}

// Everything FindHumanoidStructure does, step by step, on one model.
class Finder {
 public:
  Finder(const retarget::RobotModel& robot, std::string source, const DraftOptions& options)
      : m_(robot.model()),
        s_(robot.model(), robot.root_body_id()),
        source_(std::move(source)),
        options_(options) {
    h_.root = robot.root_body_id();
  }

  HumanoidStructure Find() {
    FindLegs();
    for (int side = 0; side < 2; ++side) FindLegJoints(side);
    FindArms();
    for (int side = 0; side < 2; ++side) FindArmJoints(side);
    FindSpineAndHead();
    CheckForward();
    FindRestPose();
    FindInitialPose();
    MeasureStanding();
    FindDrives();
    return h_;
  }

 private:
  [[noreturn]] void Fail(const std::string& what) const {
    throw DraftError(source_ + ": not a humanoid the drafter can map: " + what);
  }
  void Unsure(const std::string& file, const std::string& key, const std::string& message) {
    h_.unsure.push_back({file, key, message});
  }
  static const char* Side(int side) { return side == 0 ? "left" : "right"; }

  // The lowest point of a chain's collision geometry (world z), or of its body origins.
  double LowestPoint(const std::vector<int>& path) const {
    double lowest = INFINITY;
    for (int b : path) {
      lowest = std::min(lowest, s_.Position(b).z());
      const double extent = BodyExtent(m_, s_.d(), b, -Vector3d::UnitZ());
      if (std::isfinite(extent)) lowest = std::min(lowest, -extent);
    }
    return lowest;
  }

  // Legs: the chain ending lowest on each side of the sagittal plane.
  void FindLegs() {
    const std::vector<int> leaves = s_.Leaves();
    std::array<int, 2> foot_leaf = {-1, -1};
    std::array<double, 2> lowest = {INFINITY, INFINITY};
    for (int leaf : leaves) {
      const double lateral = s_.Lateral(s_.Position(leaf));
      if (std::abs(lateral) < 1e-4) continue;
      const int side = lateral > 0 ? 0 : 1;
      const double z = LowestPoint(s_.PathFromRoot(leaf));
      if (z < lowest[side]) {
        lowest[side] = z;
        foot_leaf[side] = leaf;
      }
    }
    if (leaves.size() < 4 || foot_leaf[0] < 0 || foot_leaf[1] < 0) {
      Fail("its floating base \"" + BodyName(m_, h_.root) + "\" has " +
           std::to_string(leaves.size()) +
           " limb ends (leaf bodies) below it; a humanoid needs two legs and two arms, on both "
           "sides of it");
    }
    const double root_z = s_.Position(h_.root).z();
    if (!(std::max(lowest[0], lowest[1]) < root_z - 0.1)) {
      Fail("no two limbs reach down from the floating base \"" + BodyName(m_, h_.root) +
           "\" (legs end below it)");
    }
    const int split = s_.CommonAncestor(foot_leaf[0], foot_leaf[1]);
    for (int side = 0; side < 2; ++side) {
      std::vector<int> path = s_.PathFromRoot(foot_leaf[side]);
      const auto first = std::find_if(path.begin(), path.end(),
                                      [&](int b) { return m_.body_parentid[b] == split; });
      h_.legs[side].bodies.assign(first, path.end());
    }
  }

  // The knee, the hip and ankle points, the foot and its sole of one leg.
  void FindLegJoints(int side) {
    LegStructure& leg = h_.legs[side];
    const std::string name = std::string(Side(side)) + " leg";
    leg.foot = FootBody(leg);
    const auto foot_at = std::find(leg.bodies.begin(), leg.bodies.end(), leg.foot);
    if (foot_at + 1 != leg.bodies.end()) leg.toe_body = *(foot_at + 1);
    const std::vector<int> to_foot(leg.bodies.begin(), foot_at + 1);
    const std::vector<int> hinges = s_.Hinges(to_foot);
    if (hinges.size() < 2) Fail("the " + name + " has fewer than two hinge joints");
    const Vector3d start = s_.Anchor(hinges.front());
    const Vector3d ankle = s_.Anchor(hinges.back());
    double alignment = 0.0;
    leg.knee_joint = FlexionJoint(s_, hinges, start, ankle, &alignment);
    if (leg.knee_joint < 0) {
      Fail("no hinge half-way down the " + name +
           " has its axis across the leg and the forward direction (a knee)");
    }
    const std::string key = std::string("targets.") + Side(side) + "_knee";
    if (alignment < 0.95) {
      Unsure("retarget.yaml", key,
             "the knee's axis is " + Fixed(std::acos(alignment) / kDegree, 0) +
                 " degrees off the leg's sideways axis; check that joint " +
                 JointName(m_, leg.knee_joint) + " is the knee");
    }
    const int knee_body = m_.jnt_bodyid[leg.knee_joint];
    std::vector<int> above, below;
    for (int j : hinges) {
      if (j != leg.knee_joint)
        (s_.IsBelow(m_.jnt_bodyid[j], knee_body) ? below : above).push_back(j);
    }
    leg.hip_flexion_joint = ParallelHinge(s_, above, s_.Axis(leg.knee_joint));
    leg.ankle_flexion_joint = ParallelHinge(s_, below, s_.Axis(leg.knee_joint));
    leg.hip = JointCentre(above, start, knee_body);
    leg.knee = s_.PointOn(knee_body, s_.Anchor(leg.knee_joint));
    leg.ankle = s_.PointOn(leg.foot, ankle);
    leg.length = (s_.World(leg.knee) - s_.World(leg.hip)).norm() +
                 (s_.World(leg.ankle) - s_.World(leg.knee)).norm();
    MeasureSole(side);
    if (leg.toe_body >= 0) {
      const std::vector<int> toe_hinges = s_.Hinges({leg.toe_body});
      leg.toe = s_.PointOn(leg.toe_body, toe_hinges.empty() ? s_.Position(leg.toe_body)
                                                            : s_.Anchor(toe_hinges.front()));
    } else {
      // The ball of the foot: a fifth of the sole's length behind its front, a quarter of the
      // way up from the sole to the ankle.
      const Sole& sole = leg.sole;
      const double ankle_z = (ankle - s_.Position(leg.foot)).z();
      const Vector3d rest(sole.toe_x - 0.2 * (sole.toe_x - sole.heel_x), sole.sole_y,
                          sole.bottom_z + 0.25 * (ankle_z - sole.bottom_z));
      leg.toe = {leg.foot, s_.Rotation(leg.foot).transpose() * rest};
    }
  }

  // The body of the leg that stands on the ground: of those whose collision geometry reaches
  // within 2 cm of the leg's lowest point, the one with the longest footprint.
  int FootBody(const LegStructure& leg) const {
    const double lowest = LowestPoint(leg.bodies);
    int foot = -1;
    double longest = -INFINITY;
    for (int b : leg.bodies) {
      const double bottom = -BodyExtent(m_, s_.d(), b, -Vector3d::UnitZ());
      if (!std::isfinite(bottom) || bottom > lowest + 0.02) continue;
      const double length = BodyExtent(m_, s_.d(), b, Vector3d::UnitX()) +
                            BodyExtent(m_, s_.d(), b, -Vector3d::UnitX());
      if (length > longest + 1e-3) {
        longest = length;
        foot = b;
      }
    }
    if (foot < 0) {
      throw DraftError(source_ + ": the leg ending in body \"" + BodyName(m_, leg.bodies.back()) +
                       "\" has no collision geometry to stand on");
    }
    return foot;
  }

  // The sole: the rectangle round the foot's lowest geometry points (within 5 mm of the
  // lowest), world axes, relative to the foot's origin.
  void MeasureSole(int side) {
    LegStructure& leg = h_.legs[side];
    const std::vector<Vector3d> points = SolePoints(m_, s_.d(), leg.foot, 0.005);
    const Vector3d origin = s_.Position(leg.foot);
    Vector3d lo = Vector3d::Constant(INFINITY), hi = Vector3d::Constant(-INFINITY);
    for (const Vector3d& p : points) {
      lo = lo.cwiseMin(p - origin);
      hi = hi.cwiseMax(p - origin);
    }
    Sole& sole = leg.sole;
    sole.heel_x = lo.x();
    sole.toe_x = hi.x();
    sole.sole_y = 0.5 * (lo.y() + hi.y());
    sole.half_width = 0.5 * (hi.y() - lo.y());
    sole.bottom_z = lo.z();
    if (sole.half_width < 0.01) {
      // A foot standing on one line of points: its width is the geometry's.
      const double left = BodyExtent(m_, s_.d(), leg.foot, s_.Left()) - origin.dot(s_.Left());
      const double right = BodyExtent(m_, s_.d(), leg.foot, -s_.Left()) + origin.dot(s_.Left());
      sole.half_width = std::max(0.01, 0.5 * (left + right));
      Unsure("retarget.yaml", std::string("feet.") + Side(side),
             "the foot stands on a line of points: its sole's width is that of the whole foot; "
             "check half_width");
    }
  }

  // Arms: on each side, the chain of the upper body reaching furthest out sideways.
  void FindArms() {
    const double feet_apart = std::abs(s_.Lateral(s_.Position(h_.legs[0].foot)) -
                                       s_.Lateral(s_.Position(h_.legs[1].foot)));
    side_threshold_ = 0.25 * feet_apart;
    std::array<int, 2> first_body = {-1, -1}, hand = {-1, -1};
    for (int side = 0; side < 2; ++side) {
      const double sign = side == 0 ? 1.0 : -1.0;
      std::map<int, std::vector<int>> groups;  // first body out to the side -> its leaves
      for (int leaf : s_.Leaves()) {
        if (s_.IsBelow(leaf, h_.legs[0].bodies.front()) ||
            s_.IsBelow(leaf, h_.legs[1].bodies.front())) {
          continue;
        }
        for (int b : s_.PathFromRoot(leaf)) {
          if (sign * s_.Lateral(s_.Position(b)) > side_threshold_) {
            groups[b].push_back(leaf);
            break;
          }
        }
      }
      double reach = -INFINITY;
      for (const auto& [body, leaves] : groups) {
        for (int leaf : leaves) {
          const double r = (s_.Position(leaf) - s_.Position(body)).norm();
          if (r > reach) {
            reach = r;
            first_body[side] = body;
          }
        }
      }
      if (first_body[side] < 0) {
        Fail(std::string("no limb of the upper body reaches out to the ") + Side(side) +
             " (an arm)");
      }
      const std::vector<int>& leaves = groups[first_body[side]];
      hand[side] = leaves.front();
      for (int leaf : leaves) hand[side] = s_.CommonAncestor(hand[side], leaf);
    }
    h_.chest = s_.CommonAncestor(m_.body_parentid[first_body[0]], m_.body_parentid[first_body[1]]);
    for (int side = 0; side < 2; ++side) {
      std::vector<int> path = s_.PathFromRoot(hand[side]);
      const auto first = std::find_if(path.begin(), path.end(),
                                      [&](int b) { return m_.body_parentid[b] == h_.chest; });
      h_.arms[side].bodies.assign(first, path.end());
      h_.arms[side].hand = hand[side];
    }
  }

  // The elbow and the shoulder and wrist points of one arm.
  void FindArmJoints(int side) {
    ArmStructure& arm = h_.arms[side];
    const std::string name = std::string(Side(side)) + " arm";
    const std::vector<int> hinges = s_.Hinges(arm.bodies);
    if (hinges.size() < 2) Fail("the " + name + " has fewer than two hinge joints");
    const Vector3d start = s_.Anchor(hinges.front());
    const Vector3d end = ArmEnd(arm.hand, start);
    double alignment = 0.0;
    arm.elbow_joint = FlexionJoint(s_, hinges, start, end, &alignment);
    if (arm.elbow_joint < 0) {
      Fail("no hinge half-way along the " + name +
           " has its axis across the arm and the forward direction (an elbow)");
    }
    const std::string side_name = Side(side);
    if (alignment < 0.95) {
      Unsure("retarget.yaml", "targets." + side_name + "_elbow",
             "the elbow's axis is " + Fixed(std::acos(alignment) / kDegree, 0) +
                 " degrees off the arm's sideways axis; check that joint " +
                 JointName(m_, arm.elbow_joint) + " is the elbow");
    }
    const int elbow_body = m_.jnt_bodyid[arm.elbow_joint];
    std::vector<int> above;
    for (int j : hinges) {
      if (!s_.IsBelow(m_.jnt_bodyid[j], elbow_body)) above.push_back(j);
    }
    arm.shoulder = JointCentre(above, start, elbow_body);
    arm.elbow = s_.PointOn(elbow_body, s_.Anchor(arm.elbow_joint));
    if (arm.hand != elbow_body) {
      const std::vector<int> hand_hinges = s_.Hinges({arm.hand});
      arm.wrist = s_.PointOn(
          arm.hand, hand_hinges.empty() ? s_.Position(arm.hand) : s_.Anchor(hand_hinges.front()));
      return;
    }
    // No body beyond the forearm: the wrist is the end of the forearm's geometry.
    const Vector3d elbow = s_.Anchor(arm.elbow_joint);
    const Vector3d direction = (end - elbow).normalized();
    Vector3d wrist;
    if (!(DistalPoint(m_, s_.d(), elbow_body, direction, &wrist))) {
      Fail("the " + name + " ends at its elbow (body \"" + BodyName(m_, elbow_body) +
           "\") with no geometry to place a wrist on");
    }
    arm.wrist = s_.PointOn(elbow_body, wrist);
    Unsure("retarget.yaml", "targets." + side_name + "_wrist",
           "the robot has no wrist body; check that this point of " + BodyName(m_, elbow_body) +
               " lies where the hand begins");
  }

  // A hip or a shoulder: where the axes of `hinges` (the joints above the knee or elbow) meet,
  // on the body above `limb_body` whose origin is nearest that point (of bodies within a
  // centimetre of each other, the lowest in the chain: the one all those joints turn). Axes
  // that nearly meet put the point between them, so an origin within 3 cm, where the model
  // puts a joint, is taken instead.
  BodyPoint JointCentre(const std::vector<int>& hinges, const Vector3d& first_anchor,
                        int limb_body) const {
    const Vector3d centre = AxesMeet(s_, hinges, first_anchor);
    const int top = hinges.empty() ? m_.body_parentid[limb_body] : m_.jnt_bodyid[hinges.front()];
    int best = m_.body_parentid[limb_body];
    double best_distance = (s_.Position(best) - centre).norm();
    for (int b = best; b > 0; b = m_.body_parentid[b]) {
      const double distance = (s_.Position(b) - centre).norm();
      if (distance < best_distance - 0.01) {
        best = b;
        best_distance = distance;
      }
      if (b == top) break;
    }
    if (best_distance < 0.03) return {best, Vector3d::Zero()};
    return s_.PointOn(best, centre);
  }

  // The far end of an arm: the hand body's origin or the centre of one of its collision geoms,
  // whichever is furthest from the shoulder.
  Vector3d ArmEnd(int hand, const Vector3d& shoulder) const {
    Vector3d end = s_.Position(hand);
    for (int g = m_.body_geomadr[hand]; g >= 0 && g < m_.body_geomadr[hand] + m_.body_geomnum[hand];
         ++g) {
      if (!IsCollisionGeom(m_, g)) continue;
      const Vector3d c(s_.d().geom_xpos + 3 * g);
      if ((c - shoulder).norm() > (end - shoulder).norm()) end = c;
    }
    return end;
  }

  // The pelvis point (at SMPL's height above the hips), spine3 near the top of the chest, the
  // head.
  void FindSpineAndHead() {
    // SMPL's pelvis joint above its hips, per metre of leg (hip -> knee -> ankle).
    const auto offset = [](int j) {
      return Vector3d(msgs::kSmplRestOffsets[j][0], msgs::kSmplRestOffsets[j][1],
                      msgs::kSmplRestOffsets[j][2]);
    };
    const double smpl_leg =
        0.5 * (offset(SmplJoint::kLeftKnee).norm() + offset(SmplJoint::kLeftAnkle).norm() +
               offset(SmplJoint::kRightKnee).norm() + offset(SmplJoint::kRightAnkle).norm());
    const double smpl_pelvis_up =
        -0.5 * (offset(SmplJoint::kLeftHip).y() + offset(SmplJoint::kRightHip).y());
    const Vector3d hips = 0.5 * (s_.World(h_.legs[0].hip) + s_.World(h_.legs[1].hip));
    const double leg = 0.5 * (h_.legs[0].length + h_.legs[1].length);
    Vector3d pelvis = s_.Position(h_.root);
    pelvis.z() = hips.z() + smpl_pelvis_up / smpl_leg * leg;
    h_.pelvis = s_.PointOn(h_.root, pelvis);

    const Vector3d shoulders =
        0.5 * (s_.World(h_.arms[0].shoulder) + s_.World(h_.arms[1].shoulder));
    Vector3d spine3 = s_.Position(h_.chest);
    spine3.z() = pelvis.z() + 0.8 * (shoulders.z() - pelvis.z());
    h_.spine3 = s_.PointOn(h_.chest, spine3);

    // A head body: the highest geometry of a chain rising from the chest in the middle.
    double top = -INFINITY;
    for (int leaf : s_.Leaves()) {
      if (!s_.IsBelow(leaf, h_.chest) || leaf == h_.chest) continue;
      if (s_.IsBelow(leaf, h_.arms[0].bodies.front()) ||
          s_.IsBelow(leaf, h_.arms[1].bodies.front())) {
        continue;
      }
      for (int b = leaf; b != h_.chest; b = m_.body_parentid[b]) {
        const double t = BodyExtent(m_, s_.d(), b, Vector3d::UnitZ());
        if (std::isfinite(t) && t > top && std::abs(s_.Lateral(s_.Position(b))) < side_threshold_) {
          top = t;
          h_.head = b;
        }
      }
    }
    if (h_.head >= 0 && !(top > shoulders.z() + 0.05)) h_.head = -1;
    const int head_body = h_.head >= 0 ? h_.head : h_.chest;
    for (int b = head_body; b != h_.chest && b > 0; b = m_.body_parentid[b]) {
      if (m_.body_jntnum[b] > 0) h_.neck_joint = true;
    }
    // The head point: the horizontal centre of the highest geom, four tenths of the way down
    // from its top to the shoulders.
    int highest = -1;
    double highest_top = -INFINITY;
    for (bool collision : {true, false}) {
      if (highest >= 0) break;
      for (int g = m_.body_geomadr[head_body];
           g >= 0 && g < m_.body_geomadr[head_body] + m_.body_geomnum[head_body]; ++g) {
        if (collision && !IsCollisionGeom(m_, g)) continue;
        const double t = GeomExtent(m_, s_.d(), g, Vector3d::UnitZ());
        if (std::isfinite(t) && t > highest_top) {
          highest_top = t;
          highest = g;
        }
      }
    }
    if (highest < 0 || !(highest_top > shoulders.z() + 0.05)) {
      Unsure("retarget.yaml", "targets.head",
             "nothing rises above the shoulders: the head is not mapped; add a target if the "
             "robot has a head");
      h_.head_point.body = -1;
      return;
    }
    const auto middle = [&](const Vector3d& axis) {
      return 0.5 * (GeomExtent(m_, s_.d(), highest, axis) - GeomExtent(m_, s_.d(), highest, -axis));
    };
    const Vector3d head(middle(Vector3d::UnitX()), middle(Vector3d::UnitY()),
                        highest_top - 0.4 * (highest_top - shoulders.z()));
    h_.head_point = s_.PointOn(head_body, head);
    if (h_.head < 0) {
      Unsure("retarget.yaml", "targets.head",
             "the robot has no head body; check that this point of " + BodyName(m_, h_.chest) +
                 " lies inside its head");
    }
  }

  // Forward is +x: the feet must point that way.
  void CheckForward() {
    for (int side = 0; side < 2; ++side) {
      const Sole& sole = h_.legs[side].sole;
      const double ankle_x = (s_.World(h_.legs[side].ankle) - s_.Position(h_.legs[side].foot)).x();
      const bool ahead = sole.toe_x - ankle_x > ankle_x - sole.heel_x;
      const bool long_in_x = sole.toe_x - sole.heel_x > 2.0 * sole.half_width;
      if (!ahead || !long_in_x) {
        Unsure("retarget.yaml", std::string("feet.") + Side(side),
               "the foot does not reach further ahead (+x) of its ankle than behind it; the "
               "retargeter needs a robot facing +x in its zero pose: check the model's heading");
      }
    }
  }

  // The sole level: the ankle's flexion joint turning the foot back to its qpos0 orientation.
  void LevelFoot(const LegStructure& leg, const Matrix3d& level, Eigen::VectorXd* q) {
    if (leg.ankle_flexion_joint < 0) return;
    (*q)[m_.jnt_qposadr[leg.ankle_flexion_joint]] =
        Minimise(m_, leg.ankle_flexion_joint, *q, -M_PI, M_PI, [&](const Eigen::VectorXd& v) {
          s_.SetPose(v);
          return AngleBetween(s_.Rotation(leg.foot).col(2), level.col(2)) +
                 AngleBetween(s_.Rotation(leg.foot).col(0), level.col(0));
        });
  }

  // The rest pose: SMPL's T-pose. Its legs slope back (the ankles behind the hips), its arms
  // stretch out sideways, straight.
  void FindRestPose() {
    Eigen::VectorXd q = s_.qpos0();
    const auto offset = [](int j) {
      return Vector3d(msgs::kSmplRestOffsets[j][0], msgs::kSmplRestOffsets[j][1],
                      msgs::kSmplRestOffsets[j][2]);
    };
    // SMPL axes: y up, z forward.
    const Vector3d smpl_leg = offset(SmplJoint::kLeftKnee) + offset(SmplJoint::kLeftAnkle) +
                              offset(SmplJoint::kRightKnee) + offset(SmplJoint::kRightAnkle);
    const double slope = std::atan2(-smpl_leg.z(), -smpl_leg.y());
    for (const LegStructure& leg : h_.legs) {
      if (leg.hip_flexion_joint < 0) continue;
      s_.SetPose(q);
      const Matrix3d level = s_.Rotation(leg.foot);
      const int hip = leg.hip_flexion_joint;
      q[m_.jnt_qposadr[hip]] =
          Minimise(m_, hip, q, -M_PI / 4, M_PI / 4, [&](const Eigen::VectorXd& v) {
            s_.SetPose(v);
            const Vector3d thigh_to_ankle = s_.World(leg.ankle) - s_.World(leg.hip);
            return std::abs(std::atan2(-thigh_to_ankle.x(), -thigh_to_ankle.z()) - slope);
          });
      LevelFoot(leg, level, &q);
    }
    for (int side = 0; side < 2; ++side) StraightenArm(side, &q);
    for (int j = 0; j < m_.njnt; ++j) {
      if (m_.jnt_type[j] != mjJNT_HINGE) continue;
      const int a = m_.jnt_qposadr[j];
      const double rounded = std::round(q[a] / kDegree) * kDegree;
      if (std::abs(rounded - s_.qpos0()[a]) > 1e-9) h_.rest_pose[j] = rounded;
    }
    s_.SetPose(s_.qpos0());
  }

  // One arm out to its side: first the upper arm (by the shoulder's joints, one or two of them,
  // whichever brings it nearest), then the forearm (by the elbow).
  void StraightenArm(int side, Eigen::VectorXd* q) {
    const ArmStructure& arm = h_.arms[side];
    const Vector3d out = (side == 0 ? 1.0 : -1.0) * s_.Left();
    const int elbow_body = m_.jnt_bodyid[arm.elbow_joint];
    std::vector<int> shoulder_joints;
    for (int j : s_.Hinges(arm.bodies)) {
      if (!s_.IsBelow(m_.jnt_bodyid[j], elbow_body)) shoulder_joints.push_back(j);
    }
    const auto upper_cost = [&](const Eigen::VectorXd& v) {
      s_.SetPose(v);
      return AngleBetween(s_.World(arm.elbow) - s_.World(arm.shoulder), out);
    };
    const auto fore_cost = [&](const Eigen::VectorXd& v) {
      s_.SetPose(v);
      return AngleBetween(s_.World(arm.wrist) - s_.World(arm.elbow), out);
    };
    // A joint is used when it brings the segment round by more than this; a second shoulder
    // joint only for an arm one joint cannot bring out (not to take out a few degrees of a
    // forearm set off the upper arm's line).
    constexpr double kWorthIt = 2 * kDegree, kSecondJointWorthIt = 10 * kDegree;
    for (int round = 0; round < 2; ++round) {
      const double now = upper_cost(*q);
      int best_joint = -1;
      double best_value = 0.0, best_cost = now - (round == 0 ? kWorthIt : kSecondJointWorthIt);
      for (int j : shoulder_joints) {
        const double v = Minimise(m_, j, *q, -M_PI, M_PI, upper_cost);
        Eigen::VectorXd trial = *q;
        trial[m_.jnt_qposadr[j]] = v;
        const double c = upper_cost(trial);
        if (c < best_cost) {
          best_cost = c;
          best_joint = j;
          best_value = v;
        }
      }
      if (best_joint < 0) break;
      (*q)[m_.jnt_qposadr[best_joint]] = best_value;
    }
    const double before = fore_cost(*q);
    const double v = Minimise(m_, arm.elbow_joint, *q, -M_PI, M_PI, fore_cost);
    Eigen::VectorXd trial = *q;
    trial[m_.jnt_qposadr[arm.elbow_joint]] = v;
    if (fore_cost(trial) < before - kWorthIt) *q = trial;
    const double upper_off = upper_cost(*q) / kDegree, fore_off = fore_cost(*q) / kDegree;
    if (upper_off > 10 || fore_off > 10) {
      Unsure("retarget.yaml", "rest_pose",
             std::string("the ") + Side(side) + " arm comes out sideways only to within " +
                 Fixed(std::max(upper_off, fore_off), 0) +
                 " degrees in the joint limits; check the rest pose is SMPL's T-pose");
    }
  }

  // The initial pose: the first keyframe (or qpos0), knees bent where they are straight, and
  // without a keyframe the elbows bent a little where the zero pose has them at right angles.
  void FindInitialPose() {
    Eigen::VectorXd q = s_.qpos0();
    if (m_.nkey > 0) {
      q = Eigen::Map<const Eigen::VectorXd>(m_.key_qpos, m_.nq);
      h_.keyframe = m_.names + m_.name_keyadr[0];
      if (h_.keyframe.empty()) h_.keyframe = "0";
    }
    for (const LegStructure& leg : h_.legs) {
      s_.SetPose(q);
      const Vector3d hip = s_.World(leg.hip), knee = s_.World(leg.knee),
                     ankle = s_.World(leg.ankle);
      if (BendAbout(s_.Axis(leg.knee_joint), knee - hip, ankle - knee) > 10 * kDegree) continue;
      const Matrix3d level = s_.Rotation(leg.foot);
      const Vector3d under = ankle - hip;
      const int a = m_.jnt_qposadr[leg.knee_joint];
      const double bend = options_.knee_bend_deg * kDegree;
      // The knee bends the way that takes the ankle back.
      Eigen::VectorXd plus = q, minus = q;
      const auto [lo, hi] = Range(m_, leg.knee_joint);
      plus[a] = std::clamp(q[a] + bend, lo, hi);
      minus[a] = std::clamp(q[a] - bend, lo, hi);
      s_.SetPose(plus);
      const double back_plus = -(s_.World(leg.ankle) - s_.World(leg.knee)).dot(Vector3d::UnitX());
      s_.SetPose(minus);
      const double back_minus = -(s_.World(leg.ankle) - s_.World(leg.knee)).dot(Vector3d::UnitX());
      q = back_plus >= back_minus ? plus : minus;
      if (leg.hip_flexion_joint >= 0) {
        q[m_.jnt_qposadr[leg.hip_flexion_joint]] = Minimise(
            m_, leg.hip_flexion_joint, q, -M_PI / 2, M_PI / 2, [&](const Eigen::VectorXd& v) {
              s_.SetPose(v);
              return std::abs((s_.World(leg.ankle) - s_.World(leg.hip) - under).x());
            });
      }
      LevelFoot(leg, level, &q);
      h_.bent_knees = true;
    }
    if (m_.nkey == 0) {
      for (const ArmStructure& arm : h_.arms) {
        s_.SetPose(q);
        const Vector3d upper = s_.World(arm.elbow) - s_.World(arm.shoulder);
        const Vector3d fore = s_.World(arm.wrist) - s_.World(arm.elbow);
        if (BendAbout(s_.Axis(arm.elbow_joint), upper, fore) < 45 * kDegree) continue;
        const auto bent = [&](const Eigen::VectorXd& v) {
          s_.SetPose(v);
          return BendAbout(s_.Axis(arm.elbow_joint), s_.World(arm.elbow) - s_.World(arm.shoulder),
                           s_.World(arm.wrist) - s_.World(arm.elbow));
        };
        const int a = m_.jnt_qposadr[arm.elbow_joint];
        const double straight = Minimise(m_, arm.elbow_joint, q, -M_PI, M_PI, bent);
        // Back from straight by the bend, the way that takes the hand forward.
        constexpr double kElbowBend = 17 * kDegree;
        const auto [lo, hi] = Range(m_, arm.elbow_joint);
        Eigen::VectorXd plus = q, minus = q;
        plus[a] = std::clamp(straight + kElbowBend, lo, hi);
        minus[a] = std::clamp(straight - kElbowBend, lo, hi);
        s_.SetPose(plus);
        const double ahead_plus = s_.World(arm.wrist).dot(Vector3d::UnitX());
        s_.SetPose(minus);
        const double ahead_minus = s_.World(arm.wrist).dot(Vector3d::UnitX());
        q = ahead_plus >= ahead_minus ? plus : minus;
        h_.bent_elbows = true;
      }
    }
    for (int j = 0; j < m_.njnt; ++j) {
      if (m_.jnt_type[j] != mjJNT_HINGE && m_.jnt_type[j] != mjJNT_SLIDE) continue;
      const int a = m_.jnt_qposadr[j];
      const double value =
          m_.jnt_type[j] == mjJNT_HINGE ? std::round(q[a] / (0.1 * kDegree)) * 0.1 * kDegree : q[a];
      if (std::abs(value - s_.qpos0()[a]) > 1e-6) h_.initial_pose[j] = value;
    }
    initial_qpos_ = q;
    s_.SetPose(s_.qpos0());
  }

  // Standing in the initial pose: the root's height above the soles, the robot's height, and
  // how much of the mass the legs carry.
  void MeasureStanding() {
    s_.SetPose(initial_qpos_);
    double lowest = INFINITY;
    for (const LegStructure& leg : h_.legs) {
      for (const Vector3d& p : SolePoints(m_, s_.d(), leg.foot, 0.0))
        lowest = std::min(lowest, p.z());
    }
    double top = -INFINITY;
    for (int g = 0; g < m_.ngeom; ++g) {
      if (!s_.IsBelow(m_.geom_bodyid[g], h_.root)) continue;
      const double t = GeomExtent(m_, s_.d(), g, Vector3d::UnitZ());
      if (std::isfinite(t)) top = std::max(top, t);
    }
    h_.height = top - lowest;
    h_.standing_root_height = s_.Position(h_.root).z() - lowest;
    const double legs = m_.body_subtreemass[h_.legs[0].bodies.front()] +
                        m_.body_subtreemass[h_.legs[1].bodies.front()];
    h_.leg_mass_fraction = legs / m_.body_subtreemass[h_.root];
    s_.SetPose(s_.qpos0());
  }

  // Each joint's drive: a position servo (what the sim's SimRobot calls one: fixed gain, affine
  // bias -kp * q), or something needing PD gains, with its torque limit.
  void FindDrives() {
    UniqueData data = retarget::MakeData(m_);
    Eigen::Map<Eigen::VectorXd>(data->qpos, m_.nq) = initial_qpos_;
    mj_kinematics(&m_, data.get());
    mj_comPos(&m_, data.get());
    const double g = std::abs(m_.opt.gravity[2]) > 0 ? std::abs(m_.opt.gravity[2]) : 9.81;
    const double leg = 0.5 * (h_.legs[0].length + h_.legs[1].length);
    for (int j = 0; j < m_.njnt; ++j) {
      if (m_.jnt_type[j] != mjJNT_HINGE && m_.jnt_type[j] != mjJNT_SLIDE) continue;
      JointDrive drive;
      drive.joint = j;
      drive.torque_limit = INFINITY;
      for (int a = 0; a < m_.nu; ++a) {
        if (m_.actuator_trnid[2 * a] != j || m_.actuator_trntype[a] != mjTRN_JOINT) continue;
        const double* gain = m_.actuator_gainprm + a * mjNGAIN;
        const double* bias = m_.actuator_biasprm + a * mjNBIAS;
        const double gear = std::abs(m_.actuator_gear[6 * a]);
        const bool fixed = m_.actuator_dyntype[a] == mjDYN_NONE &&
                           m_.actuator_gaintype[a] == mjGAIN_FIXED && gear > 0;
        if (fixed && m_.actuator_biastype[a] == mjBIAS_AFFINE && gain[0] > 0 && bias[0] == 0 &&
            std::abs(bias[1] + gain[0]) <= 1e-9 * gain[0]) {
          drive.servo = true;
        }
        if (m_.actuator_forcelimited[a]) {
          drive.torque_limit = std::max(std::abs(m_.actuator_forcerange[2 * a]),
                                        std::abs(m_.actuator_forcerange[2 * a + 1])) *
                               gear;
        }
        if (fixed && m_.actuator_biastype[a] == mjBIAS_NONE && m_.actuator_ctrllimited[a]) {
          const double ctrl = std::max(std::abs(m_.actuator_ctrlrange[2 * a]),
                                       std::abs(m_.actuator_ctrlrange[2 * a + 1]));
          drive.torque_limit = std::min(drive.torque_limit, ctrl * std::abs(gain[0]) * gear);
        }
      }
      if (!std::isfinite(drive.torque_limit)) {
        // No limit: twice the torque holding what it moves, at a leg's bent-knee lever for the
        // joints carrying the robot, at its subtree's centre of mass for the others.
        const int body = m_.jnt_bodyid[j];
        const bool carries = s_.IsBelow(body, h_.legs[0].bodies.front()) ||
                             s_.IsBelow(body, h_.legs[1].bodies.front());
        const Vector3d com(data->subtree_com + 3 * body);
        const Vector3d anchor(data->xanchor + 3 * j);
        const double held = carries ? m_.body_subtreemass[h_.root] * g * 0.25 * leg
                                    : m_.body_subtreemass[body] * g * (com - anchor).norm();
        drive.torque_limit = std::max(1.0, 2.0 * held);
        drive.estimated = true;
      }
      h_.drives.push_back(drive);
    }
  }

  const mjModel& m_;
  Skeleton s_;
  std::string source_;
  DraftOptions options_;
  HumanoidStructure h_;
  double side_threshold_ = 0.0;  // m: how far off the sagittal plane a limb starts to be a side's
  Eigen::VectorXd initial_qpos_;
};

}  // namespace

HumanoidStructure FindHumanoidStructure(const retarget::RobotModel& robot,
                                        const std::string& source, const DraftOptions& options) {
  return Finder(robot, source, options).Find();
}

PdGains GainsForTorqueLimit(double torque_limit) {
  const double kp = 1.5 * torque_limit;
  return {kp, kp / 40.0};
}

}  // namespace kinema::mapping_draft
