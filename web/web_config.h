// The web node's configuration: where it listens, who may use it, where the topics are
// (web/README.md, "Configuration").
#pragma once

#include <cstddef>
#include <string>

#include "msgs/runtime/config.h"
#include "msgs/topics.h"

namespace kinema::web {

struct WebConfig {
  std::string robot_mjcf;  // the robot whose geometry the page draws
  std::string bind = "127.0.0.1";
  int port = 8470;                               // 0: any free port
  bool allow_remote = false;                     // permit a bind address other than loopback
  std::string token;                             // access token; "" = none (loopback only)
  bool read_only = false;                        // no commands
  std::string root;                              // the page's files
  int max_clients = 32;                          // pages connected at once
  size_t client_queue_bytes = size_t{32} << 20;  // a page this far behind is disconnected

  std::string generation_endpoint = msgs::kGenerationPubEndpoint;
  std::string retarget_endpoint = msgs::kRetargetPubEndpoint;
  std::string sim_endpoint = msgs::kSimPubEndpoint;
  std::string command_endpoint = msgs::kGenerationCommandEndpoint;
  std::string pub_endpoint = "ipc:///tmp/kinema/web.pub";  // web/status
  double command_timeout_s = 30.0;  // a large text encoder answers in seconds under load
  double node_timeout_s = 3.0;      // a node whose last status is older is shown as lost
  double heartbeat_period_s = 1.0;
};

// Reads the keys of web/README.md from `config` (read from `config_path`: a relative robot.mjcf
// or web.token_file is relative to that file's folder). `default_root` is web.root's default.
// Throws msgs::ConfigError naming the key: an unknown key, a bad value, a bind address that is
// not loopback without web.allow_remote and a token, a token file that cannot be read.
WebConfig ParseWebConfig(const msgs::Config& config, const std::string& config_path,
                         const std::string& default_root);

// The MJCF file of `robot`: the file itself, or a robot folder (assets/robots/NAME), whose
// retarget.yaml names its model. Throws msgs::ConfigError when neither is there.
std::string RobotMjcf(const std::string& robot);

}  // namespace kinema::web
