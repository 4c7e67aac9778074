// The retargeter's balance filter, judged by the sim's dynamics checker: a procedural walk on the
// project's robot needs a ZMP outside the feet far more often retargeted as it is than balanced.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "msgs/runtime/config.h"
#include "retarget/ik/retarget.h"
#include "retarget/ik/stream_retargeter.h"
#include "sim/checks/dynamics_checker.h"
#include "sim/frame_input.h"
#include "sim/sim_robot.h"
#include "sim/sim_settings.h"
#include "tests/support/synthesized_frames.h"

namespace kinema::sim {
namespace {

const std::string kRobot = std::string(KINEMA_SOURCE_DIR) + "/assets/robots/kinema_humanoid/";

// The fraction of supported frames whose ZMP lies beyond the margin, for `frames` retargeted
// with or without balance.
double ZmpOutsideFraction(const std::vector<msgs::SmplFrame>& frames, bool balance) {
  const retarget::RetargetModel model = retarget::RetargetModel::Load(
      kRobot + "retarget.yaml", {std::string("balance.enabled=") + (balance ? "true" : "false")},
      "");
  const SimSettings settings = LoadSimSettings(msgs::Config::Load(
      kRobot + "sim.yaml",
      {"robot.mjcf=" + kRobot + "kinema_humanoid.xml", "robot.scene=" + kRobot + "scene.xml"}));
  const SimRobot robot = SimRobot::Load(settings);
  DynamicsChecker checker(robot);
  FrameConverter converter(robot);
  std::vector<double> qpos(robot.nq());
  retarget::StreamRetargeter stream(model);
  const retarget::StreamRetargeter::Sink check = [&](const retarget::RetargetedFrame& f) {
    EXPECT_FALSE(converter.ToQpos(f.frame, qpos.data()).has_value());
    FrameSample sample;
    sample.index = f.frame.frame;
    sample.time_s = static_cast<double>(f.frame.frame) / 30.0;
    sample.qpos = qpos.data();
    DynamicsFrameMetrics metrics;
    checker.Process(sample, &metrics);
  };
  for (const msgs::SmplFrame& f : frames) stream.Push(f, check);
  stream.Flush(check);
  return checker.summary().zmp_outside_fraction;
}

TEST(BalanceZmpTest, BalancingAWalkKeepsItsZmpOverTheFeet) {
  int needed = 0;
  for (const uint64_t seed : {1u, 2u, 3u, 4u}) {
    const std::vector<msgs::SmplFrame> walk =
        testing::SynthesizedFrames("walk_forward", seed, 6.0, 7.0);
    const double as_is = ZmpOutsideFraction(walk, false);
    const double balanced = ZmpOutsideFraction(walk, true);
    std::printf("walk %d: ZMP outside on %.3f of the frames as retargeted, %.3f balanced\n",
                static_cast<int>(seed), as_is, balanced);
    EXPECT_LE(balanced, 0.2) << "seed " << seed;  // the sim's zmp check (sim.yaml)
    if (as_is > 0.2) {  // a walk the check fails as it is: balancing must fix it
      ++needed;
      EXPECT_LT(balanced, as_is - 0.1) << "seed " << seed;
    }
  }
  EXPECT_GE(needed, 1) << "no walk needed balancing: the test shows nothing";
}

}  // namespace
}  // namespace kinema::sim
