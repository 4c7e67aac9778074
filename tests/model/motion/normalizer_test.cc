#include "model/motion/normalizer.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <limits>
#include <string>

#include "tests/model/clip_data.h"

namespace kinema::model {
namespace {

using testing::DataPath;

FeatureNormalizer HumanMl3d() {
  return FeatureNormalizer::FromNpy(DataPath("humanml3d_272_mean.npy"),
                                    DataPath("humanml3d_272_std.npy"));
}

std::string TempPath(const std::string& name) {
  return "/tmp/kinema-normalizer-" + std::to_string(::getpid()) + "-" + name;
}

TEST(NormalizerTest, RealStatisticsRoundTripTheClip) {
  const FeatureNormalizer n = HumanMl3d();
  EXPECT_EQ(n.mean().size(), kFeatureDim);
  EXPECT_GT(n.stddev().minCoeff(), 0.0);
  const FeatureMatrix clip = testing::LoadClip();
  FeatureMatrix x = clip;
  n.Normalize(x);
  // By hand for one entry: (x - mean) / std.
  EXPECT_DOUBLE_EQ(x(10, 150), (clip(10, 150) - n.mean()[150]) / n.stddev()[150]);
  // A real clip normalised by the training statistics is of order 1.
  EXPECT_LT(x.cwiseAbs().mean(), 3.0);
  n.Denormalize(x);
  EXPECT_LT((x - clip).cwiseAbs().maxCoeff(), 1e-12);
  // Blocks of rows work in place too (the streaming path).
  FeatureMatrix chunk = clip;
  n.Normalize(chunk.middleRows(4, 4));
  EXPECT_EQ(chunk.row(3), clip.row(3));
  EXPECT_DOUBLE_EQ(chunk(5, 150), (clip(5, 150) - n.mean()[150]) / n.stddev()[150]);
  EXPECT_EQ(chunk.row(8), clip.row(8));
}

TEST(NormalizerTest, BadStatisticsAreClearErrors) {
  const Eigen::RowVectorXd ones = Eigen::RowVectorXd::Ones(kFeatureDim);
  EXPECT_THROW(FeatureNormalizer(Eigen::RowVectorXd::Zero(271), ones), CodecError);
  Eigen::RowVectorXd zero_std = ones;
  zero_std[140] = 0.0;
  try {
    FeatureNormalizer(ones, zero_std);
    ADD_FAILURE();
  } catch (const CodecError& e) {
    EXPECT_NE(std::string(e.what()).find("std[140] (rotation of joint 0 (pelvis)) must be finite "
                                         "and > 0, got 0"),
              std::string::npos)
        << e.what();
  }
  Eigen::RowVectorXd nan_mean = ones;
  nan_mean[3] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(FeatureNormalizer(nan_mean, ones), CodecError);

  const std::string wrong = TempPath("wrong.npy");
  WriteNpy(wrong, {2, 136}, std::vector<double>(272, 1.0));
  try {
    FeatureNormalizer::FromNpy(wrong, DataPath("humanml3d_272_std.npy"));
    ADD_FAILURE();
  } catch (const CodecError& e) {
    EXPECT_NE(std::string(e.what()).find("expected shape (272,) or (1, 272), got (2, 136)"),
              std::string::npos)
        << e.what();
  }
  std::remove(wrong.c_str());
  EXPECT_THROW(FeatureNormalizer::FromNpy("/nonexistent/mean.npy", wrong), NpyError);
  FeatureMatrix narrow = FeatureMatrix::Zero(3, 10);
  EXPECT_THROW(HumanMl3d().Normalize(narrow), CodecError);
}

}  // namespace
}  // namespace kinema::model
