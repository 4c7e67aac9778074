// The cost of generation rounds and the real-time capacity derived from it: interpolation
// between calibrated sizes, rounds beyond max_batch, the moving median of real rounds, and the
// capacity's description.
#include "model/generation/round_costs.h"

#include <gtest/gtest.h>

#include <limits>
#include <stdexcept>

namespace kinema::model {
namespace {

// Calibrated at 1, 2 and 4 streams: 10, 14 and 20 ms.
RoundCosts Calibrated(int max_batch) {
  RoundCosts costs(max_batch);
  costs.SetCalibrated(1, 10);
  costs.SetCalibrated(2, 14);
  if (max_batch >= 4) costs.SetCalibrated(4, 20);
  return costs;
}

TEST(RoundCostsTest, InterpolatesBetweenCalibratedSizesAndExtrapolatesPastThem) {
  const RoundCosts costs = Calibrated(8);
  EXPECT_DOUBLE_EQ(costs.RoundMs(1), 10);
  EXPECT_DOUBLE_EQ(costs.RoundMs(2), 14);
  EXPECT_DOUBLE_EQ(costs.RoundMs(3), 17);
  EXPECT_DOUBLE_EQ(costs.RoundMs(4), 20);
  EXPECT_DOUBLE_EQ(costs.RoundMs(8), 32) << "along the last segment, 3 ms a stream";
  RoundCosts one(4);
  one.SetCalibrated(2, 12);
  EXPECT_DOUBLE_EQ(one.RoundMs(1), 6) << "below the only size: proportionally";
  EXPECT_DOUBLE_EQ(one.RoundMs(4), 24) << "past the only size: proportionally";
}

TEST(RoundCostsTest, StreamsBeyondMaxBatchTakeSeveralRounds) {
  const RoundCosts costs = Calibrated(4);
  EXPECT_DOUBLE_EQ(costs.PeriodMs(3), 17);
  EXPECT_DOUBLE_EQ(costs.PeriodMs(4), 20);
  EXPECT_DOUBLE_EQ(costs.PeriodMs(6), 20 + 14);
  EXPECT_DOUBLE_EQ(costs.PeriodMs(8), 40);
}

TEST(RoundCostsTest, RealRoundsScaleTheEstimateThroughAMovingMedian) {
  RoundCosts costs = Calibrated(8);
  costs.Record(2, 140);  // one round ten times slower: an outlier among the calibrated ones
  EXPECT_DOUBLE_EQ(costs.scale(), 1);
  for (int i = 0; i < RoundCosts::kWindow; ++i) costs.Record(i % 2 ? 1 : 3, i % 2 ? 20 : 34);
  EXPECT_DOUBLE_EQ(costs.scale(), 2) << "every round of the window took twice the estimate";
  EXPECT_DOUBLE_EQ(costs.RoundMs(4), 40);
  for (int i = 0; i < RoundCosts::kWindow / 2 + 1; ++i) costs.Record(4, 10);
  EXPECT_DOUBLE_EQ(costs.scale(), 0.5) << "the machine got faster: the median follows";
  // Sizes outside [1, max_batch] and times that are not finite are ignored.
  costs.Record(0, 1e9);
  costs.Record(9, 1e9);
  costs.Record(2, std::numeric_limits<double>::quiet_NaN());
  costs.Record(2, -1);
  EXPECT_DOUBLE_EQ(costs.scale(), 0.5);
  RoundCosts uncalibrated(8);
  uncalibrated.Record(1, 50);
  EXPECT_FALSE(uncalibrated.calibrated());
  EXPECT_DOUBLE_EQ(uncalibrated.scale(), 1);
}

TEST(RoundCostsTest, CapacityIsTheLargestCountServedInRealTime) {
  const RoundCosts costs = Calibrated(8);  // 10, 14, 17, 20, 23, 26, 29, 32 ms
  const double budget = 4 / 30.0 * 1000;   // 133 ms
  Capacity c = RealTimeCapacity(costs, 8, budget, 0.8);
  EXPECT_EQ(c.streams, 8);
  EXPECT_TRUE(c.real_time);
  c = RealTimeCapacity(costs, 8, 25, 0.8);  // 20 ms allowed
  EXPECT_EQ(c.streams, 4);
  EXPECT_DOUBLE_EQ(c.period_ms, 20);
  EXPECT_EQ(CapacityHeadline(c), "4 streams in real time");
  EXPECT_EQ(CapacityDetail(c), "(round of 4: 20 ms of 25 ms)");
  c = RealTimeCapacity(costs, 3, budget, 0.8);
  EXPECT_EQ(c.streams, 3) << "max_streams bounds it";
  c = RealTimeCapacity(costs, 8, 10, 0.8);  // 8 ms allowed: not even one stream
  EXPECT_EQ(c.streams, 1);
  EXPECT_FALSE(c.real_time);
  EXPECT_EQ(CapacityHeadline(c), "1 stream, not in real time");
  EXPECT_EQ(CapacityDetail(c), "(round of 1: 10 ms of 10 ms)");
  // More streams than max_batch: several rounds per latent.
  const RoundCosts small_batches = Calibrated(2);
  c = RealTimeCapacity(small_batches, 8, 50, 1.0);  // 14 ms per 2 streams: 6 streams in 42 ms
  EXPECT_EQ(c.streams, 6);
  EXPECT_EQ(CapacityDetail(c), "(3 rounds for 6 streams: 42 ms of 50 ms)");
  // Not calibrated (e.g. batch pacing): max_streams.
  EXPECT_EQ(RealTimeCapacity(RoundCosts(8), 5, budget, 0.8).streams, 5);
  Capacity batch;
  batch.streams = 8;
  batch.paced = false;
  EXPECT_EQ(CapacityHeadline(batch), "8 streams, the max_streams of batch pacing");
  EXPECT_EQ(CapacityDetail(batch), "");
}

TEST(RoundCostsTest, BadArgumentsAreErrors) {
  EXPECT_THROW(RoundCosts(0), std::invalid_argument);
  RoundCosts costs(4);
  EXPECT_THROW(costs.SetCalibrated(0, 10), std::invalid_argument);
  EXPECT_THROW(costs.SetCalibrated(5, 10), std::invalid_argument);
  EXPECT_THROW(costs.SetCalibrated(2, 0), std::invalid_argument);
  EXPECT_THROW(costs.SetCalibrated(2, std::numeric_limits<double>::infinity()),
               std::invalid_argument);
  EXPECT_THROW(costs.RoundMs(1), std::logic_error) << "not calibrated";
}

}  // namespace
}  // namespace kinema::model
