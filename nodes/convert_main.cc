// kinema_convert: converts motion files.
//   kinema_convert bvh IN_272.npy OUT.bvh [--fps-in 30] [--fps-out F] [--mean m.npy --std s.npy]
//   kinema_convert bvh REC.kbag OUT.bvh [--stream ID] [--fps-out F]   (motion/smpl of a stream)
//   kinema_convert csv REC.kbag OUT.csv [--stream ID] [--fps F]       (robot/frame of a stream)
//   kinema_convert amass IN.npz OUT_272.npy [--fps 30] [--no-face-z]
// Exit status 0 on success, 1 when a conversion failed, 2 on a bad command line.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <optional>
#include <string>

#include "model/motion/amass.h"
#include "model/motion/bvh.h"
#include "model/motion/motion_codec.h"
#include "model/motion/normalizer.h"
#include "model/motion/resample.h"
#include "model/motion/smpl_frame_conversion.h"
#include "msgs/recorded_streams.h"
#include "retarget/batch.h"

namespace {

struct Paths {
  std::string input, output, mean, stddev, stream;
};

bool IsRecording(const std::string& path) {
  return path.size() >= 5 && path.compare(path.size() - 5, 5, ".kbag") == 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app(
      "Converts motion: 272-dim features or a recording's SMPL frames to BVH, a recording's "
      "robot frames to CSV, AMASS .npz to 272-dim features.");
  app.require_subcommand(1);
  Paths paths;
  double fps_in = 30.0, fps_out = 0.0, fps = 30.0;
  bool measure = false, reference_root = false, no_face_z = false;

  CLI::App* bvh = app.add_subcommand(
      "bvh", "272-dim features (.npy [T, 272]) or a recording's motion/smpl (.kbag) -> BVH");
  bvh->add_option("input", paths.input,
                  "features .npy (de-normalised unless --mean/--std) or recording .kbag")
      ->required()
      ->check(CLI::ExistingFile);
  bvh->add_option("--stream", paths.stream, ".kbag: the stream (default: the only one)");
  bvh->add_option("output", paths.output, "BVH file to write")->required();
  bvh->add_option("--fps-in", fps_in, "frame rate of the features (default 30)")
      ->check(CLI::PositiveNumber);
  bvh->add_option("--fps-out", fps_out, "frame rate of the BVH (default: --fps-in)")
      ->check(CLI::PositiveNumber);
  CLI::Option* fps_in_option = bvh->get_option("--fps-in");
  CLI::Option* mean = bvh->add_option("--mean", paths.mean, "mean .npy [272]: de-normalise")
                          ->check(CLI::ExistingFile);
  CLI::Option* stddev = bvh->add_option("--std", paths.stddev, "std .npy [272]: de-normalise")
                            ->check(CLI::ExistingFile);
  mean->needs(stddev);
  stddev->needs(mean);
  bvh->add_flag("--measure-skeleton", measure,
                "OFFSETs measured from frame 0's joint positions instead of the neutral skeleton");
  bvh->add_flag("--reference-root", reference_root,
                "root channels = pelvis + root OFFSET, as the 272 repository's exporter writes");

  double csv_fps = 0.0;
  CLI::App* csv = app.add_subcommand(
      "csv", "a recording's robot/frame + robot/description -> CSV (kinema_sim validate reads it)");
  csv->add_option("input", paths.input, "recording .kbag")->required()->check(CLI::ExistingFile);
  csv->add_option("output", paths.output, "CSV file to write")->required();
  csv->add_option("--stream", paths.stream, "the stream (default: the only one)");
  csv->add_option("--fps", csv_fps, "frame rate of the time column (default: the recording's)")
      ->check(CLI::PositiveNumber);

  CLI::App* amass = app.add_subcommand("amass", "AMASS .npz (SMPL-H, Z up) -> 272-dim features");
  amass->add_option("input", paths.input, "AMASS .npz")->required()->check(CLI::ExistingFile);
  amass->add_option("output", paths.output, ".npy to write, float64 [T, 272]")->required();
  amass->add_option("--fps", fps, "output frame rate (default 30, the model's)")
      ->check(CLI::PositiveNumber);
  amass->add_flag("--no-face-z", no_face_z, "keep the recorded facing of frame 0");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }

  try {
    using namespace kinema::model;
    if (csv->parsed()) {
      const kinema::msgs::RecordedRobotStream rec =
          kinema::msgs::ReadRobotStream(paths.input, paths.stream);
      const double fps_csv = csv_fps > 0.0 ? csv_fps : rec.fps;
      kinema::retarget::WriteRobotCsv(paths.output, rec.description, rec.frames, fps_csv);
      std::printf("%s: %zu frames of stream \"%s\" at %g fps, robot %s (%zu joints)\n",
                  paths.output.c_str(), rec.frames.size(), rec.stream.c_str(), fps_csv,
                  rec.description.robot.c_str(), rec.description.joint_names.size());
    } else if (bvh->parsed()) {
      std::vector<SmplPose> poses;
      if (IsRecording(paths.input)) {
        if (!paths.mean.empty() || *fps_in_option) {
          throw std::invalid_argument("--mean, --std and --fps-in apply to .npy input only");
        }
        const kinema::msgs::RecordedSmplStream rec =
            kinema::msgs::ReadSmplStream(paths.input, paths.stream);
        for (const kinema::msgs::SmplFrame& frame : rec.frames) {
          poses.push_back(SmplFrameToPose(frame));
        }
        fps_in = rec.fps;
      } else {
        if (!paths.stream.empty()) throw std::invalid_argument("--stream applies to .kbag input");
        FeatureMatrix features = ReadFeatures(paths.input);
        if (!paths.mean.empty()) {
          FeatureNormalizer::FromNpy(paths.mean, paths.stddev).Denormalize(features);
        }
        poses = DecodeSequence(features);
      }
      if (fps_out <= 0.0) fps_out = fps_in;
      if (fps_out != fps_in) poses = ResampleMotion(poses, fps_in, fps_out);
      BvhExportOptions options;
      if (measure) options.skeleton = MeasureSkeleton(poses[0]);
      options.reference_root_position = reference_root;
      WriteBvh(paths.output, poses, fps_out, options);
      std::printf("%s: %zu frames at %g fps\n", paths.output.c_str(), poses.size(), fps_out);
    } else {
      AmassImportOptions options;
      options.target_fps = fps;
      options.face_z = !no_face_z;
      const AmassMotion motion = ImportAmass(paths.input, options);
      const FeatureMatrix features = EncodeSequence(motion.poses);
      WriteFeatures(paths.output, features);
      std::printf("%s: %lld frames at %g fps (from %lld at %g fps)\n", paths.output.c_str(),
                  static_cast<long long>(features.rows()), motion.fps,
                  static_cast<long long>(motion.source_frames), motion.source_fps);
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "kinema_convert: error: %s\n", e.what());
    return 1;
  }
}
