#include "model/torch/torch_runtime.h"

#include <gtest/gtest.h>

#include <stdexcept>
#include <thread>

namespace kinema::model {
namespace {

TEST(TorchRuntimeTest, ExplicitThreadCountTakesEffect) {
  // LibTorch starts with one intra-op thread on these machines; the configured count must
  // both be reported and actually run work.
  EXPECT_EQ(ApplyTorchRuntime({2}), 2);
  EXPECT_EQ(IntraOpThreads(), 2);
  EXPECT_EQ(MeasureParallelWorkers(), 2);

  EXPECT_EQ(ApplyTorchRuntime({1}), 1);
  EXPECT_EQ(MeasureParallelWorkers(), 1);
}

TEST(TorchRuntimeTest, ZeroMeansAllCores) {
  const int cores = static_cast<int>(std::thread::hardware_concurrency());
  EXPECT_EQ(ApplyTorchRuntime({0}), cores);
  EXPECT_EQ(MeasureParallelWorkers(), cores);
}

TEST(TorchRuntimeTest, NegativeThreadCountIsRejected) {
  EXPECT_THROW(ApplyTorchRuntime({-1}), std::invalid_argument);
}

TEST(TorchRuntimeTest, LinearLayerMatchesDoubleLoop) {
  ApplyTorchRuntime({2});
  // float32 accumulation over 1792 terms of size ~1/sqrt(1792): errors of order 1e-6.
  const LinearLayerCheck r = RunLinearLayerCheck(1792, 1792, 2, 3);
  EXPECT_LT(r.max_abs_error, 1e-4);
  EXPECT_GT(r.milliseconds, 0.0);
}

TEST(TorchRuntimeTest, LinearLayerRejectsBadSizes) {
  EXPECT_THROW(RunLinearLayerCheck(0, 4, 1, 1), std::invalid_argument);
  EXPECT_THROW(RunLinearLayerCheck(4, 4, 1, 0), std::invalid_argument);
}

TEST(TorchRuntimeTest, VersionIsDebian12s) { EXPECT_EQ(TorchVersion().rfind("1.13", 0), 0u); }

}  // namespace
}  // namespace kinema::model
