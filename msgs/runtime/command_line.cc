#include "msgs/runtime/command_line.h"

namespace kinema::msgs {

void AddCommonOptions(CLI::App& app, CommonOptions* options) {
  app.add_option("--config", options->config_path, "YAML configuration file")
      ->check(CLI::ExistingFile);
  app.add_option(
      "--set", options->overrides,
      "override a configuration key, e.g. --set network.pub_endpoint=tcp://127.0.0.1:7000"
      " (repeatable)");
  app.add_option("--log-level", options->log_level, "trace, debug, info, warn or error")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error"}));
}

}  // namespace kinema::msgs
