#include "model/motion/features.h"

#include <vector>

#include "msgs/smpl_skeleton.h"

namespace kinema::model {

std::string FeatureChannelName(int c) {
  const auto joint = [](int j) {
    return "joint " + std::to_string(j) + " (" + std::string(msgs::kSmplJointNames[j]) + ")";
  };
  if (c < 0 || c >= kFeatureDim) return "channel " + std::to_string(c) + " (out of range)";
  if (c < kHeadingChangeOffset) return "root velocity";
  if (c < kPositionOffset) return "heading change";
  if (c < kVelocityOffset) return "position of " + joint((c - kPositionOffset) / 3);
  if (c < kRotationOffset) return "velocity of " + joint((c - kVelocityOffset) / 3);
  return "rotation of " + joint((c - kRotationOffset) / 6);
}

FeatureMatrix FeaturesFromNpy(const NpyArray& array, const std::string& source) {
  if (array.dtype != NpyDtype::kFloat32 && array.dtype != NpyDtype::kFloat64) {
    throw CodecError(source + ": expected float32 or float64 features, got dtype " +
                     NpyDescr(array.dtype));
  }
  int64_t rows = 0, cols = 0;
  if (array.shape.size() == 2) {
    rows = array.shape[0];
    cols = array.shape[1];
  } else if (array.shape.size() == 1 && array.shape[0] == kFeatureDim) {
    rows = 1;
    cols = kFeatureDim;
  } else {
    throw CodecError(source + ": expected a 2-D array [T, " + std::to_string(kFeatureDim) +
                     "], got " + std::to_string(array.shape.size()) + " dimensions");
  }
  const std::vector<double> values = array.ToDoubles();
  FeatureMatrix features(rows, cols);
  if (!values.empty()) {
    features = Eigen::Map<const FeatureMatrix>(values.data(), rows, cols);
  }
  return features;
}

FeatureMatrix ReadFeatures(const std::string& path) { return FeaturesFromNpy(ReadNpy(path), path); }

void WriteFeatures(const std::string& path, const FeatureMatrix& features) {
  const std::vector<double> values(features.data(), features.data() + features.size());
  WriteNpy(path, {features.rows(), features.cols()}, values);
}

}  // namespace kinema::model
