// Limbs kept apart inside the solve: the body-pair rule the IK, the metrics and the sim node
// share; the real clip retargeted with nothing inside anything (the G1's wrists go into each other
// with the rows off); a joint never moves
// faster than solver.max_joint_speed from one frame to the next.
#include <gtest/gtest.h>

#include <cmath>

#include "retarget/ik/retarget.h"
#include "retarget/ik/rotation.h"
#include "retarget/self_collision_pairs.h"
#include "tests/retarget/fixtures.h"

namespace kinema::retarget {
namespace {

using testing::ClipFrames;
using testing::LoadRobot;

int Body(const mjModel& m, const char* name) { return mj_name2id(&m, mjOBJ_BODY, name); }

TEST(SelfCollisionPairsTest, BodiesFarEnoughApartInTheTreeCountUnlessExcluded) {
  const RetargetModel model = LoadRobot("g1");
  const mjModel& m = model.mj();
  const int pelvis = Body(m, "pelvis"), hip = Body(m, "left_hip_pitch_link");
  const int knee = Body(m, "left_knee_link"), wrist = Body(m, "right_wrist_yaw_link");
  EXPECT_EQ(TreeDistance(m, pelvis, hip), 1);
  EXPECT_EQ(TreeDistance(m, hip, knee), 3);
  std::vector<int> bodies;
  for (int b = 1; b < m.nbody; ++b) bodies.push_back(b);
  const SelfCollisionPairs pairs(m, bodies, {2, {{"left_knee_link", "right_wrist_yaw_link"}}});
  EXPECT_FALSE(pairs.Counts(pelvis, hip));  // parent and child share a joint
  EXPECT_TRUE(pairs.Counts(hip, knee));
  EXPECT_TRUE(pairs.Counts(pelvis, wrist));
  EXPECT_FALSE(pairs.Counts(knee, wrist));  // excluded
  EXPECT_FALSE(pairs.Counts(wrist, knee));
  EXPECT_THROW(SelfCollisionPairs(m, bodies, {2, {{"left_knee_link", "no_such_body"}}}),
               std::invalid_argument);
}

// The deepest penetration between bodies the rule counts, m (0 if none), at data's pose.
double DeepestSelfPenetration(const RetargetModel& model, const RetargetData& data) {
  const mjModel& m = model.mj();
  UniqueMjData d = MakeData(m);
  Eigen::Map<Eigen::VectorXd>(d->qpos, m.nq) =
      Eigen::Map<const Eigen::VectorXd>(data.mj->qpos, m.nq);
  mj_kinematics(&m, d.get());
  mj_collision(&m, d.get());
  std::vector<int> bodies;
  for (int b = 1; b < m.nbody; ++b) bodies.push_back(b);
  const SelfCollisionPairs pairs(m, bodies, {});
  double deepest = 0.0;
  for (int i = 0; i < d->ncon; ++i) {
    const mjContact& c = d->contact[i];
    if (pairs.Counts(m.geom_bodyid[c.geom1], m.geom_bodyid[c.geom2])) {
      deepest = std::max(deepest, -c.dist);
    }
  }
  return deepest;
}

// The deepest self-penetration over the mirrored real clip (its hands come together and pass the
// thighs), m.
double DeepestOverTheClip(const RetargetModel& model) {
  RetargetData data(model);
  msgs::RobotFrame out;
  double deepest = 0.0;
  for (const msgs::SmplFrame& frame : ClipFrames(true)) {
    EXPECT_EQ(Retarget(model, data, frame, &out).status, RetargetStatus::kOk);
    deepest = std::max(deepest, DeepestSelfPenetration(model, data));
  }
  return deepest;
}

TEST(SelfCollisionTest, TheRealClipHasNoBodyInsideAnother) {
  for (const std::string robot : {"g1", "kinema", "tpose"}) {
    SCOPED_TRACE(robot);
    EXPECT_LT(DeepestOverTheClip(LoadRobot(robot)), 0.005);
  }
  // Without the rows the G1's wrists go into each other.
  EXPECT_GT(DeepestOverTheClip(LoadRobot("g1", {"self_collision.enabled=false"})), 0.03);
}

TEST(JointSpeedLimitTest, NoJointMovesFasterThanTheLimitBetweenFrames) {
  const double limit = 8.0;  // rad/s, well below what the clip asks of some joints
  const RetargetModel model = LoadRobot("g1", {"solver.max_joint_speed=8"});
  const RetargetModel free =
      LoadRobot("g1", {"solver.max_joint_speed=.inf", "solver.max_joint_acceleration=.inf"});
  RetargetData data(model), data_free(free);
  msgs::RobotFrame out, out_free, previous, previous_free;
  double fastest = 0.0, fastest_free = 0.0;
  const std::vector<msgs::SmplFrame>& clip = ClipFrames();
  for (size_t f = 0; f < clip.size(); ++f) {
    Retarget(model, data, clip[f], &out);
    Retarget(free, data_free, clip[f], &out_free);
    if (f > 0) {
      for (size_t j = 0; j < out.joint_positions.size(); ++j) {
        const double dt = 1.0 / clip[f].fps;
        fastest =
            std::max(fastest, std::abs(out.joint_positions[j] - previous.joint_positions[j]) / dt);
        fastest_free =
            std::max(fastest_free,
                     std::abs(out_free.joint_positions[j] - previous_free.joint_positions[j]) / dt);
      }
    }
    previous = out;
    previous_free = out_free;
  }
  EXPECT_GT(fastest_free, limit * 1.2);
  EXPECT_LE(fastest, limit * 1.001);  // float32 rounding of the published values
}

}  // namespace
}  // namespace kinema::retarget
