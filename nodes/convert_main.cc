// kinema_convert: converts motion files (model/motion/conversions.h).
//   kinema_convert bvh IN_272.npy OUT.bvh [--fps-in 30] [--fps-out F] [--mean m.npy --std s.npy]
//   kinema_convert bvh REC.kbag OUT.bvh [--stream ID] [--fps-out F]   (motion/smpl of a stream)
//   kinema_convert csv REC.kbag OUT.csv [--stream ID] [--fps F]       (robot/frame of a stream)
//   kinema_convert amass IN.npz OUT_272.npy [--fps 30] [--no-face-z]
#include <cstdio>

#include "model/motion/conversions.h"
#include "msgs/recorded_streams.h"
#include "msgs/runtime/program.h"
#include "retarget/batch.h"

int main(int argc, char** argv) {
  using namespace kinema;  // NOLINT: a main
  CLI::App app(
      "Converts motion: 272-dim features or a recording's SMPL frames to BVH, a recording's "
      "robot frames to CSV, AMASS .npz to 272-dim features.");
  app.require_subcommand(1);
  app.footer("Exit status: 0 success, 1 a conversion failed, 2 bad command line.");
  model::BvhConversion bvh;
  double fps_in = 30.0;
  CLI::App* bvh_cmd = app.add_subcommand(
      "bvh", "272-dim features (.npy [T, 272]) or a recording's motion/smpl (.kbag) -> BVH");
  bvh_cmd
      ->add_option("input", bvh.input,
                   "features .npy (de-normalised unless --mean/--std) or recording .kbag")
      ->required()
      ->check(CLI::ExistingFile);
  bvh_cmd->add_option("--stream", bvh.stream, ".kbag: the stream (default: the only one)");
  bvh_cmd->add_option("output", bvh.output, "BVH file to write")->required();
  CLI::Option* fps_in_option =
      bvh_cmd->add_option("--fps-in", fps_in, "frame rate of the features (default 30)")
          ->check(CLI::PositiveNumber);
  bvh_cmd->add_option("--fps-out", bvh.fps_out, "frame rate of the BVH (default: --fps-in)")
      ->check(CLI::PositiveNumber);
  CLI::Option* mean = bvh_cmd->add_option("--mean", bvh.mean, "mean .npy [272]: de-normalise")
                          ->check(CLI::ExistingFile);
  CLI::Option* stddev = bvh_cmd->add_option("--std", bvh.stddev, "std .npy [272]: de-normalise")
                            ->check(CLI::ExistingFile);
  mean->needs(stddev);
  stddev->needs(mean);
  bvh_cmd->add_flag("--measure-skeleton", bvh.measure_skeleton,
                    "OFFSETs from frame 0's joint positions instead of the neutral skeleton");
  bvh_cmd->add_flag(
      "--reference-root", bvh.reference_root,
      "root channels = pelvis + root OFFSET, as the 272 repository's exporter writes");

  std::string input, output, stream;
  double csv_fps = 0.0;
  CLI::App* csv = app.add_subcommand(
      "csv", "a recording's robot/frame + robot/description -> CSV (kinema_sim validate reads it)");
  csv->add_option("input", input, "recording .kbag")->required()->check(CLI::ExistingFile);
  csv->add_option("output", output, "CSV file to write")->required();
  csv->add_option("--stream", stream, "the stream (default: the only one)");
  csv->add_option("--fps", csv_fps, "frame rate of the time column (default: the recording's)")
      ->check(CLI::PositiveNumber);

  model::AmassImportOptions amass_options;
  bool no_face_z = false;
  CLI::App* amass = app.add_subcommand("amass", "AMASS .npz (SMPL-H, Z up) -> 272-dim features");
  amass->add_option("input", input, "AMASS .npz")->required()->check(CLI::ExistingFile);
  amass->add_option("output", output, ".npy to write, float64 [T, 272]")->required();
  amass
      ->add_option("--fps", amass_options.target_fps, "output frame rate (default 30, the model's)")
      ->check(CLI::PositiveNumber);
  amass->add_flag("--no-face-z", no_face_z, "keep the recorded facing of frame 0");
  return msgs::RunProgram("kinema_convert", app, argc, argv, [&] {
    if (bvh_cmd->parsed()) {
      if (*fps_in_option) bvh.fps_in = fps_in;
      std::string warning;
      std::printf("%s\n", model::ConvertToBvh(bvh, &warning).c_str());
      if (!warning.empty()) std::fprintf(stderr, "kinema_convert: warning: %s\n", warning.c_str());
    } else if (csv->parsed()) {
      const msgs::RecordedRobotStream rec = msgs::ReadRobotStream(input, stream);
      if (rec.damage.any()) {
        std::fprintf(
            stderr,
            "kinema_convert: warning: %s is damaged: %s; its intact records were converted\n",
            input.c_str(), msgs::DescribeDamage(rec.damage).c_str());
      }
      const double fps = csv_fps > 0.0 ? csv_fps : rec.fps;
      retarget::WriteRobotCsv(output, rec.description, rec.frames, fps);
      std::printf("%s: %zu frames of stream \"%s\" at %g fps, robot %s (%zu joints)\n",
                  output.c_str(), rec.frames.size(), rec.stream.c_str(), fps,
                  rec.description.robot.c_str(), rec.description.joint_names.size());
    } else {
      amass_options.face_z = !no_face_z;
      std::printf("%s\n", model::ConvertAmassToFeatures(input, output, amass_options).c_str());
    }
    return 0;
  });
}
