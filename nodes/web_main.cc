// kinema_web: the web console node (web/README.md): serves the page, bridges the topics to it.
#include <unistd.h>

#include <climits>
#include <filesystem>

#include "msgs/runtime/logging.h"
#include "msgs/runtime/program.h"
#include "web/web_node.h"

namespace {

// share/kinema/web beside the folder of this executable (build/nodes/ or PREFIX/bin/).
std::string DefaultRoot() {
  char path[PATH_MAX];
  const ssize_t n = readlink("/proc/self/exe", path, sizeof path - 1);
  if (n <= 0) return "share/kinema/web";
  const std::filesystem::path exe(std::string(path, static_cast<size_t>(n)));
  return (exe.parent_path().parent_path() / "share" / "kinema" / "web").string();
}

}  // namespace

int main(int argc, char** argv) {
  using namespace kinema;         // NOLINT: a main
  msgs::ShutdownSignal shutdown;  // first: threads inherit the blocked signals
  CLI::App app(
      "The web console: serves a page that shows the robot live in 3D and sends prompts "
      "(web/README.md).");
  msgs::CommonOptions common;
  msgs::AddCommonOptions(app, &common);
  std::string robot;
  app.add_option("--robot", robot,
                 "the robot: its MJCF, or its folder (assets/robots/NAME) whose retarget.yaml "
                 "names it (robot.mjcf)");
  bool print_config = false;
  app.add_flag("--print-config", print_config, "print the merged configuration and exit");
  app.footer(
      "Example:\n  kinema_web --robot assets/robots/unitree_g1 --set web.port=8470\n"
      "Exit status: 0 stopped by a signal, 1 error, 2 bad command line or configuration. Every "
      "config key: web/README.md.");
  return msgs::RunProgram("kinema_web", app, argc, argv, [&] {
    const msgs::Config config = msgs::Config::Load(common.config_path, common.overrides);
    if (print_config) {
      std::cout << config.Dump() << "\n";
      return 0;
    }
    web::WebConfig settings = web::ParseWebConfig(config, common.config_path, DefaultRoot());
    if (!robot.empty()) settings.robot_mjcf = web::RobotMjcf(robot);
    if (settings.robot_mjcf.empty()) {
      throw msgs::ConfigError("no robot: give --robot MJCF|FOLDER (or robot.mjcf in --config)");
    }
    if (!std::filesystem::is_regular_file(settings.root + "/index.html")) {
      throw std::runtime_error("web.root: no page in \"" + settings.root +
                               "\" (index.html): build the web_page target, or set web.root");
    }
    const auto log = msgs::MakeLogger("web", common.log_level);
    const retarget::RobotModel model = retarget::RobotModel::Load(settings.robot_mjcf);
    zmq::context_t context;
    return web::RunWebNode({context, shutdown, log}, model, settings);
  });
}
