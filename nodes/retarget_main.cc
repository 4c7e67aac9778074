// kinema_retarget: SMPL motion -> robot joint motion (retarget/README.md).
//   kinema_retarget [--config ROBOT.yaml] [--robot MJCF] [--set key=value]... run
//   kinema_retarget ... batch IN.npy|IN.npz|IN.kbag OUT.csv|OUT.npz [--npy-fps 60] [--fps 30]
//   kinema_retarget ... metrics IN [--npy-fps 60] [--fps 30] [--mirror] [--json]
#include <algorithm>
#include <cstdio>
#include <iostream>

#include "model/motion/motion_input.h"
#include "msgs/runtime/free_memory.h"
#include "msgs/runtime/logging.h"
#include "msgs/runtime/program.h"
#include "msgs/strings.h"
#include "retarget/batch.h"
#include "retarget/node/retarget_node.h"

int main(int argc, char** argv) {
  using namespace kinema;         // NOLINT: a main
  msgs::ShutdownSignal shutdown;  // first: threads inherit the blocked signals
  CLI::App app(
      "Retargets SMPL motion onto a robot (retarget/README.md): the node and two file "
      "tools.");
  msgs::CommonOptions common;
  common.config_path = KINEMA_DEFAULT_RETARGET_CONFIG;
  msgs::AddCommonOptions(app, &common);
  std::string robot;
  app.add_option("--robot", robot, "robot MJCF (overrides the config's robot.mjcf)");
  app.require_subcommand(1);
  CLI::App* run = app.add_subcommand(
      "run",
      "the node: subscribes motion/smpl (node.input_endpoints), publishes robot/description "
      "(latched), robot/frame and retarget/status on node.pub_endpoint; Ctrl-C stops it");
  std::string input, output;
  model::MotionInputOptions io;
  bool json = false;
  CLI::App* batch = app.add_subcommand("batch", "retarget a file to CSV or NPZ");
  CLI::App* metrics = app.add_subcommand("metrics", "retarget a file, print quality metrics");
  for (CLI::App* cmd : {batch, metrics}) {
    cmd->add_option("input", input, ".npy (272-dim), .npz (AMASS) or .kbag (motion/smpl)")
        ->required()
        ->check(CLI::ExistingFile);
    cmd->add_option("--npy-fps", io.npy_fps, "frame rate of a .npy (default 60, the data set's)");
    cmd->add_option("--fps", io.fps, "rate to retarget at (default 30, the model's)");
    cmd->add_flag("--mirror", io.mirror, "mirror the motion left/right first");
  }
  batch->add_option("output", output, "OUT.csv or OUT.npz")
      ->required()
      ->check([](const std::string& path) -> std::string {
        return msgs::EndsWith(path, ".csv") || msgs::EndsWith(path, ".npz")
                   ? ""
                   : "must end in .csv or .npz, got " + path;
      });
  metrics->add_flag("--json", json, "one JSON object instead of a table");
  app.footer("Exit status: 0 success, 1 failure, 2 bad command line or configuration.");
  return msgs::RunProgram("kinema_retarget", app, argc, argv, [&] {
    const auto log = msgs::MakeLogger("retarget", common.log_level);
    const msgs::Config config = msgs::Config::Load(common.config_path, common.overrides);
    const retarget::RetargetNodeConfig node_config =
        retarget::ParseNodeConfig(config, common.config_path);
    const retarget::RetargetModel model =
        retarget::RetargetModel::Load(common.config_path, common.overrides, robot);
    if (run->parsed()) {
      msgs::ReturnLargeBlocksWhenFreed();
      zmq::context_t context;
      return retarget::RunRetargetNode({context, shutdown, log}, model, node_config);
    }
    const model::MotionInput motion = model::LoadMotion(input, io);
    if (motion.damage.any()) {
      std::fprintf(stderr,
                   "kinema_retarget: warning: %s is damaged: %s; its intact records were "
                   "retargeted\n",
                   input.c_str(), msgs::DescribeDamage(motion.damage).c_str());
    }
    const retarget::BatchResult result =
        retarget::RetargetMotion(model, motion.frames, motion.fps, metrics->parsed());
    if (metrics->parsed()) {
      std::cout << (json ? retarget::MetricsJson(result.metrics) + "\n"
                         : motion.description + "\nrobot " + model.robot().name() + "\n" +
                               retarget::MetricsTable(result.metrics));
      return 0;
    }
    if (msgs::EndsWith(output, ".csv")) {
      retarget::WriteRobotCsv(output, model.robot(), result.frames, motion.fps);
    } else {
      model::WriteRobotNpz(output, model.robot().Describe().joint_names, model.robot().hash(),
                           result.frames, motion.fps);
    }
    std::printf("%s: %zu frames of %s at %g fps (%lld rejected), %.0f frames/s\n", output.c_str(),
                result.frames.size(), model.robot().name().c_str(), motion.fps,
                static_cast<long long>(result.rejected),
                result.frames.size() / std::max(result.solve_seconds, 1e-9));
    return 0;
  });
}
