// kinema_retarget: SMPL motion -> robot joint motion (README.md "Retargeting").
//   kinema_retarget [--config ROBOT.yaml] [--robot MJCF] [--set key=value]... run
//   kinema_retarget ... batch IN.npy|IN.npz|IN.kbag OUT.csv|OUT.npz [--npy-fps 60] [--fps 30]
//   kinema_retarget ... metrics IN [--npy-fps 60] [--fps 30] [--mirror] [--json]
// Exit status 0 on success, 1 on a failure (bad config, unreadable file), 2 on a bad command line.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>

#include "model/motion/motion_input.h"
#include "msgs/runtime/command_line.h"
#include "msgs/runtime/logging.h"
#include "retarget/batch.h"
#include "retarget/node/retarget_node.h"

namespace {
bool EndsWith(const std::string& s, const std::string& end) {
  return s.size() >= end.size() && s.compare(s.size() - end.size(), end.size(), end) == 0;
}
}  // namespace

int main(int argc, char** argv) {
  kinema::msgs::ShutdownSignal shutdown;  // first: threads inherit the blocked signals
  CLI::App app(
      "Retargets SMPL motion onto a robot (retarget/README.md): the node and two file tools.\n"
      "Exit status: 0 success, 1 failure (message on stderr), 2 bad command line.");
  kinema::msgs::CommonOptions common;
  common.config_path = KINEMA_DEFAULT_RETARGET_CONFIG;
  kinema::msgs::AddCommonOptions(app, &common);
  std::string robot;
  app.add_option("--robot", robot, "robot MJCF (overrides the config's robot.mjcf)");
  app.require_subcommand(1);
  CLI::App* run = app.add_subcommand(
      "run",
      "the node: subscribes motion/smpl (node.input_endpoints), publishes robot/description "
      "(latched), robot/frame and retarget/status on node.pub_endpoint; Ctrl-C stops it");
  std::string input, output;
  kinema::model::MotionInputOptions io;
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
  batch->add_option("output", output, "OUT.csv or OUT.npz")->required();
  metrics->add_flag("--json", json, "one JSON object instead of a table");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  if (batch->parsed() && !EndsWith(output, ".csv") && !EndsWith(output, ".npz")) {
    std::cerr << "kinema_retarget: output must end in .csv or .npz, got " << output << "\n";
    return 2;
  }
  try {
    const auto logger = kinema::msgs::MakeLogger("retarget", common.log_level);
    const kinema::msgs::Config config =
        kinema::msgs::Config::Load(common.config_path, common.overrides);
    const kinema::retarget::RetargetNodeConfig node_config =
        kinema::retarget::ParseNodeConfig(config, common.config_path);
    const kinema::retarget::RetargetModel model =
        kinema::retarget::RetargetModel::Load(common.config_path, common.overrides, robot);
    if (run->parsed()) {
      zmq::context_t context;
      return kinema::retarget::RunRetargetNode(context, model, node_config, logger, shutdown);
    }
    const kinema::model::MotionInput motion = kinema::model::LoadMotion(input, io);
    const kinema::retarget::BatchResult result =
        kinema::retarget::RetargetMotion(model, motion.frames, motion.fps, metrics->parsed());
    if (metrics->parsed()) {
      std::cout << (json ? kinema::retarget::MetricsJson(result.metrics) + "\n"
                         : motion.description + "\nrobot " + model.robot().name() + "\n" +
                               kinema::retarget::MetricsTable(result.metrics));
      return 0;
    }
    if (EndsWith(output, ".csv")) {
      kinema::retarget::WriteRobotCsv(output, model.robot(), result.frames, motion.fps);
    } else {
      kinema::model::WriteRobotNpz(output, model.robot().Describe().joint_names,
                                   model.robot().hash(), result.frames, motion.fps);
    }
    std::printf("%s: %zu frames of %s at %g fps (%lld rejected), %.0f frames/s\n", output.c_str(),
                result.frames.size(), model.robot().name().c_str(), motion.fps,
                static_cast<long long>(result.rejected),
                result.frames.size() / std::max(result.solve_seconds, 1e-9));
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "kinema_retarget: error: " << e.what() << "\n";
    return 1;
  }
}
