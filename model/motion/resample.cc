#include "model/motion/resample.h"

#include <cmath>
#include <string>

#include "model/motion/features.h"
#include "model/motion/rotation.h"

namespace kinema::model {
namespace {

SmplPose Interpolate(const SmplPose& a, const SmplPose& b, double t) {
  SmplPose out;
  out.root_position = (1.0 - t) * a.root_position + t * b.root_position;
  for (int j = 0; j < kJointCount; ++j) {
    out.local_quaternions[j] = Slerp(a.local_quaternions[j], b.local_quaternions[j], t);
    out.local_rotations[j] = out.local_quaternions[j].toRotationMatrix();
    out.positions[j] = (1.0 - t) * a.positions[j] + t * b.positions[j];
    out.fk_positions[j] = (1.0 - t) * a.fk_positions[j] + t * b.fk_positions[j];
  }
  out.root_orientation = out.local_rotations[0];
  return out;
}

}  // namespace

std::vector<SmplPose> ResampleMotion(const std::vector<SmplPose>& poses, double fps_in,
                                     double fps_out) {
  if (poses.empty()) throw CodecError("ResampleMotion: expected at least 1 frame, got 0");
  if (!(std::isfinite(fps_in) && fps_in > 0.0 && std::isfinite(fps_out) && fps_out > 0.0)) {
    throw CodecError("ResampleMotion: frame rates must be finite and > 0, got " +
                     std::to_string(fps_in) + " -> " + std::to_string(fps_out));
  }
  const double last = static_cast<double>(poses.size() - 1);
  // The small tolerance keeps exact ratios from losing their last frame to rounding.
  const double count = std::floor(last * fps_out / fps_in + 1e-9) + 1.0;
  if (count > 1e8) {
    throw CodecError("ResampleMotion: " + std::to_string(poses.size()) + " frames at " +
                     std::to_string(fps_in) + " -> " + std::to_string(fps_out) +
                     " fps would make more than 1e8 frames");
  }
  std::vector<SmplPose> out(static_cast<size_t>(count));
  for (size_t k = 0; k < out.size(); ++k) {
    const double time = std::min(static_cast<double>(k) * fps_in / fps_out, last);
    double base = std::floor(time + 1e-9);
    double t = time - base;
    if (t < 1e-9 || base >= last) {
      out[k] = poses[static_cast<size_t>(std::min(base, last))];
    } else {
      const size_t i = static_cast<size_t>(base);
      out[k] = Interpolate(poses[i], poses[i + 1], t);
    }
  }
  return out;
}

}  // namespace kinema::model
