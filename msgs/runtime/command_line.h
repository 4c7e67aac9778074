// The command-line options every node and tool shares.
#pragma once

#include <CLI/CLI.hpp>
#include <string>
#include <vector>

namespace kinema::msgs {

// Options every node and tool takes on its command line.
struct CommonOptions {
  std::string config_path;             // --config FILE (YAML)
  std::vector<std::string> overrides;  // --set key=value, repeatable, applied after the file
  std::string log_level = "info";      // --log-level trace|debug|info|warn|error
};
void AddCommonOptions(CLI::App& app, CommonOptions* options);

}  // namespace kinema::msgs
