#include "sim/node/stream_player.h"

#include <gtest/gtest.h>

namespace kinema::sim {
namespace {

msgs::RobotFrame Frame(uint64_t index) {
  msgs::RobotFrame f;
  f.frame = index;
  return f;
}

StreamSettings Settings(bool realtime, int buffer = 90, double delay = 0.1) {
  StreamSettings s;
  s.realtime = realtime;
  s.buffer_frames = buffer;
  s.delay_s = delay;
  return s;
}

TEST(StreamPlayerTest, PlaysFramesAtTheirNominalTimes) {
  StreamPlayer player(Settings(true), 10.0);  // 10 fps: one frame per 0.1 s
  InputCounters c;
  player.Push(Frame(0), 100.0, &c);   // due at 100.1
  player.Push(Frame(1), 100.05, &c);  // due at 100.2
  EXPECT_FALSE(player.Pop(100.09, &c));
  EXPECT_NEAR(player.TimeToNext(100.09), 0.01, 1e-9);
  ASSERT_TRUE(player.Pop(100.1, &c));
  EXPECT_FALSE(player.Pop(100.15, &c));
  const std::optional<msgs::RobotFrame> f = player.Pop(100.2, &c);
  ASSERT_TRUE(f);
  EXPECT_EQ(f->frame, 1u);
  EXPECT_EQ(c.late, 0u);
  EXPECT_TRUE(player.empty());
}

TEST(StreamPlayerTest, LateFramesAreCountedAndPlayedAtOnce) {
  StreamPlayer player(Settings(true), 10.0);
  InputCounters c;
  player.Push(Frame(0), 0.0, &c);   // due 0.1
  player.Push(Frame(3), 0.55, &c);  // due 0.4: arrived late
  ASSERT_TRUE(player.Pop(0.1, &c));
  ASSERT_TRUE(player.Pop(0.55, &c));
  EXPECT_EQ(c.late, 1u);
}

TEST(StreamPlayerTest, AfterAStallTheScheduleReanchorsSoOnlyTheStalledFrameIsLate) {
  StreamPlayer player(Settings(true), 10.0);
  InputCounters c;
  player.Push(Frame(0), 0.0, &c);  // due 0.1
  ASSERT_TRUE(player.Pop(0.1, &c));
  // The producer stalls: frame 1 (due 0.2) comes at 1.0, then frames at 10 fps again.
  player.Push(Frame(1), 1.0, &c);
  ASSERT_TRUE(player.Pop(1.0, &c));
  EXPECT_EQ(c.late, 1u);
  // Re-anchored on frame 1 with the playout delay: frame 2 is due at 1.0 + 0.1 + 0.1.
  player.Push(Frame(2), 1.1, &c);
  player.Push(Frame(3), 1.2, &c);
  EXPECT_FALSE(player.Pop(1.15, &c));
  EXPECT_NEAR(player.TimeToNext(1.15), 0.05, 1e-9);
  ASSERT_TRUE(player.Pop(1.2 + 1e-9, &c));
  EXPECT_FALSE(player.Pop(1.25, &c));
  ASSERT_TRUE(player.Pop(1.3 + 1e-9, &c));
  EXPECT_EQ(c.late, 1u);
}

TEST(StreamPlayerTest, OutOfOrderArrivalsPlayInFrameOrder) {
  StreamPlayer player(Settings(false), 30.0);
  InputCounters c;
  player.Push(Frame(0), 0, &c);
  player.Push(Frame(2), 0, &c);
  player.Push(Frame(1), 0, &c);
  EXPECT_EQ(player.Pop(0, &c)->frame, 0u);
  EXPECT_EQ(player.Pop(0, &c)->frame, 1u);
  EXPECT_EQ(player.Pop(0, &c)->frame, 2u);
}

TEST(StreamPlayerTest, AFullBufferDropsTheOldestFrame) {
  StreamPlayer player(Settings(true, 3, 10.0), 30.0);
  InputCounters c;
  for (uint64_t i = 0; i < 5; ++i) player.Push(Frame(i), 0.0, &c);
  EXPECT_EQ(c.overflow, 2u);
  EXPECT_EQ(player.size(), 3u);
  EXPECT_EQ(player.PopAny()->frame, 2u);
}

TEST(StreamPlayerTest, WithoutRealTimeFramesPlayOnArrival) {
  StreamPlayer player(Settings(false), 30.0);
  InputCounters c;
  player.Push(Frame(100), 5.0, &c);
  EXPECT_TRUE(player.Pop(5.0, &c));
  EXPECT_EQ(player.TimeToNext(5.0), 1e9);
}

}  // namespace
}  // namespace kinema::sim
