// Per-dimension normalisation of 272-dim features: normalised = (x - mean) / std, as the
// MotionStreamer checkpoints expect with the HumanML3D-272 statistics
// (../shared/data/humanml3d_272_{mean,std}.npy).
#pragma once

#include <Eigen/Core>
#include <string>

#include "model/motion/features.h"

namespace kinema::model {

// Immutable after construction; const methods are safe from any number of threads.
class FeatureNormalizer {
 public:
  // mean, stddev: [272] each. Throws CodecError if either has another size, a value is not finite,
  // or a std entry is not > 0 (the message names the dimension and its channel).
  FeatureNormalizer(Eigen::RowVectorXd mean, Eigen::RowVectorXd stddev);

  // Reads mean and std from .npy files holding 272 float32/float64 values ((272,) or (1, 272)).
  // Throws NpyError (unreadable file) or CodecError (shape, values).
  static FeatureNormalizer FromNpy(const std::string& mean_path, const std::string& std_path);

  // In place on features [T, 272]; allocation-free. Throws CodecError if cols != 272.
  void Normalize(Eigen::Ref<FeatureMatrix> features) const;
  void Denormalize(Eigen::Ref<FeatureMatrix> features) const;

  const Eigen::RowVectorXd& mean() const { return mean_; }      // [272]
  const Eigen::RowVectorXd& stddev() const { return stddev_; }  // [272], every entry > 0

 private:
  Eigen::RowVectorXd mean_;
  Eigen::RowVectorXd stddev_;
};

}  // namespace kinema::model
