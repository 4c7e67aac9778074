// The two legs kept apart in turns on the spot: a landing foot goes down beside the planted one
// (contact.foot_separation), and two soles keep contact.sole_clearance between their footprints,
// planted or in swing. Measured like the sim's self-collision check: MuJoCo's contacts between a
// left and a right leg body of kinema_humanoid, on procedural spins and turns.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cstdio>
#include <string>
#include <vector>

#include "retarget/ik/retarget.h"
#include "tests/retarget/fixtures.h"
#include "tests/support/synthesized_frames.h"

namespace kinema::retarget {
namespace {

bool IsLegBody(const char* body_name, const std::string& side) {
  if (body_name == nullptr) return false;  // an unnamed body
  const std::string name = body_name;
  if (name.rfind(side, 0) != 0) return false;
  for (const char* part : {"thigh", "shin", "foot"}) {
    if (name.find(part) != std::string::npos) return true;
  }
  return false;
}

// The deepest contact (m) between a left and a right leg body over the frames, retargeted one by
// one (no balance pass: the contact logic alone).
double DeepestLegContact(const RetargetModel& model, const std::vector<msgs::SmplFrame>& frames) {
  const mjModel& m = model.mj();
  RetargetData data(model);
  msgs::RobotFrame out;
  double deepest = 0.0;
  for (const msgs::SmplFrame& frame : frames) {
    EXPECT_EQ(Retarget(model, data, frame, &out).status, RetargetStatus::kOk);
    mjData* d = data.mj.get();
    mj_kinematics(&m, d);
    mj_collision(&m, d);
    for (int i = 0; i < d->ncon; ++i) {
      const mjContact& c = d->contact[i];
      const char* a = mj_id2name(&m, mjOBJ_BODY, m.geom_bodyid[c.geom1]);
      const char* b = mj_id2name(&m, mjOBJ_BODY, m.geom_bodyid[c.geom2]);
      const bool across = (IsLegBody(a, "left") && IsLegBody(b, "right")) ||
                          (IsLegBody(a, "right") && IsLegBody(b, "left"));
      if (across) deepest = std::max(deepest, -c.dist);
    }
  }
  return deepest;
}

TEST(FeetApartTest, FastSpinsAndTurnsOnTheSpotKeepTheLegsOutOfEachOther) {
  const RetargetModel model = testing::LoadRobot("kinema");
  double deepest = 0.0;
  for (const std::string family : {"spin", "turn_in_place"}) {
    for (uint64_t seed = 1; seed <= 4; ++seed) {
      const double d = DeepestLegContact(model, kinema::testing::SynthesizedFrames(family, seed));
      std::printf("%s seed %llu: deepest leg-leg contact %.4f m\n", family.c_str(),
                  static_cast<unsigned long long>(seed), d);
      deepest = std::max(deepest, d);
    }
  }
  EXPECT_LE(deepest, 0.01);  // the sim's self_collision threshold
}

// The middle of the corners of a foot's pinned part (heel corners 0-1, toe corners 2-3, or all
// four) on the ground, from its anchor: what a pivot turns about and keeps still.
Eigen::Vector2d PinnedMiddle(const FootSpec& spec, const FootState& foot, bool heel, bool toe) {
  const Eigen::Rotation2Dd yaw(foot.anchor.z());
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  int count = 0;
  for (int k = 0; k < 4; ++k) {
    if (!(k < 2 ? heel : toe)) continue;
    sum += foot.anchor.head<2>() + yaw * spec.corners_rest[k].head<2>();
    ++count;
  }
  return sum / count;
}

// A foot landing next to a planted one is pushed away from it alone: the planted foot bears the
// weight, and moving it slides it over the ground. Before, the two shared the push whenever the
// planted foot was pivoting, and in a quick pivot of the demo it slid 12 cm in one frame.
TEST(FeetApartTest, AFootLandingBesideAPlantedOneDoesNotSlideIt) {
  const RetargetModel model = testing::LoadRobot("kinema");
  int landings = 0, pushed = 0;
  double largest = 0.0;
  for (const std::string family : {"spin", "turn_in_place"}) {
    for (uint64_t seed = 1; seed <= 4; ++seed) {
      RetargetData data(model);
      msgs::RobotFrame out;
      std::array<FootState, 2> before;
      for (const msgs::SmplFrame& frame : kinema::testing::SynthesizedFrames(family, seed)) {
        before = data.feet;
        ASSERT_EQ(Retarget(model, data, frame, &out).status, RetargetStatus::kOk);
        for (int side = 0; side < 2; ++side) {
          const FootState& lands = data.feet[1 - side];
          const FootState& planted = data.feet[side];
          if (before[1 - side].anchored || !lands.anchored) continue;  // no landing
          // The same part held on the ground before and after (a pivot turns about it).
          const bool heel = planted.heel_planted, toe = planted.toe_planted;
          if (!before[side].anchored || heel != before[side].heel_planted ||
              toe != before[side].toe_planted || !(heel || toe)) {
            continue;
          }
          ++landings;
          const FootSpec& spec = model.feet()[side];
          const double moved =
              (PinnedMiddle(spec, planted, heel, toe) - PinnedMiddle(spec, before[side], heel, toe))
                  .norm();
          if (moved > 1e-9) ++pushed;
          largest = std::max(largest, moved);
        }
      }
    }
  }
  std::printf("%d landings beside a planted foot, %d moved it, by at most %.4f m\n", landings,
              pushed, largest);
  EXPECT_GE(landings, 20);  // the spins and turns step round on the spot
  EXPECT_LE(largest, 1e-9);
}

}  // namespace
}  // namespace kinema::retarget
