// The per-stream retargeter: without balance it is Retarget itself; with it, frames come out
// balance.preview_frames late, in order, all of them by the end of the stream, the body shifted
// within balance.max_shift; and the feet are kept contact.foot_separation apart.
#include "retarget/ik/stream_retargeter.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "tests/retarget/fixtures.h"
#include "tests/support/synthesized_frames.h"

namespace kinema::retarget {
namespace {

TEST(StreamRetargeterTest, WithoutBalanceEachFrameIsRetargetedOnceAndReadyAtOnce) {
  const RetargetModel model = testing::LoadRobot("kinema", {"balance.enabled=false"});
  StreamRetargeter stream(model);
  RetargetData plain(model);
  msgs::RobotFrame expected;
  const std::vector<msgs::SmplFrame> frames = kinema::testing::SynthesizedFrames("walk_forward", 3);
  for (size_t i = 0; i < 60; ++i) {
    Retarget(model, plain, frames[i], &expected);
    int ready = 0;
    stream.Push(frames[i], [&](const RetargetedFrame& f) {
      ++ready;
      EXPECT_EQ(f.frame.frame, i);
      EXPECT_EQ(f.body_shift.norm(), 0.0);
      for (int k = 0; k < 3; ++k) EXPECT_EQ(f.frame.root_position[k], expected.root_position[k]);
      EXPECT_EQ(f.frame.joint_positions, expected.joint_positions);
    });
    EXPECT_EQ(ready, 1) << "frame " << i;
  }
}

TEST(StreamRetargeterTest, BalancedFramesComePreviewFramesLateInOrderAndAllByTheEnd) {
  const RetargetModel model = testing::LoadRobot("kinema");  // its config enables balance
  const BalanceConfig& balance = model.mapping().balance;
  ASSERT_TRUE(balance.enabled);
  const size_t preview = static_cast<size_t>(balance.preview_frames);
  ASSERT_GT(preview, 0u);
  StreamRetargeter stream(model);
  std::vector<msgs::SmplFrame> frames = kinema::testing::SynthesizedFrames("walk_forward", 5);
  frames.back().end_of_stream = true;
  std::vector<uint64_t> order;
  double largest_shift = 0.0;
  for (size_t i = 0; i < frames.size(); ++i) {
    const RetargetResult result = stream.Push(frames[i], [&](const RetargetedFrame& f) {
      order.push_back(f.frame.frame);
      largest_shift = std::max(largest_shift, f.body_shift.norm());
      EXPECT_EQ(f.frame.end_of_stream, f.frame.frame + 1 == frames.size());
    });
    EXPECT_EQ(result.status, RetargetStatus::kOk);
    if (i + 1 < frames.size()) {
      EXPECT_EQ(order.size(), i + 1 > preview ? i + 1 - preview : 0u) << "after frame " << i;
      EXPECT_EQ(stream.held(), std::min(i + 1, preview));
    }
  }
  ASSERT_EQ(order.size(), frames.size());  // the end of the stream flushed the held ones
  for (size_t i = 0; i < order.size(); ++i) EXPECT_EQ(order[i], i);
  EXPECT_EQ(stream.held(), 0u);
  // A walk needs the body moved (a robot's legs weigh more than a human's), within the bound.
  EXPECT_GT(largest_shift, 0.01);
  EXPECT_LE(largest_shift, balance.max_shift + 1e-12);
}

TEST(StreamRetargeterTest, ARejectedFrameIsNotHeldAndFlushEmptiesTheStream) {
  const RetargetModel model = testing::LoadRobot("kinema");
  StreamRetargeter stream(model);
  const std::vector<msgs::SmplFrame> frames = kinema::testing::SynthesizedFrames("walk_forward", 7);
  int ready = 0;
  const StreamRetargeter::Sink count = [&](const RetargetedFrame&) { ++ready; };
  for (size_t i = 0; i < 10; ++i) stream.Push(frames[i], count);
  const size_t held = stream.held();
  msgs::SmplFrame bad = frames[10];
  bad.joint_positions[4] = NAN;
  EXPECT_EQ(stream.Push(bad, count).status, RetargetStatus::kInvalidInput);
  EXPECT_EQ(stream.held(), held);
  stream.Flush(count);
  EXPECT_EQ(ready, 10);
  EXPECT_EQ(stream.held(), 0u);
}

// The least distance between the feet's origins across their mean heading over the frames of a
// walk with a foot in swing.
double LeastFootSeparation(const RetargetModel& model, const std::vector<msgs::SmplFrame>& frames) {
  StreamRetargeter stream(model);
  double least = INFINITY;
  const FootSpec& left = model.feet()[0];
  const FootSpec& right = model.feet()[1];
  const StreamRetargeter::Sink measure = [&](const RetargetedFrame&) {
    if (stream.data().feet[0].anchored && stream.data().feet[1].anchored) return;
    const mjData* d = stream.data().mj.get();
    const auto heading = [&](const FootSpec& foot) {
      Eigen::Matrix3d r;
      for (int k = 0; k < 9; ++k) r(k / 3, k % 3) = d->xmat[9 * foot.body_id + k];
      const Eigen::Matrix3d turned = r * foot.rest_rotation.transpose();
      return std::atan2(turned(1, 0), turned(0, 0));
    };
    const double a = heading(left), b = heading(right);
    const double yaw = std::atan2(std::sin(a) + std::sin(b), std::cos(a) + std::cos(b));
    const double* l = d->xpos + 3 * left.body_id;
    const double* r = d->xpos + 3 * right.body_id;
    least = std::min(least, -std::sin(yaw) * (l[0] - r[0]) + std::cos(yaw) * (l[1] - r[1]));
  };
  for (const msgs::SmplFrame& f : frames) stream.Push(f, measure);
  stream.Flush(measure);
  return least;
}

TEST(StreamRetargeterTest, TheFeetAreKeptFootSeparationApart) {
  const std::vector<msgs::SmplFrame> frames =
      kinema::testing::SynthesizedFrames("walk_forward", 11);
  const double free =
      LeastFootSeparation(testing::LoadRobot("kinema", {"contact.foot_separation=0"}), frames);
  const double wanted = free + 0.03;  // closer than the walk brings them by itself
  const double held = LeastFootSeparation(
      testing::LoadRobot("kinema", {"contact.foot_separation=" + std::to_string(wanted)}), frames);
  EXPECT_GT(held, wanted - 0.005) << "free walk: " << free;
}

}  // namespace
}  // namespace kinema::retarget
