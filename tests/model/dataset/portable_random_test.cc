// The portable random number generator: the engine is the standard's mt19937_64, the transforms
// are ours, and streams are independent of each other and of the order they are used in.
#include "model/dataset/portable_random.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <vector>

namespace kinema::model {
namespace {

TEST(RngTest, EngineIsTheStandardMersenneTwister) {
  // [rand.predef]: the 10000th invocation of a default-constructed mt19937_64 gives this value.
  Rng rng(5489u);
  uint64_t x = 0;
  for (int i = 0; i < 10000; ++i) x = rng.NextU64();
  EXPECT_EQ(x, 9981545732273789042ull);
}

TEST(RngTest, UniformUsesTheTop53Bits) {
  Rng a(42), b(42);
  for (int i = 0; i < 1000; ++i) {
    const double u = a.Uniform();
    EXPECT_EQ(u, static_cast<double>(b.NextU64() >> 11) * 0x1.0p-53);
    EXPECT_GE(u, 0.0);
    EXPECT_LT(u, 1.0);
  }
}

TEST(RngTest, MomentsOfTheTransforms) {
  Rng rng(7);
  constexpr int kN = 200000;
  double sum = 0, sum2 = 0;
  std::vector<int> counts(6, 0);
  int heads = 0;
  for (int i = 0; i < kN; ++i) {
    const double x = rng.Normal(1.0, 2.0);
    sum += x;
    sum2 += x * x;
    ++counts[static_cast<size_t>(rng.UniformInt(6))];
    heads += rng.Bernoulli(0.25);
  }
  const double mean = sum / kN, var = sum2 / kN - mean * mean;
  EXPECT_NEAR(mean, 1.0, 0.02);
  EXPECT_NEAR(var, 4.0, 0.06);
  for (int c : counts) EXPECT_NEAR(c, kN / 6.0, 0.02 * kN / 6.0);
  EXPECT_NEAR(heads, 0.25 * kN, 0.01 * kN);
  for (int i = 0; i < 1000; ++i) {
    const int v = rng.UniformInt(-2, 3);
    EXPECT_GE(v, -2);
    EXPECT_LE(v, 3);
    const double t = rng.TruncatedNormal(0.0, 1.0, -0.5, 0.5);
    EXPECT_GE(t, -0.5);
    EXPECT_LE(t, 0.5);
  }
}

TEST(RngTest, StreamsAreReproducibleAndDistinct) {
  std::set<uint64_t> first;
  for (uint64_t i = 0; i < 1000; ++i) {
    Rng a = Rng::ForStream(123, i), b = Rng::ForStream(123, i);
    const uint64_t x = a.NextU64();
    EXPECT_EQ(x, b.NextU64());
    first.insert(x);
  }
  EXPECT_EQ(first.size(), 1000u);
  EXPECT_NE(Rng::ForStream(1, 0).NextU64(), Rng::ForStream(2, 0).NextU64());
  // SplitMix64 reference value (Vigna's splitmix64.c, state 0 after one step).
  EXPECT_EQ(Rng::SplitMix64(0), 0xE220A8397B1DCDAFull);
}

}  // namespace
}  // namespace kinema::model
