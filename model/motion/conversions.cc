#include "model/motion/conversions.h"

#include <cstdio>
#include <stdexcept>
#include <vector>

#include "model/motion/bvh.h"
#include "model/motion/motion_codec.h"
#include "model/motion/normalizer.h"
#include "model/motion/resample.h"
#include "model/motion/smpl_frame_conversion.h"
#include "msgs/recorded_streams.h"
#include "msgs/strings.h"

namespace kinema::model {
namespace {

// The recording's stream as poses; `fps` becomes its frame rate, `warning` says what damage to
// the file was skipped.
std::vector<SmplPose> RecordedPoses(const BvhConversion& c, double* fps, std::string* warning) {
  if (!c.mean.empty() || c.fps_in) {
    throw std::invalid_argument("--mean, --std and --fps-in apply to .npy input only");
  }
  const msgs::RecordedSmplStream recording = msgs::ReadSmplStream(c.input, c.stream);
  std::vector<SmplPose> poses;
  for (const msgs::SmplFrame& frame : recording.frames) poses.push_back(SmplFrameToPose(frame));
  *fps = recording.fps;
  if (recording.damage.any()) {
    *warning = c.input + " is damaged: " + msgs::DescribeDamage(recording.damage) +
               "; its intact records were converted";
  }
  return poses;
}

std::vector<SmplPose> FeaturePoses(const BvhConversion& c) {
  if (!c.stream.empty()) throw std::invalid_argument("--stream applies to .kbag input");
  FeatureMatrix features = ReadFeatures(c.input);
  if (!c.mean.empty()) FeatureNormalizer::FromNpy(c.mean, c.stddev).Denormalize(features);
  return DecodeSequence(features);
}

}  // namespace

std::string ConvertToBvh(const BvhConversion& c, std::string* warning) {
  warning->clear();
  double fps_in = c.fps_in.value_or(30.0);
  std::vector<SmplPose> poses =
      msgs::EndsWith(c.input, ".kbag") ? RecordedPoses(c, &fps_in, warning) : FeaturePoses(c);
  const double fps_out = c.fps_out > 0.0 ? c.fps_out : fps_in;
  if (fps_out != fps_in) poses = ResampleMotion(poses, fps_in, fps_out);
  BvhExportOptions options;
  if (c.measure_skeleton) options.skeleton = MeasureSkeleton(poses[0]);
  options.reference_root_position = c.reference_root;
  WriteBvh(c.output, poses, fps_out, options);
  char line[512];
  std::snprintf(line, sizeof(line), "%s: %zu frames at %g fps", c.output.c_str(), poses.size(),
                fps_out);
  return line;
}

std::string ConvertAmassToFeatures(const std::string& input, const std::string& output,
                                   const AmassImportOptions& options) {
  const AmassMotion motion = ImportAmass(input, options);
  const FeatureMatrix features = EncodeSequence(motion.poses);
  WriteFeatures(output, features);
  char line[512];
  std::snprintf(line, sizeof(line), "%s: %lld frames at %g fps (from %lld at %g fps)",
                output.c_str(), static_cast<long long>(features.rows()), motion.fps,
                static_cast<long long>(motion.source_frames), motion.source_fps);
  return line;
}

}  // namespace kinema::model
