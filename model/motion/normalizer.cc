#include "model/motion/normalizer.h"

#include <cmath>
#include <utility>
#include <vector>

namespace kinema::model {
namespace {

void CheckStatistic(const Eigen::RowVectorXd& values, const char* what, bool positive) {
  if (values.size() != kFeatureDim) {
    throw CodecError(std::string("FeatureNormalizer: expected ") + std::to_string(kFeatureDim) +
                     " " + what + " values, got " + std::to_string(values.size()));
  }
  for (int c = 0; c < kFeatureDim; ++c) {
    const double v = values[c];
    if (!std::isfinite(v) || (positive && !(v > 0.0))) {
      throw CodecError(std::string("FeatureNormalizer: ") + what + "[" + std::to_string(c) + "] (" +
                       FeatureChannelName(c) + ") must be finite" + (positive ? " and > 0" : "") +
                       ", got " + std::to_string(v));
    }
  }
}

Eigen::RowVectorXd ReadStatistic(const std::string& path) {
  const NpyArray array = ReadNpy(path);
  const bool flat = array.shape == std::vector<int64_t>{kFeatureDim};
  const bool row = array.shape == std::vector<int64_t>{1, kFeatureDim};
  if (!flat && !row) {
    std::string shape;
    for (int64_t d : array.shape) shape += (shape.empty() ? "" : ", ") + std::to_string(d);
    throw CodecError(path + ": expected shape (" + std::to_string(kFeatureDim) + ",) or (1, " +
                     std::to_string(kFeatureDim) + "), got (" + shape + ")");
  }
  return FeaturesFromNpy(array, path).row(0);
}

void CheckWidth(const Eigen::Ref<FeatureMatrix>& features) {
  if (features.cols() != kFeatureDim) {
    throw CodecError("FeatureNormalizer: expected " + std::to_string(kFeatureDim) +
                     " columns, got " + std::to_string(features.cols()));
  }
}

}  // namespace

FeatureNormalizer::FeatureNormalizer(Eigen::RowVectorXd mean, Eigen::RowVectorXd stddev)
    : mean_(std::move(mean)), stddev_(std::move(stddev)) {
  CheckStatistic(mean_, "mean", false);
  CheckStatistic(stddev_, "std", true);
}

FeatureNormalizer FeatureNormalizer::FromNpy(const std::string& mean_path,
                                             const std::string& std_path) {
  return FeatureNormalizer(ReadStatistic(mean_path), ReadStatistic(std_path));
}

void FeatureNormalizer::Normalize(Eigen::Ref<FeatureMatrix> features) const {
  CheckWidth(features);
  for (Eigen::Index i = 0; i < features.rows(); ++i) {
    features.row(i) = (features.row(i) - mean_).cwiseQuotient(stddev_);
  }
}

void FeatureNormalizer::Denormalize(Eigen::Ref<FeatureMatrix> features) const {
  CheckWidth(features);
  for (Eigen::Index i = 0; i < features.rows(); ++i) {
    features.row(i) = features.row(i).cwiseProduct(stddev_) + mean_;
  }
}

}  // namespace kinema::model
