// kinema_sim: the sim node (`run`, streaming) and the batch validator (`validate FILE`).
#include <iostream>

#include "msgs/runtime/free_memory.h"
#include "msgs/runtime/logging.h"
#include "msgs/runtime/program.h"
#include "sim/node/sim_node.h"
#include "sim/sim_settings.h"

int main(int argc, char** argv) {
  using namespace kinema;         // NOLINT: a main
  msgs::ShutdownSignal shutdown;  // first: threads inherit the blocked signals
  CLI::App app(
      "Validate robot motion in MuJoCo: kinematic checks, physics tracking, report with "
      "pictures.");
  msgs::CommonOptions common;
  msgs::AddCommonOptions(app, &common);
  std::string robot_mjcf, scene_mjcf;
  app.add_option("--robot", robot_mjcf, "robot MJCF the frames are for (robot.mjcf)")
      ->check(CLI::ExistingFile);
  app.add_option("--scene", scene_mjcf, "MJCF including the robot and a floor (robot.scene)")
      ->check(CLI::ExistingFile);
  bool print_config = false;
  app.add_flag("--print-config", print_config, "print the merged configuration and exit");

  app.add_subcommand("run", "validate robot/frame streams as they arrive (the default)");
  sim::ValidateOptions validate;
  int threads = 0;
  CLI::App* validate_cmd = app.add_subcommand(
      "validate", "validate a recording (.kbag) or a CSV file, as fast as possible");
  validate_cmd->add_option("file", validate.path, "robot/frame recording (.kbag) or CSV (.csv)")
      ->required()
      ->check(CLI::ExistingFile);
  validate_cmd->add_option("-o,--out", validate.out_dir, "write the report files here");
  validate_cmd->add_option("--stream", validate.stream, "recording: the stream to validate");
  validate_cmd->add_option("-j,--threads", threads, "stages in parallel (default: config)");
  app.require_subcommand(0, 1);
  app.footer(
      "Example:\n  kinema_sim --config assets/robots/unitree_g1/sim.yaml --robot g1.xml "
      "--scene scene.xml validate motion.csv --out report/\n"
      "Exit status: 0 success (validate: PASS), 3 validate: the verdict is FAIL, 1 error, "
      "2 bad command line or configuration. Every option and config key: sim/README.md.");
  return msgs::RunProgram("kinema_sim", app, argc, argv, [&] {
    const msgs::Config config = msgs::Config::Load(common.config_path, common.overrides);
    if (print_config) {
      std::cout << config.Dump() << "\n";
      return 0;
    }
    sim::SimSettings settings = sim::LoadSimSettings(config);
    sim::ResolveRobotFiles(common.config_path, common.overrides, &settings.robot);
    if (!robot_mjcf.empty()) settings.robot.mjcf = robot_mjcf;
    if (!scene_mjcf.empty()) settings.robot.scene = scene_mjcf;
    if (threads > 0) settings.threads = threads;
    const auto log = msgs::MakeLogger("sim", common.log_level);
    const sim::SimRobot robot = sim::SimRobot::Load(settings);
    if (*validate_cmd) return sim::RunValidate(robot, validate, std::cout, std::cerr, *log);
    msgs::ReturnLargeBlocksWhenFreed();
    zmq::context_t context;
    return sim::RunSimNode({context, shutdown, log}, robot);
  });
}
