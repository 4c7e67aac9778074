// The IK solver against oracles: targets produced by forward kinematics from a known pose are
// reached exactly; joint limits hold inside the solve and beat clamping afterwards; warm starts
// converge in a step; the first frame may face any direction.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "retarget/ik/retarget.h"
#include "retarget/ik/rotation.h"
#include "tests/retarget/fixtures.h"

namespace kinema::retarget {
namespace {

using testing::ClipFrames;
using testing::LoadRobot;

// Sets every target to where the robot's bodies are in `qpos` (forward kinematics).
void TargetsFromPose(const RetargetModel& model, RetargetData& data, const Eigen::VectorXd& qpos) {
  UniqueMjData d = MakeData(model.mj());
  Eigen::Map<Eigen::VectorXd>(d->qpos, model.mj().nq) = qpos;
  mj_kinematics(&model.mj(), d.get());
  for (size_t i = 0; i < model.targets().size(); ++i) {
    const TargetSpec& t = model.targets()[i];
    const Eigen::Matrix3d r = ik::FromMj(d->xmat + 9 * t.body_id);
    data.target_rotations[i] = r;
    data.target_positions[i] = Eigen::Vector3d(d->xpos + 3 * t.body_id) + r * t.point;
  }
}

// A random pose within the limits (a margin inside), floating 1.5 m up so no foot is near the
// ground, turned about a random axis.
Eigen::VectorXd RandomPose(const RetargetModel& model, std::mt19937& rng) {
  Eigen::VectorXd q = model.initial_qpos();
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (const RobotJoint& j : model.robot().joints()) {
    const double margin = 0.1 * (j.upper - j.lower);
    q[j.qpos_address] = j.lower + margin + unit(rng) * (j.upper - j.lower - 2 * margin);
  }
  const int r = model.robot().root_qpos_address();
  q.segment<3>(r) = Eigen::Vector3d(unit(rng) - 0.5, unit(rng) - 0.5, 1.5 + unit(rng));
  const Eigen::Quaterniond turn(Eigen::AngleAxisd(
      unit(rng) * 2 * M_PI, Eigen::Vector3d(unit(rng), unit(rng), 1).normalized()));
  q.segment<4>(r + 3) = Eigen::Vector4d(turn.w(), turn.x(), turn.y(), turn.z());
  return q;
}

// Every joint strictly within its limits (no tolerance).
void ExpectWithinLimits(const RetargetModel& model, const double* qpos) {
  for (const RobotJoint& j : model.robot().joints()) {
    EXPECT_GE(qpos[j.qpos_address], j.lower) << j.name;
    EXPECT_LE(qpos[j.qpos_address], j.upper) << j.name;
  }
}

TEST(IkTest, ReachesTargetsMadeByForwardKinematicsOfAKnownPose) {
  for (const std::string robot : {"kinema", "g1", "tpose"}) {
    SCOPED_TRACE(robot);
    // Random poses may cross the feet and put one limb inside another: no foot-separation bound
    // and no self-collision rows for an exact solve.
    const RetargetModel model = LoadRobot(
        robot,
        {"solver.posture_weight=0", "contact.foot_separation=0", "self_collision.enabled=false"});
    RetargetData data(model);
    std::mt19937 rng(3);
    for (int trial = 0; trial < 5; ++trial) {
      const Eigen::VectorXd truth = RandomPose(model, rng);
      TargetsFromPose(model, data, truth);
      // Start from the truth perturbed by up to 0.25 rad per joint and 5 cm at the root.
      Eigen::VectorXd start = truth;
      std::uniform_real_distribution<double> noise(-0.25, 0.25);
      for (const RobotJoint& j : model.robot().joints()) {
        start[j.qpos_address] = std::clamp(truth[j.qpos_address] + noise(rng), j.lower, j.upper);
      }
      start.segment<3>(model.robot().root_qpos_address()) += Eigen::Vector3d::Constant(0.05);
      Eigen::Map<Eigen::VectorXd>(data.mj->qpos, data.nq) = start;
      SolveIk(model, data, 100);
      double worst_position = 0.0, worst_angle = 0.0;
      for (size_t i = 0; i < model.targets().size(); ++i) {
        worst_position =
            std::max(worst_position, (data.target_positions[i] - data.reached_positions[i]).norm());
        if (model.targets()[i].orientation_weight > 0) {  // others may be unobservable
          worst_angle = std::max(worst_angle, data.orientation_errors[i]);
        }
      }
      EXPECT_LT(worst_position, 1e-5) << "trial " << trial;
      EXPECT_LT(worst_angle, 1e-4) << "trial " << trial;
      ExpectWithinLimits(model, data.mj->qpos);
    }
  }
}

TEST(IkTest, WithoutThePostureTermTheSolutionIsExact) {
  const RetargetModel model =
      LoadRobot("kinema", {"solver.posture_weight=0", "contact.foot_separation=0"});
  RetargetData data(model);
  std::mt19937 rng(11);
  const Eigen::VectorXd truth = RandomPose(model, rng);
  TargetsFromPose(model, data, truth);
  Eigen::Map<Eigen::VectorXd>(data.mj->qpos, data.nq) = truth;
  for (const RobotJoint& j : model.robot().joints()) {
    data.mj->qpos[j.qpos_address] = std::clamp(truth[j.qpos_address] + 0.2, j.lower, j.upper);
  }
  SolveIk(model, data, 200);
  EXPECT_LT(data.last.residual, 1e-7);
  for (const RobotJoint& j : model.robot().joints()) {
    EXPECT_NEAR(data.mj->qpos[j.qpos_address], truth[j.qpos_address], 1e-5) << j.name;
  }
}

// A planar three-link arm on a floating base held by a 6D target: the tip target needs the
// elbow beyond its limit. Inside the solve the other joints compensate; clamping afterwards
// cannot.
const char kArm[] = R"(
<mujoco model="arm"><compiler autolimits="true" angle="radian"/>
  <worldbody>
    <body name="base" pos="0 0 1"><freejoint/><geom size="0.05" mass="1"/>
      <body name="a"><joint name="shoulder" axis="0 1 0" range="-3 3"/>
        <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.02"/>
        <body name="b" pos="0.3 0 0"><joint name="elbow" axis="0 1 0" range="-0.5 0.5"/>
          <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.02"/>
          <body name="c" pos="0.3 0 0"><joint name="wrist" axis="0 1 0" range="-3 3"/>
            <geom type="capsule" fromto="0 0 0 0.2 0 0" size="0.02"/>
            <body name="tip" pos="0.2 0 0"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>)";

TEST(IkTest, JointLimitsHoldInsideTheSolveAndBeatClampingAfterwards) {
  const auto make = [](bool limited) {
    std::string mjcf = kArm;
    if (!limited) mjcf.replace(mjcf.find("range=\"-0.5 0.5\""), 16, "");
    MappingConfig mapping = ParseMappingConfig(
        msgs::Config::Parse(
            "targets:\n  pelvis: {body: base, orientation_weight: 10, "
            "position_weight: 10}\n  left_wrist: {body: tip}\n"
            "contact: {enabled: false}\nsolver: {posture_weight: 0}\nscale: {global: 1}\n",
            "arm.yaml"),
        "arm.yaml");
    return RetargetModel::Create(RobotModel::FromString(mjcf, "arm.xml"), mapping);
  };
  const RetargetModel limited = make(true), free = make(false);
  // The tip where the arm reaches with the elbow at 1.4 rad (far beyond 0.5).
  Eigen::VectorXd truth = limited.initial_qpos();
  truth[7] = -0.3;
  truth[8] = 1.4;
  truth[9] = 0.2;
  const auto solve = [&](const RetargetModel& model) {
    RetargetData data(model);
    TargetsFromPose(limited, data, truth);
    Eigen::Map<Eigen::VectorXd>(data.mj->qpos, data.nq) = limited.initial_qpos();
    SolveIk(model, data, 100);
    return Eigen::VectorXd(Eigen::Map<Eigen::VectorXd>(data.mj->qpos, data.nq));
  };
  const Eigen::VectorXd boxed = solve(limited);
  EXPECT_LE(boxed[8], 0.5);  // at the limit, never beyond
  EXPECT_GT(boxed[8], 0.45);
  ExpectWithinLimits(limited, boxed.data());
  Eigen::VectorXd clamped = solve(free);
  EXPECT_GT(clamped[8], 0.5);  // the unconstrained solution needs more elbow
  clamped[8] = std::min(clamped[8], 0.5);
  // Tip error of both, with the limited robot.
  const auto tip_error = [&](const Eigen::VectorXd& q) {
    UniqueMjData d = MakeData(limited.mj());
    Eigen::Map<Eigen::VectorXd>(d->qpos, limited.mj().nq) = truth;
    mj_kinematics(&limited.mj(), d.get());
    const int tip = mj_name2id(&limited.mj(), mjOBJ_BODY, "tip");
    const Eigen::Vector3d goal(d->xpos + 3 * tip);
    Eigen::Map<Eigen::VectorXd>(d->qpos, limited.mj().nq) = q;
    mj_kinematics(&limited.mj(), d.get());
    return (Eigen::Vector3d(d->xpos + 3 * tip) - goal).norm();
  };
  EXPECT_LT(tip_error(boxed), 0.5 * tip_error(clamped));
  EXPECT_LT(tip_error(boxed), 0.02);
}

TEST(IkTest, WarmStartFromThePreviousFrameConvergesInAFewSteps) {
  // Two consecutive "frames": FK targets of a pose and of the pose moved by 0.02 rad per joint
  // and 1 cm (a fast motion at 30 fps).
  const RetargetModel model = LoadRobot("kinema", {"solver.posture_weight=0"});
  std::mt19937 rng(5);
  const Eigen::VectorXd first = RandomPose(model, rng);
  Eigen::VectorXd second = first;
  for (const RobotJoint& j : model.robot().joints()) {
    second[j.qpos_address] = std::clamp(first[j.qpos_address] + 0.02, j.lower, j.upper);
  }
  second.segment<3>(model.robot().root_qpos_address()) += Eigen::Vector3d(0.01, 0.0, 0.0);
  RetargetData warm(model), cold(model);
  TargetsFromPose(model, warm, first);
  Eigen::Map<Eigen::VectorXd>(warm.mj->qpos, warm.nq) = first;
  SolveIk(model, warm, 50);
  TargetsFromPose(model, warm, second);
  SolveIk(model, warm, 2);  // a per-frame budget of two iterations
  EXPECT_LT(warm.last.residual, 1e-4);
  // From the initial pose two iterations are far from enough.
  TargetsFromPose(model, cold, second);
  SolveIk(model, cold, 2);
  EXPECT_GT(cold.last.residual, 100 * warm.last.residual);
  EXPECT_GT(cold.last.residual, 0.01);
  // Converged, both reach the targets.
  SolveIk(model, warm, 50);
  SolveIk(model, cold, 200);
  EXPECT_LT(warm.last.residual, 1e-7);
  EXPECT_LT(cold.last.residual, 1e-7);
}

// The clip turned about the vertical (SMPL Y) by `angle`: positions and the root rotation.
std::vector<msgs::SmplFrame> Turned(const std::vector<msgs::SmplFrame>& frames, double angle) {
  const Eigen::Quaternionf turn(
      Eigen::AngleAxisf(static_cast<float>(angle), Eigen::Vector3f::UnitY()));
  std::vector<msgs::SmplFrame> out = frames;
  for (msgs::SmplFrame& f : out) {
    for (int j = 0; j < msgs::kSmplJointCount; ++j) {
      Eigen::Map<Eigen::Vector3f> p(f.joint_positions.data() + 3 * j);
      p = turn * Eigen::Vector3f(p);
    }
    Eigen::Map<Eigen::Vector3f> root(f.root_translation.data());
    root = turn * Eigen::Vector3f(root);
    const Eigen::Quaternionf q =
        turn * Eigen::Quaternionf(f.root_orientation[0], f.root_orientation[1],
                                  f.root_orientation[2], f.root_orientation[3]);
    f.root_orientation = {q.w(), q.x(), q.y(), q.z()};
    for (int k = 0; k < 4; ++k) f.local_rotations[k] = f.root_orientation[k];
  }
  return out;
}

TEST(IkTest, AFirstFrameFacingAnotherWayIsAlignedToTheRobot) {
  const std::vector<msgs::SmplFrame> clip(ClipFrames().begin(), ClipFrames().begin() + 60);
  const std::vector<msgs::SmplFrame> turned = Turned(clip, 2.1);  // 120 degrees
  const RetargetModel model = LoadRobot("kinema");
  RetargetData straight(model), aligned(model);
  msgs::RobotFrame a, b;
  for (size_t i = 0; i < clip.size(); ++i) {
    Retarget(model, straight, clip[i], &a);
    Retarget(model, aligned, turned[i], &b);
    for (size_t j = 0; j < a.joint_positions.size(); ++j) {
      ASSERT_NEAR(a.joint_positions[j], b.joint_positions[j], 2e-3) << "frame " << i << " " << j;
    }
    for (int k = 0; k < 3; ++k) ASSERT_NEAR(a.root_position[k], b.root_position[k], 1e-3);
  }
  // Without alignment the robot turns to follow the human: same motion, 120 degrees around.
  const RetargetModel unaligned = LoadRobot("kinema", {"align_heading=false", "recenter=false"});
  RetargetData follow(unaligned), reference(unaligned);
  for (size_t i = 0; i < clip.size(); ++i) {
    Retarget(unaligned, reference, clip[i], &a);
    Retarget(unaligned, follow, turned[i], &b);
  }
  const auto yaw = [](const msgs::RobotFrame& f) {
    const Eigen::Quaterniond q(f.root_orientation[0], f.root_orientation[1], f.root_orientation[2],
                               f.root_orientation[3]);
    return ik::YawOf(q.toRotationMatrix());
  };
  EXPECT_NEAR(std::remainder(yaw(b) - yaw(a) - 2.1, 2 * M_PI), 0.0, 0.02);
  EXPECT_NEAR(follow.last.residual, reference.last.residual, 2e-3);
  for (size_t j = 0; j < a.joint_positions.size(); ++j) {
    EXPECT_NEAR(a.joint_positions[j], b.joint_positions[j], 0.01) << j;
  }
}

}  // namespace
}  // namespace kinema::retarget
