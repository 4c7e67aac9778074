// PackedLinear against a double-precision y = x . W^T + b computed here: float32 exactly up to
// float rounding, bfloat16, float16 and int8 against the same reference over their dequantised
// weights, at the layer shapes the model uses and odd ones (partial panels, one row, one input),
// with strides, bias, accumulate, 1 and 2 threads, and both the AVX-512 and the portable kernel.
#include "model/kernels/packed_linear.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

namespace kinema::model::kernels {
namespace {

constexpr float kSentinel = 12345.0f;  // in the stride padding of y: must survive every call

std::vector<float> RandomValues(size_t count, uint32_t seed, float scale = 1.0f) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> uniform(-scale, scale);
  std::vector<float> values(count);
  for (float& v : values) v = uniform(rng);
  return values;
}

enum class Path { kDefault, kPortable };

struct Call {
  int rows = 1;
  int ldx = 0;  // 0: in_features
  int ldy = 0;  // 0: out_features
  bool bias = false;
  bool accumulate = false;
  int threads = 1;
  Path path = Path::kDefault;
};

struct Outcome {
  std::vector<float> y;           // [rows, ldy] as Apply left it
  std::vector<double> reference;  // [rows, out]
  std::vector<double> magnitude;  // [rows, out]: sum_k |x w| + |b| + |y0|, the error scale
};

// Runs one Apply on random x (and y0 for accumulate) and the double reference over `weight`
// (the dequantised weights for bfloat16 / int8).
Outcome RunCase(const PackedLinear& linear, const std::vector<float>& weight, const Call& call,
                uint32_t seed = 7) {
  const int in = linear.in_features();
  const int out = linear.out_features();
  const int ldx = call.ldx > 0 ? call.ldx : in;
  const int ldy = call.ldy > 0 ? call.ldy : out;
  const std::vector<float> x = RandomValues(static_cast<size_t>(call.rows) * ldx, seed);
  const std::vector<float> bias = RandomValues(out, seed + 1);
  const std::vector<float> y0 = RandomValues(static_cast<size_t>(call.rows) * ldy, seed + 2);

  Outcome result;
  result.y.assign(static_cast<size_t>(call.rows) * ldy, kSentinel);
  for (int r = 0; r < call.rows; ++r) {
    for (int o = 0; o < out; ++o) {
      result.y[static_cast<size_t>(r) * ldy + o] =
          call.accumulate ? y0[static_cast<size_t>(r) * ldy + o] : -999.0f;
    }
  }
  const float* b = call.bias ? bias.data() : nullptr;
  if (call.path == Path::kPortable) {
    detail::ApplyPortable(linear, x.data(), call.rows, ldx, result.y.data(), ldy, b, call.threads,
                          call.accumulate);
  } else {
    linear.Apply(x.data(), call.rows, ldx, result.y.data(), ldy, b, call.threads, call.accumulate);
  }

  result.reference.resize(static_cast<size_t>(call.rows) * out);
  result.magnitude.resize(result.reference.size());
  for (int r = 0; r < call.rows; ++r) {
    for (int o = 0; o < out; ++o) {
      double sum = 0.0;
      double magnitude = 0.0;
      for (int k = 0; k < in; ++k) {
        const double term = static_cast<double>(x[static_cast<size_t>(r) * ldx + k]) *
                            weight[static_cast<size_t>(o) * in + k];
        sum += term;
        magnitude += std::abs(term);
      }
      if (call.bias) {
        sum += bias[o];
        magnitude += std::abs(bias[o]);
      }
      if (call.accumulate) {
        sum += y0[static_cast<size_t>(r) * ldy + o];
        magnitude += std::abs(y0[static_cast<size_t>(r) * ldy + o]);
      }
      result.reference[static_cast<size_t>(r) * out + o] = sum;
      result.magnitude[static_cast<size_t>(r) * out + o] = magnitude;
    }
  }
  return result;
}

// Every entry within 1e-5 of its magnitude scale, and the stride padding untouched.
void ExpectMatches(const Outcome& outcome, int out, const Call& call, const std::string& what) {
  const int ldy = call.ldy > 0 ? call.ldy : out;
  int reported = 0;
  for (int r = 0; r < call.rows; ++r) {
    for (int c = 0; c < ldy; ++c) {
      const float got = outcome.y[static_cast<size_t>(r) * ldy + c];
      if (c >= out) {
        if (got != kSentinel && reported++ < 5) {
          ADD_FAILURE() << what << ": wrote into the stride padding at row " << r << " col " << c;
        }
        continue;
      }
      const double want = outcome.reference[static_cast<size_t>(r) * out + c];
      const double tolerance = 1e-5 * outcome.magnitude[static_cast<size_t>(r) * out + c] + 1e-30;
      if (!(std::abs(got - want) <= tolerance) && reported++ < 5) {
        ADD_FAILURE() << what << ": y[" << r << ", " << c << "] = " << got << ", reference " << want
                      << " (tolerance " << tolerance << ")";
      }
    }
  }
}

std::string Describe(const PackedLinear& linear, const Call& call) {
  return std::string(WeightPrecisionName(linear.precision())) + " " +
         std::to_string(linear.out_features()) + "x" + std::to_string(linear.in_features()) +
         " rows=" + std::to_string(call.rows) + " ldx=" + std::to_string(call.ldx) +
         " ldy=" + std::to_string(call.ldy) + " bias=" + std::to_string(call.bias) +
         " accumulate=" + std::to_string(call.accumulate) +
         " threads=" + std::to_string(call.threads) +
         (call.path == Path::kPortable ? " portable" : " default");
}

struct Shape {
  int out;
  int in;
};

// The model's layers (1792x1792, 2304x768), thin and odd ones (partial panels, in = 1).
const Shape kShapes[] = {{1792, 1792}, {2304, 768}, {16, 1792}, {1792, 16},
                         {37, 53},     {1, 1},      {33, 5},    {64, 1}};

// Checks every precision on every shape and row count with both kernels, and bias, strides
// and accumulate on a subset.
void CheckAllShapes(WeightPrecision precision) {
  for (const Shape& shape : kShapes) {
    const std::vector<float> weight =
        RandomValues(static_cast<size_t>(shape.out) * shape.in, shape.out * 31 + shape.in);
    const PackedLinear linear(weight.data(), shape.out, shape.in, precision);
    const std::vector<float> held = linear.Dequantized();
    const bool big = static_cast<int64_t>(shape.out) * shape.in > 100000;
    for (int rows : {1, 2, 3, 5, 8, 17, 100}) {
      if (big && rows == 100) continue;  // (the reference would take seconds)
      for (Path path : {Path::kDefault, Path::kPortable}) {
        Call call;
        call.rows = rows;
        call.path = path;
        call.bias = rows % 2 == 1;
        call.accumulate = rows == 3 || rows == 8 || rows == 100;
        call.threads = rows == 2 || rows == 17 ? 2 : 1;
        if (rows == 5 || rows == 17) {
          call.ldx = shape.in + 3;
          call.ldy = shape.out + 5;
        }
        const Outcome outcome = RunCase(linear, held, call);
        ExpectMatches(outcome, shape.out, call, Describe(linear, call));
      }
    }
  }
}

TEST(PackedLinearTest, NamesAndParsingRoundTrip) {
  for (WeightPrecision p : {WeightPrecision::kFloat32, WeightPrecision::kBFloat16,
                            WeightPrecision::kInt8, WeightPrecision::kFloat16}) {
    EXPECT_EQ(ParseWeightPrecision(WeightPrecisionName(p)), p);
  }
  EXPECT_STREQ(WeightPrecisionName(WeightPrecision::kFloat32), "float32");
  EXPECT_STREQ(WeightPrecisionName(WeightPrecision::kBFloat16), "bfloat16");
  EXPECT_STREQ(WeightPrecisionName(WeightPrecision::kInt8), "int8");
  EXPECT_STREQ(WeightPrecisionName(WeightPrecision::kFloat16), "float16");
  try {
    ParseWeightPrecision("fp16");
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("'fp16'"), std::string::npos) << message;
    EXPECT_NE(message.find("float32, bfloat16, int8 or float16"), std::string::npos) << message;
  }
}

TEST(PackedLinearTest, Float32MatchesTheDoubleReference) {
  CheckAllShapes(WeightPrecision::kFloat32);
}

TEST(PackedLinearTest, Float32HoldsTheWeightsExactly) {
  const std::vector<float> weight = RandomValues(37 * 53, 3);
  const PackedLinear linear(weight.data(), 37, 53, WeightPrecision::kFloat32);
  EXPECT_EQ(linear.Dequantized(), weight);
  EXPECT_TRUE(linear.Scales().empty());
}

TEST(PackedLinearTest, BFloat16RoundsToNearestEven) {
  const auto bits_of = [](uint32_t float_bits) {
    float value;
    std::memcpy(&value, &float_bits, sizeof(value));
    return FloatToBFloat16(value);
  };
  EXPECT_EQ(FloatToBFloat16(1.0f), 0x3f80);
  EXPECT_EQ(FloatToBFloat16(-2.0f), 0xc000);
  EXPECT_EQ(bits_of(0x3f808000), 0x3f80);  // 1 + 2^-8: a tie, down to the even 1.0
  EXPECT_EQ(bits_of(0x3f818000), 0x3f82);  // 1 + 3 * 2^-8: a tie, up to the even neighbour
  EXPECT_EQ(bits_of(0x3f808001), 0x3f81);  // just above the tie: up
  EXPECT_EQ(bits_of(0x3f817fff), 0x3f81);  // just below the tie: down
  EXPECT_EQ(bits_of(0xbf808000), 0xbf80);  // sign-symmetric
  EXPECT_EQ(bits_of(0x00008000), 0x0000);  // subnormal tie to even (zero)
  EXPECT_EQ(bits_of(0x00018000), 0x0002);
  EXPECT_EQ(bits_of(0x7f7fffff), 0x7f80);  // FLT_MAX is past the last bf16's half-way: inf
  EXPECT_EQ(FloatToBFloat16(std::numeric_limits<float>::infinity()), 0x7f80);
  EXPECT_TRUE(std::isnan(BFloat16ToFloat(FloatToBFloat16(std::nanf("")))));
  EXPECT_EQ(BFloat16ToFloat(0x3f81), 1.0078125f);

  // The packing holds exactly these roundings (including in a partial last panel).
  const std::vector<float> weight = RandomValues(37 * 53, 4);
  const PackedLinear linear(weight.data(), 37, 53, WeightPrecision::kBFloat16);
  const std::vector<float> held = linear.Dequantized();
  ASSERT_EQ(held.size(), weight.size());
  for (size_t i = 0; i < weight.size(); ++i) {
    ASSERT_EQ(held[i], BFloat16ToFloat(FloatToBFloat16(weight[i]))) << "weight " << i;
  }
}

TEST(PackedLinearTest, BFloat16MatchesTheReferenceOverItsRoundedWeights) {
  CheckAllShapes(WeightPrecision::kBFloat16);
}

TEST(PackedLinearTest, Float16RoundsToNearestEven) {
  const auto bits_of = [](uint32_t float_bits) {
    float value;
    std::memcpy(&value, &float_bits, sizeof(value));
    return FloatToFloat16(value);
  };
  EXPECT_EQ(FloatToFloat16(1.0f), 0x3c00);
  EXPECT_EQ(FloatToFloat16(-2.0f), 0xc000);
  EXPECT_EQ(FloatToFloat16(65504.0f), 0x7bff);  // the largest half
  EXPECT_EQ(bits_of(0x3f801000), 0x3c00);       // 1 + 2^-11: a tie, down to the even 1.0
  EXPECT_EQ(bits_of(0x3f803000), 0x3c02);       // 1 + 3 * 2^-11: a tie, up to the even one
  EXPECT_EQ(bits_of(0x3f801001), 0x3c01);       // just above the tie: up
  EXPECT_EQ(bits_of(0x3f800fff), 0x3c00);       // just below the tie: down
  EXPECT_EQ(bits_of(0xbf801000), 0xbc00);       // sign-symmetric
  EXPECT_EQ(FloatToFloat16(65519.0f), 0x7bff);  // below the half-way to 2^16: finite
  EXPECT_EQ(FloatToFloat16(65520.0f), 0x7c00);  // the half-way ties to even: infinity
  EXPECT_EQ(FloatToFloat16(std::numeric_limits<float>::infinity()), 0x7c00);
  EXPECT_EQ(FloatToFloat16(std::ldexp(1.0f, -24)), 0x0001);     // the smallest subnormal
  EXPECT_EQ(FloatToFloat16(std::ldexp(1.0f, -25)), 0x0000);     // its half: a tie, to zero
  EXPECT_EQ(FloatToFloat16(std::ldexp(3.0f, -25)), 0x0002);     // 1.5 units: a tie, up to 2
  EXPECT_EQ(FloatToFloat16(std::ldexp(1023.5f, -24)), 0x0400);  // rounds up into the normals
  EXPECT_TRUE(std::isnan(Float16ToFloat(FloatToFloat16(std::nanf("")))));
  EXPECT_EQ(Float16ToFloat(0x3c01), 1.0009765625f);
  EXPECT_EQ(Float16ToFloat(0x0001), std::ldexp(1.0f, -24));
  EXPECT_EQ(Float16ToFloat(0xfc00), -std::numeric_limits<float>::infinity());
  // Every finite half survives the round trip through float.
  for (uint32_t h = 0; h < 0x10000; ++h) {
    if ((h & 0x7c00u) == 0x7c00u) continue;  // infinities and NaNs
    ASSERT_EQ(FloatToFloat16(Float16ToFloat(static_cast<uint16_t>(h))), h) << std::hex << h;
  }

  const std::vector<float> weight = RandomValues(37 * 53, 4);
  const PackedLinear linear(weight.data(), 37, 53, WeightPrecision::kFloat16);
  const std::vector<float> held = linear.Dequantized();
  ASSERT_EQ(held.size(), weight.size());
  for (size_t i = 0; i < weight.size(); ++i) {
    ASSERT_EQ(held[i], Float16ToFloat(FloatToFloat16(weight[i]))) << "weight " << i;
  }
}

TEST(PackedLinearTest, Float16MatchesTheReferenceOverItsRoundedWeights) {
  CheckAllShapes(WeightPrecision::kFloat16);
}

TEST(PackedLinearTest, Int8QuantisesPerOutputChannel) {
  const int out = 37;
  const int in = 53;
  std::vector<float> weight = RandomValues(static_cast<size_t>(out) * in, 5);
  for (int k = 0; k < in; ++k) weight[5 * in + k] *= 1000.0f;  // rows with very different
  for (int k = 0; k < in; ++k) weight[6 * in + k] *= 1e-3f;    // ranges get their own scales
  for (int k = 0; k < in; ++k) weight[7 * in + k] = 0.0f;      // an all-zero row
  const PackedLinear linear(weight.data(), out, in, WeightPrecision::kInt8);
  const std::vector<float> scales = linear.Scales();
  const std::vector<float> held = linear.Dequantized();
  ASSERT_EQ(scales.size(), static_cast<size_t>(out));
  for (int o = 0; o < out; ++o) {
    float max_abs = 0.0f;
    for (int k = 0; k < in; ++k) max_abs = std::max(max_abs, std::abs(weight[o * in + k]));
    EXPECT_FLOAT_EQ(scales[o], max_abs / 127.0f) << "row " << o;
    for (int k = 0; k < in; ++k) {
      const float w = weight[o * in + k];
      const float q = held[o * in + k];
      EXPECT_LE(std::abs(q - w), scales[o] * (0.5f + 2e-5f)) << "[" << o << ", " << k << "]";
      if (scales[o] > 0) {
        const float level = q / scales[o];
        EXPECT_NEAR(level, std::round(level), 1e-3) << "[" << o << ", " << k << "]";
        EXPECT_LE(std::abs(level), 127.0f + 1e-3f);
      }
    }
  }
  EXPECT_EQ(scales[7], 0.0f);

  // The zero row gives exact zeros (no 0/0), or exactly the bias.
  const std::vector<float> x = RandomValues(3 * in, 6);
  const std::vector<float> bias = RandomValues(out, 7);
  std::vector<float> y(3 * out);
  for (Path path : {Path::kDefault, Path::kPortable}) {
    for (const float* b : {static_cast<const float*>(nullptr), bias.data()}) {
      if (path == Path::kPortable) {
        detail::ApplyPortable(linear, x.data(), 3, in, y.data(), out, b, 1, false);
      } else {
        linear.Apply(x.data(), 3, in, y.data(), out, b, 1);
      }
      for (int r = 0; r < 3; ++r) {
        EXPECT_EQ(y[r * out + 7], b ? b[7] : 0.0f);
        for (int o = 0; o < out; ++o) EXPECT_TRUE(std::isfinite(y[r * out + o]));
      }
    }
  }
}

TEST(PackedLinearTest, Int8MatchesTheReferenceOverItsDequantisedWeights) {
  CheckAllShapes(WeightPrecision::kInt8);
}

TEST(PackedLinearTest, Int8RejectsNonFiniteWeights) {
  std::vector<float> weight(4 * 3, 1.0f);
  weight[7] = std::numeric_limits<float>::infinity();
  try {
    PackedLinear(weight.data(), 4, 3, WeightPrecision::kInt8);
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("[2, 1]"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(PackedLinear(weight.data(), 4, 3, WeightPrecision::kFloat32));
}

TEST(PackedLinearTest, TwoThreadsGiveTheSameBitsAsOne) {
  for (WeightPrecision precision : {WeightPrecision::kFloat32, WeightPrecision::kBFloat16,
                                    WeightPrecision::kInt8, WeightPrecision::kFloat16}) {
    for (const Shape& shape :
         {Shape{1792, 1792}, Shape{2304, 768}, Shape{1800, 1500}, Shape{200, 300}}) {
      const std::vector<float> weight = RandomValues(static_cast<size_t>(shape.out) * shape.in, 11);
      const PackedLinear linear(weight.data(), shape.out, shape.in, precision);
      for (int rows : {1, 2, 8, 20}) {
        const std::vector<float> x = RandomValues(static_cast<size_t>(rows) * shape.in, 12);
        std::vector<float> one(static_cast<size_t>(rows) * shape.out);
        std::vector<float> two(one.size());
        linear.Apply(x.data(), rows, shape.in, one.data(), shape.out, nullptr, 1);
        linear.Apply(x.data(), rows, shape.in, two.data(), shape.out, nullptr, 2);
        EXPECT_EQ(std::memcmp(one.data(), two.data(), sizeof(float) * one.size()), 0)
            << WeightPrecisionName(precision) << " " << shape.out << "x" << shape.in
            << " rows=" << rows;
        // More threads than panels is fine too.
        linear.Apply(x.data(), rows, shape.in, two.data(), shape.out, nullptr, 64);
        EXPECT_EQ(std::memcmp(one.data(), two.data(), sizeof(float) * one.size()), 0);
      }
    }
  }
}

TEST(PackedLinearTest, PortableKernelAgreesWithAvx512) {
  if (!HasAvx512()) GTEST_SKIP() << "this CPU has no AVX-512: Apply already is the portable path";
  for (WeightPrecision precision : {WeightPrecision::kFloat32, WeightPrecision::kBFloat16,
                                    WeightPrecision::kInt8, WeightPrecision::kFloat16}) {
    const std::vector<float> weight = RandomValues(300 * 77, 13);
    const PackedLinear linear(weight.data(), 300, 77, precision);
    for (int rows : {1, 2, 3, 4, 7, 8, 9, 33}) {
      const std::vector<float> x = RandomValues(static_cast<size_t>(rows) * 77, 14);
      const std::vector<float> bias = RandomValues(300, 15);
      std::vector<float> fast(static_cast<size_t>(rows) * 300);
      std::vector<float> portable(fast.size());
      linear.Apply(x.data(), rows, 77, fast.data(), 300, bias.data(), 2);
      detail::ApplyPortable(linear, x.data(), rows, 77, portable.data(), 300, bias.data(), 2,
                            false);
      for (size_t i = 0; i < fast.size(); ++i) {
        // Values are O(1..10); the two differ only in rounding (FMA, summation order).
        ASSERT_NEAR(fast[i], portable[i], 1e-4f)
            << WeightPrecisionName(precision) << " rows=" << rows << " at " << i;
      }
    }
  }
}

TEST(PackedLinearTest, WeightBytesCountWhatOneCallReads) {
  const std::vector<float> big = RandomValues(1792 * 1792, 16);
  EXPECT_EQ(PackedLinear(big.data(), 1792, 1792, WeightPrecision::kFloat32).weight_bytes(),
            1792u * 1792u * 4u);
  EXPECT_EQ(PackedLinear(big.data(), 1792, 1792, WeightPrecision::kBFloat16).weight_bytes(),
            1792u * 1792u * 2u);
  EXPECT_EQ(PackedLinear(big.data(), 1792, 1792, WeightPrecision::kInt8).weight_bytes(),
            1792u * 1792u + 1792u * 4u);
  EXPECT_EQ(PackedLinear(big.data(), 1792, 1792, WeightPrecision::kFloat16).weight_bytes(),
            1792u * 1792u * 2u);
  // 37 columns are two panels of 32: 64 padded columns.
  const std::vector<float> odd = RandomValues(37 * 53, 17);
  EXPECT_EQ(PackedLinear(odd.data(), 37, 53, WeightPrecision::kFloat32).weight_bytes(),
            64u * 53u * 4u);
  EXPECT_EQ(PackedLinear(odd.data(), 37, 53, WeightPrecision::kBFloat16).weight_bytes(),
            64u * 53u * 2u);
  EXPECT_EQ(PackedLinear(odd.data(), 37, 53, WeightPrecision::kInt8).weight_bytes(),
            64u * 53u + 64u * 4u);
  EXPECT_EQ(PackedLinear().weight_bytes(), 0u);
}

// Expects std::invalid_argument whose message contains `needle`.
template <typename F>
void ExpectInvalid(F&& f, const std::string& needle) {
  try {
    f();
    ADD_FAILURE() << "no exception (expected one naming " << needle << ")";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(PackedLinearTest, BadArgumentsThrowNamingTheArgument) {
  const std::vector<float> weight = RandomValues(8 * 6, 18);
  ExpectInvalid([] { PackedLinear(nullptr, 8, 6, WeightPrecision::kFloat32); }, "weight");
  ExpectInvalid([&] { PackedLinear(weight.data(), 0, 6, WeightPrecision::kFloat32); },
                "out_features must be positive, got 0");
  ExpectInvalid([&] { PackedLinear(weight.data(), 8, -1, WeightPrecision::kBFloat16); },
                "in_features must be positive, got -1");

  const PackedLinear linear(weight.data(), 8, 6, WeightPrecision::kFloat32);
  std::vector<float> x(4 * 6);
  std::vector<float> y(4 * 8);
  ExpectInvalid([&] { linear.Apply(nullptr, 4, 6, y.data(), 8, nullptr, 1); }, "x is null");
  ExpectInvalid([&] { linear.Apply(x.data(), 4, 6, nullptr, 8, nullptr, 1); }, "y is null");
  ExpectInvalid([&] { linear.Apply(x.data(), 0, 6, y.data(), 8, nullptr, 1); },
                "rows must be positive, got 0");
  ExpectInvalid([&] { linear.Apply(x.data(), 4, 5, y.data(), 8, nullptr, 1); },
                "ldx must be >= in_features (6), got 5");
  ExpectInvalid([&] { linear.Apply(x.data(), 4, 6, y.data(), 7, nullptr, 1); },
                "ldy must be >= out_features (8), got 7");
  ExpectInvalid(
      [&] { detail::ApplyPortable(linear, x.data(), 4, 2, y.data(), 8, nullptr, 1, false); },
      "ldx");

  const PackedLinear empty;
  EXPECT_EQ(empty.in_features(), 0);
  EXPECT_THROW(empty.Apply(x.data(), 4, 6, y.data(), 8, nullptr, 1), std::logic_error);
}

TEST(PackedLinearTest, CopiesShareThePackedWeights) {
  const std::vector<float> weight = RandomValues(40 * 10, 19);
  PackedLinear copy;
  {
    const PackedLinear original(weight.data(), 40, 10, WeightPrecision::kInt8);
    copy = original;
  }
  const std::vector<float> x = RandomValues(10, 20);
  std::vector<float> y(40);
  copy.Apply(x.data(), 1, 10, y.data(), 40, nullptr, 1);
  const std::vector<float> held = copy.Dequantized();
  for (int o = 0; o < 40; ++o) {
    double want = 0.0;
    for (int k = 0; k < 10; ++k) want += static_cast<double>(held[o * 10 + k]) * x[k];
    EXPECT_NEAR(y[o], want, 1e-5);
  }
}

}  // namespace
}  // namespace kinema::model::kernels
