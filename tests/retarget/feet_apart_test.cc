// The two legs kept apart in turns on the spot: a landing foot goes down beside the planted one
// (contact.foot_separation), and two soles keep contact.sole_clearance between their footprints,
// planted or in swing. Measured like the sim's self-collision check: MuJoCo's contacts between a
// left and a right leg body of kinema_humanoid, on procedural spins and turns.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include "retarget/retarget.h"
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

}  // namespace
}  // namespace kinema::retarget
