#include "msgs/loss_tracker.h"

#include <gtest/gtest.h>

namespace kinema::msgs {
namespace {

using Verdict = LossTracker::Verdict;

TEST(LossTrackerTest, CountsGapsAndDuplicatesWithinOneIncarnation) {
  LossTracker t;
  EXPECT_EQ(t.Observe("a", 11, 5), Verdict::kFirst);
  EXPECT_EQ(t.Observe("a", 11, 6), Verdict::kInOrder);
  EXPECT_EQ(t.Observe("a", 11, 9), Verdict::kGap);
  EXPECT_EQ(t.lost(), 2u);
  EXPECT_EQ(t.Observe("a", 11, 8), Verdict::kDuplicateOrOld);
  EXPECT_EQ(t.Observe("a", 11, 9), Verdict::kDuplicateOrOld);
  EXPECT_EQ(t.out_of_order(), 2u);
  EXPECT_EQ(t.Observe("b", 11, 0), Verdict::kFirst);  // an independent source
  EXPECT_EQ(t.restarts(), 0u);
}

TEST(LossTrackerTest, ANewIncarnationIsARestartWhateverItsSeq) {
  LossTracker t;
  t.Observe("a", 11, 100);
  // seq 3 would be an old message of the same publisher; from another incarnation it is the
  // restarted publisher's (the first three were missed while connecting: not knowable).
  EXPECT_EQ(t.Observe("a", 12, 3), Verdict::kRestart);
  EXPECT_EQ(t.Observe("a", 12, 4), Verdict::kInOrder);
  EXPECT_EQ(t.restarts(), 1u);
  EXPECT_EQ(t.lost(), 0u);
  EXPECT_EQ(t.out_of_order(), 0u);
}

TEST(LossTrackerTest, WithoutIncarnationsSeqZeroIsARestart) {
  LossTracker t;
  t.Observe("a", 0, 5);
  EXPECT_EQ(t.Observe("a", 0, 0), Verdict::kRestart);
  EXPECT_EQ(t.Observe("a", 0, 1), Verdict::kInOrder);
  EXPECT_EQ(t.restarts(), 1u);
}

TEST(LossTrackerTest, AStreamGoingOnAfterARestartCountsTheFramesBetween) {
  LossTracker t;
  for (uint64_t f = 0; f <= 100; ++f) {
    const LossTracker::StreamPosition p{"walk", f, false};
    t.Observe("robot/frame", 11, f, &p);
  }
  EXPECT_EQ(t.lost(), 0u);
  // The publisher restarted; its first message of the stream is frame 145.
  const LossTracker::StreamPosition after{"walk", 145, false};
  EXPECT_EQ(t.Observe("robot/frame", 12, 0, &after), Verdict::kRestart);
  EXPECT_EQ(t.lost(), 44u);
  // Frames after that in order: nothing more.
  const LossTracker::StreamPosition next{"walk", 146, false};
  EXPECT_EQ(t.Observe("robot/frame", 12, 1, &next), Verdict::kInOrder);
  EXPECT_EQ(t.lost(), 44u);
}

TEST(LossTrackerTest, NewOrEndedStreamsLoseNothingAcrossARestart) {
  LossTracker t;
  const LossTracker::StreamPosition a_end{"a", 30, true};
  t.Observe("robot/frame", 11, 0, &a_end);  // stream a ended
  const LossTracker::StreamPosition b{"b", 10, false};
  t.Observe("robot/frame", 11, 1, &b);
  const LossTracker::StreamPosition a_again{"a", 80, false};  // a new stream a, joined late
  t.Observe("robot/frame", 12, 0, &a_again);
  const LossTracker::StreamPosition b_new{"b", 0, false};  // b started again at frame 0
  t.Observe("robot/frame", 12, 1, &b_new);
  EXPECT_EQ(t.lost(), 0u);
}

TEST(LossTrackerTest, FrameGapsWithinOneIncarnationAreNotCountedTwice) {
  LossTracker t;
  const LossTracker::StreamPosition f0{"s", 0, false};
  t.Observe("t", 11, 0, &f0);
  const LossTracker::StreamPosition f5{"s", 5, false};  // seq 4: 4 messages lost
  t.Observe("t", 11, 4, &f5);
  EXPECT_EQ(t.lost(), 3u);
}

}  // namespace
}  // namespace kinema::msgs
