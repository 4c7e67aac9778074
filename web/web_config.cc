#include "web/web_config.h"

#include <filesystem>
#include <fstream>

#include "msgs/transport.h"

namespace kinema::web {
namespace {

constexpr size_t kMinTokenBytes = 16;

void CheckToken(const std::string& token, const std::string& where) {
  if (token.size() < kMinTokenBytes) {
    throw msgs::ConfigError(where + ": the access token must have at least " +
                            std::to_string(kMinTokenBytes) + " characters, found " +
                            std::to_string(token.size()));
  }
  for (const char c : token) {
    if (c <= ' ' || c > '~' || c == ';' || c == ',' || c == '"' || c == '\\') {
      throw msgs::ConfigError(where +
                              ": the access token may hold printable ASCII characters other than "
                              "space ; , \" and \\ only");
    }
  }
}

std::string ReadTokenFile(const std::string& path, const std::string& source) {
  std::ifstream in(path);
  std::string token;
  if (!in || !std::getline(in, token)) {
    throw msgs::ConfigError(source + ": web.token_file: cannot read \"" + path + "\"");
  }
  while (!token.empty() && (token.back() == '\r' || token.back() == ' ')) token.pop_back();
  return token;
}

}  // namespace

std::string RobotMjcf(const std::string& robot) {
  namespace fs = std::filesystem;
  if (!fs::is_directory(robot)) {
    if (!fs::is_regular_file(robot)) {
      throw msgs::ConfigError("--robot: \"" + robot +
                              "\" is neither an MJCF file nor a robot folder");
    }
    return robot;
  }
  const std::string config_path = (fs::path(robot) / "retarget.yaml").string();
  if (!fs::is_regular_file(config_path)) {
    throw msgs::ConfigError("--robot: the robot folder \"" + robot + "\" has no retarget.yaml");
  }
  const msgs::Config config = msgs::Config::Load(config_path, {});
  const std::string mjcf = msgs::PathBesideConfig(config_path, config.GetString("robot.mjcf"));
  if (!fs::is_regular_file(mjcf)) {
    throw msgs::ConfigError(config_path + ": robot.mjcf: no such file \"" + mjcf + "\"");
  }
  return mjcf;
}

WebConfig ParseWebConfig(const msgs::Config& config, const std::string& config_path,
                         const std::string& default_root) {
  const std::string& source = config.source();
  config.CheckKnownKeys("", {"robot", "web", "network"});
  config.CheckKnownKeys("robot", {"mjcf"});
  config.CheckKnownKeys("web", {"bind", "port", "allow_remote", "token", "token_file", "read_only",
                                "root", "max_clients", "client_queue_bytes"});
  config.CheckKnownKeys(
      "network", {"generation_endpoint", "retarget_endpoint", "sim_endpoint", "command_endpoint",
                  "pub_endpoint", "command_timeout_s", "node_timeout_s", "heartbeat_period_s"});
  WebConfig c;
  c.robot_mjcf = msgs::PathBesideConfig(config_path, config.GetString("robot.mjcf", ""));
  c.bind = config.GetString("web.bind", c.bind);
  c.port = static_cast<int>(config.GetInt("web.port", c.port));
  c.allow_remote = config.GetBool("web.allow_remote", c.allow_remote);
  c.token = config.GetString("web.token", "");
  const std::string token_file =
      msgs::PathBesideConfig(config_path, config.GetString("web.token_file", ""));
  c.read_only = config.GetBool("web.read_only", c.read_only);
  c.root = config.Has("web.root")
               ? msgs::PathBesideConfig(config_path, config.GetString("web.root"))
               : default_root;
  c.max_clients = static_cast<int>(config.GetInt("web.max_clients", c.max_clients));
  const int64_t queue =
      config.GetInt("web.client_queue_bytes", static_cast<int64_t>(c.client_queue_bytes));
  c.generation_endpoint = config.GetString("network.generation_endpoint", c.generation_endpoint);
  c.retarget_endpoint = config.GetString("network.retarget_endpoint", c.retarget_endpoint);
  c.sim_endpoint = config.GetString("network.sim_endpoint", c.sim_endpoint);
  c.command_endpoint = config.GetString("network.command_endpoint", c.command_endpoint);
  c.pub_endpoint = config.GetString("network.pub_endpoint", c.pub_endpoint);
  c.command_timeout_s = config.GetDouble("network.command_timeout_s", c.command_timeout_s);
  c.node_timeout_s = config.GetDouble("network.node_timeout_s", c.node_timeout_s);
  c.heartbeat_period_s = config.GetDouble("network.heartbeat_period_s", c.heartbeat_period_s);

  if (c.port < 0 || c.port > 65535) {
    throw msgs::ConfigError(source + ": web.port: expected 0..65535, found " +
                            std::to_string(c.port));
  }
  if (c.max_clients < 1) throw msgs::ConfigError(source + ": web.max_clients must be >= 1");
  if (queue < (int64_t{1} << 20)) {
    throw msgs::ConfigError(source + ": web.client_queue_bytes must be at least 1048576");
  }
  c.client_queue_bytes = static_cast<size_t>(queue);
  if (!(c.command_timeout_s > 0) || !(c.node_timeout_s > 0) || !(c.heartbeat_period_s > 0)) {
    throw msgs::ConfigError(source +
                            ": network: command_timeout_s, node_timeout_s and heartbeat_period_s "
                            "must be > 0");
  }
  if (!c.token.empty() && !token_file.empty()) {
    throw msgs::ConfigError(source + ": web.token and web.token_file: give one of them");
  }
  if (!token_file.empty()) c.token = ReadTokenFile(token_file, source);
  if (!c.token.empty()) CheckToken(c.token, source + ": web.token");
  if (!msgs::IsLoopbackHost(c.bind)) {
    if (!c.allow_remote) {
      throw msgs::ConfigError(source + ": web.bind: \"" + c.bind +
                              "\" would open the console beyond this machine; set "
                              "web.allow_remote: true and an access token (web.token or "
                              "web.token_file), or bind 127.0.0.1");
    }
    if (c.token.empty()) {
      throw msgs::ConfigError(source + ": web.bind: \"" + c.bind +
                              "\" is not loopback: an access token is required (web.token or "
                              "web.token_file)");
    }
  }
  return c;
}

}  // namespace kinema::web
