// Test support: the command line of a kinema_generation process for tests: one LibTorch thread,
// its endpoints, a fast heartbeat (0.2 s), then `extra` arguments (e.g. more --set options).
#pragma once

#include <string>
#include <vector>

namespace kinema::testing {

inline std::vector<std::string> GenerationNodeCommand(const std::string& binary,
                                                      const std::string& model,
                                                      const std::string& pub_endpoint,
                                                      const std::string& command_endpoint,
                                                      const std::vector<std::string>& extra = {}) {
  std::vector<std::string> argv = {binary,
                                   "--model",
                                   model,
                                   "--threads",
                                   "1",
                                   "--set",
                                   "node.pub_endpoint=" + pub_endpoint,
                                   "--set",
                                   "node.command_endpoint=" + command_endpoint,
                                   "--set",
                                   "node.heartbeat_period_s=0.2"};
  argv.insert(argv.end(), extra.begin(), extra.end());
  return argv;
}

}  // namespace kinema::testing
