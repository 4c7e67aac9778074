#include "model/motion/motion_input.h"

#include <cmath>
#include <cstring>
#include <stdexcept>

#include "model/motion/amass.h"
#include "model/motion/features.h"
#include "model/motion/motion_codec.h"
#include "model/motion/npz.h"
#include "model/motion/resample.h"
#include "model/motion/smpl_frame_conversion.h"
#include "msgs/decode_error.h"
#include "msgs/recording.h"
#include "msgs/strings.h"
#include "msgs/topics.h"

namespace kinema::model {
namespace {

std::string Rate(double fps) {
  char text[32];
  std::snprintf(text, sizeof(text), "%g fps", fps);
  return text;
}

MotionInput FromPoses(const std::vector<SmplPose>& poses, double source_fps,
                      const MotionInputOptions& options, const std::string& what) {
  const std::vector<SmplPose> resampled =
      source_fps == options.fps ? poses : ResampleMotion(poses, source_fps, options.fps);
  MotionInput input;
  input.fps = options.fps;
  input.frames.reserve(resampled.size());
  // The frames carry the motion's own body: the skeleton of its (mirrored) first frame.
  Skeleton body = NeutralSkeleton();
  if (!resampled.empty()) {
    body = MeasureSkeleton(options.mirror ? MirrorPose(resampled.front()) : resampled.front());
  }
  for (size_t i = 0; i < resampled.size(); ++i) {
    const SmplPose pose = options.mirror ? MirrorPose(resampled[i]) : resampled[i];
    input.frames.push_back(ToSmplFrame(pose, body, i, options.fps, options.stream));
  }
  if (!input.frames.empty()) input.frames.back().end_of_stream = true;
  input.description = what + ": " + std::to_string(poses.size()) + " frames at " +
                      Rate(source_fps) + " -> " + std::to_string(input.frames.size()) + " at " +
                      Rate(options.fps) + (options.mirror ? ", mirrored" : "");
  return input;
}

}  // namespace

msgs::SmplFrame ToSmplFrame(const SmplPose& pose, const Skeleton& skeleton, uint64_t index,
                            double fps, const std::string& stream) {
  msgs::SmplFrame frame;
  frame.stream = stream;
  frame.seq = index;
  frame.frame = index;
  frame.fps = static_cast<float>(fps);
  frame.t_wall_ns = static_cast<int64_t>(std::llround(1e9 * static_cast<double>(index) / fps));
  PoseToSmplFrame(pose, skeleton, &frame);
  return frame;
}

MotionInput LoadMotion(const std::string& path, const MotionInputOptions& options) {
  if (!(options.fps > 0.0) || !(options.npy_fps > 0.0)) {
    throw std::invalid_argument("frame rates must be > 0");
  }
  if (msgs::EndsWith(path, ".npy")) {
    DecoderConfig config;
    config.forward_kinematics = false;
    const std::vector<SmplPose> poses = DecodeSequence(ReadFeatures(path), config);
    return FromPoses(poses, options.npy_fps, options, path);
  }
  if (msgs::EndsWith(path, ".npz")) {
    AmassImportOptions amass;
    amass.target_fps = options.fps;
    const AmassMotion motion = ImportAmass(path, amass);
    return FromPoses(motion.poses, motion.fps, options, path);
  }
  if (msgs::EndsWith(path, ".kbag")) {
    msgs::RecordingReader reader(path);
    MotionInput input;
    while (std::optional<msgs::Record> record = reader.Next()) {
      if (record->topic != msgs::kSmplFrameTopic) {
        ++input.skipped_records;
        continue;
      }
      try {
        input.frames.push_back(msgs::DecodeSmplFrame(record->body));
      } catch (const msgs::DecodeError&) {
        ++input.skipped_records;
      }
    }
    if (!input.frames.empty() && input.frames.front().fps > 0.0f) {
      input.fps = input.frames.front().fps;
    }
    input.description = path + ": " + std::to_string(input.frames.size()) + " motion/smpl frames";
    if (input.skipped_records > 0) {
      input.description += " (" + std::to_string(input.skipped_records) + " other records skipped)";
    }
    input.damage = reader.damage();
    return input;
  }
  throw std::invalid_argument(path +
                              ": unknown motion format; expected .npy (272-dim features), .npz "
                              "(AMASS) or .kbag (a recording of motion/smpl)");
}

namespace {

NpyArray Doubles(std::vector<int64_t> shape, const std::vector<double>& values) {
  NpyArray array;
  array.shape = std::move(shape);
  array.dtype = NpyDtype::kFloat64;
  array.bytes.resize(values.size() * sizeof(double));
  std::memcpy(array.bytes.data(), values.data(), array.bytes.size());
  return array;
}

NpyArray Text(const std::string& text) {
  NpyArray array;
  array.shape = {static_cast<int64_t>(text.size())};
  array.dtype = NpyDtype::kUint8;
  array.bytes.assign(text.begin(), text.end());
  return array;
}

}  // namespace

void WriteRobotNpz(const std::string& path, const std::vector<std::string>& joint_names,
                   const std::string& model_hash, const std::vector<msgs::RobotFrame>& frames,
                   double fps) {
  const int64_t t = static_cast<int64_t>(frames.size());
  const int64_t n = static_cast<int64_t>(joint_names.size());
  std::vector<double> time, root_pos, root_quat, joint_pos, joint_vel;
  for (const msgs::RobotFrame& f : frames) {
    time.push_back(static_cast<double>(f.frame) / fps);
    root_pos.insert(root_pos.end(), f.root_position.begin(), f.root_position.end());
    root_quat.insert(root_quat.end(), f.root_orientation.begin(), f.root_orientation.end());
    joint_pos.insert(joint_pos.end(), f.joint_positions.begin(), f.joint_positions.end());
    joint_vel.insert(joint_vel.end(), f.joint_velocities.begin(), f.joint_velocities.end());
  }
  std::string names;
  for (const std::string& name : joint_names) names += (names.empty() ? "" : "\n") + name;
  WriteNpz(path, {{"time", Doubles({t}, time)},
                  {"root_pos", Doubles({t, 3}, root_pos)},
                  {"root_quat", Doubles({t, 4}, root_quat)},
                  {"joint_pos", Doubles({t, n}, joint_pos)},
                  {"joint_vel", Doubles({t, n}, joint_vel)},
                  {"fps", Doubles({}, {fps})},
                  {"joint_names", Text(names)},
                  {"model_hash", Text(model_hash)}});
}

}  // namespace kinema::model
