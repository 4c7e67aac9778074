// Reading a launch file: keys, variables, executables (msgs/launch/launch_file.h).
#include "msgs/launch/launch_file.h"

#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <set>
#include <sstream>

namespace kinema::msgs {
namespace {

namespace fs = std::filesystem;

const std::vector<std::string> kTopKeys = {"variables", "stop_timeout_s", "nodes"};
const std::vector<std::string> kNodeKeys = {
    "executable",    "args",         "prepare",         "enabled",
    "restart",       "max_restarts", "restart_delay_s", "max_restart_delay_s",
    "stable_after_s"};

// Replaces each ${name} in `text` by its value; `where` names the key in errors.
std::string Substitute(const std::string& text, const std::map<std::string, std::string>& vars,
                       const std::string& where) {
  std::string result;
  size_t pos = 0;
  while (true) {
    const size_t open = text.find("${", pos);
    if (open == std::string::npos) break;
    const size_t close = text.find('}', open);
    if (close == std::string::npos) {
      throw ConfigError(where + ": unterminated \"${\" in \"" + text + "\"");
    }
    const std::string name = text.substr(open + 2, close - open - 2);
    const auto found = vars.find(name);
    if (found == vars.end()) {
      std::string known;
      for (const auto& [key, value] : vars) known += (known.empty() ? "" : ", ") + key;
      throw ConfigError(where + ": unknown variable \"${" + name + "}\" (defined: " + known + ")");
    }
    result += text.substr(pos, open - pos) + found->second;
    pos = close + 1;
  }
  return result + text.substr(pos);
}

bool IsExecutableFile(const fs::path& path) {
  std::error_code error;
  return fs::is_regular_file(path, error) && access(path.c_str(), X_OK) == 0;
}

// A bare name: beside kinema_launch, then on PATH. A path: relative to the launch file's folder.
std::string ResolveExecutable(const std::string& name, const std::string& launch_dir,
                              const std::string& bin_dir, const std::string& where) {
  if (name.empty()) throw ConfigError(where + ": empty executable");
  std::vector<fs::path> candidates;
  if (name.find('/') != std::string::npos) {
    candidates.push_back(fs::path(name).is_absolute() ? fs::path(name)
                                                      : launch_dir / fs::path(name));
  } else {
    if (!bin_dir.empty()) candidates.push_back(fs::path(bin_dir) / name);
    const char* path_env = std::getenv("PATH");
    std::stringstream dirs(path_env != nullptr ? path_env : "");
    for (std::string dir; std::getline(dirs, dir, ':');) {
      if (!dir.empty()) candidates.push_back(fs::path(dir) / name);
    }
  }
  for (const fs::path& candidate : candidates) {
    if (IsExecutableFile(candidate)) return candidate.lexically_normal().string();
  }
  throw ConfigError(where + ": executable \"" + name + "\" not found" +
                    (name.find('/') != std::string::npos
                         ? " or not executable (looked for " + candidates[0].string() + ")"
                         : " beside kinema_launch (" + bin_dir + ") or on PATH"));
}

RestartPolicy ParsePolicy(const std::string& text, const std::string& where) {
  if (text == "never") return RestartPolicy::kNever;
  if (text == "on-failure") return RestartPolicy::kOnFailure;
  throw ConfigError(where + ": expected never or on-failure, found \"" + text + "\"");
}

double NonNegative(double value, const std::string& where) {
  if (!(value >= 0))
    throw ConfigError(where + ": expected a number >= 0, found " + std::to_string(value));
  return value;
}

// Applies "name=value" overrides to the declared variables; unknown names are errors.
std::map<std::string, std::string> ParseSets(const std::vector<std::string>& sets,
                                             const std::vector<std::string>& declared,
                                             const std::string& path) {
  std::map<std::string, std::string> values;
  for (const std::string& set : sets) {
    const size_t eq = set.find('=');
    if (eq == std::string::npos || eq == 0) {
      throw ConfigError("--set \"" + set + "\": expected NAME=VALUE");
    }
    const std::string name = set.substr(0, eq);
    if (std::find(declared.begin(), declared.end(), name) == declared.end()) {
      std::string known;
      for (const std::string& d : declared) known += (known.empty() ? "" : ", ") + d;
      throw ConfigError("--set " + name + ": " + path + " declares no variable \"" + name +
                        "\" (variables: " + (known.empty() ? "none" : known) + ")");
    }
    values[name] = set.substr(eq + 1);
  }
  return values;
}

}  // namespace

LaunchFile LoadLaunchFile(const std::string& path, const std::vector<std::string>& sets,
                          const std::string& bin_dir) {
  std::error_code error;
  if (!fs::is_regular_file(path, error)) throw ConfigError(path + ": no such launch file");
  const Config config = Config::Load(path, {});
  config.CheckKnownKeys("", kTopKeys);

  LaunchFile file;
  file.path = path;
  const std::string launch_dir = fs::absolute(path).parent_path().lexically_normal().string();
  file.variables["launch_dir"] = launch_dir;
  file.variables["bin_dir"] = bin_dir;

  // Variables in file order, each may use the built-ins and the ones before it.
  const std::vector<std::string> declared = config.Keys("variables");
  const std::map<std::string, std::string> overrides = ParseSets(sets, declared, path);
  for (const std::string& name : declared) {
    const std::string key = "variables." + name;
    if (file.variables.count(name) != 0) {
      throw ConfigError(path + ": " + key + ": \"" + name + "\" is a built-in variable");
    }
    const auto set = overrides.find(name);
    const std::string raw = set != overrides.end() ? set->second : config.GetString(key, "");
    file.variables[name] = Substitute(raw, file.variables, path + ": " + key);
  }
  file.stop_timeout_s = NonNegative(config.GetDouble("stop_timeout_s", file.stop_timeout_s),
                                    path + ": stop_timeout_s");

  for (const std::string& name : config.Keys("nodes")) {
    const std::string key = "nodes." + name;
    const std::string where = path + ": " + key;
    if (name.find_first_not_of("abcdefghijklmnopqrstuvwxyz0123456789_-") != std::string::npos) {
      throw ConfigError(where + ": a node name is lower-case letters, digits, '_' and '-'");
    }
    config.CheckKnownKeys(key, kNodeKeys);
    const std::string enabled =
        Substitute(config.GetString(key + ".enabled", "true"), file.variables, where + ".enabled");
    if (enabled != "true" && enabled != "false") {
      throw ConfigError(where + ".enabled: expected true or false, found \"" + enabled + "\"");
    }
    if (enabled == "false") continue;
    if (!config.Has(key + ".executable")) throw ConfigError(where + ": missing key \"executable\"");
    LaunchNode node;
    node.name = name;
    node.executable = ResolveExecutable(Substitute(config.GetString(key + ".executable", ""),
                                                   file.variables, where + ".executable"),
                                        launch_dir, bin_dir, where + ".executable");
    for (const std::string& arg : config.GetStringList(key + ".args", {})) {
      node.args.push_back(Substitute(arg, file.variables, where + ".args"));
    }
    for (const std::string& arg : config.GetStringList(key + ".prepare", {})) {
      node.prepare.push_back(Substitute(arg, file.variables, where + ".prepare"));
    }
    if (!node.prepare.empty()) {
      node.prepare[0] =
          ResolveExecutable(node.prepare[0], launch_dir, bin_dir, where + ".prepare[0]");
    }
    RestartSettings& restart = node.restart;
    restart.policy = ParsePolicy(config.GetString(key + ".restart", "never"), where + ".restart");
    const int64_t max_restarts = config.GetInt(key + ".max_restarts", restart.max_restarts);
    if (max_restarts < 0) {
      throw ConfigError(where + ".max_restarts: expected an integer >= 0, found " +
                        std::to_string(max_restarts));
    }
    restart.max_restarts = static_cast<int>(max_restarts);
    restart.delay_s = NonNegative(config.GetDouble(key + ".restart_delay_s", restart.delay_s),
                                  where + ".restart_delay_s");
    restart.max_delay_s =
        NonNegative(config.GetDouble(key + ".max_restart_delay_s", restart.max_delay_s),
                    where + ".max_restart_delay_s");
    restart.stable_after_s =
        NonNegative(config.GetDouble(key + ".stable_after_s", restart.stable_after_s),
                    where + ".stable_after_s");
    file.nodes.push_back(std::move(node));
  }
  if (file.nodes.empty()) throw ConfigError(path + ": nodes: no nodes to launch");
  return file;
}

void KeepOnlyNode(LaunchFile* file, const std::string& name) {
  std::string names;
  for (const LaunchNode& node : file->nodes) {
    if (node.name == name) {
      const LaunchNode kept = node;
      file->nodes = {kept};
      return;
    }
    names += (names.empty() ? "" : ", ") + node.name;
  }
  throw ConfigError("--only " + name + ": " + file->path + " has no node \"" + name +
                    "\" (nodes: " + names + ")");
}

std::string CommandLine(const std::string& executable, const std::vector<std::string>& args) {
  std::string line;
  std::vector<std::string> words = {executable};
  words.insert(words.end(), args.begin(), args.end());
  for (const std::string& word : words) {
    if (!line.empty()) line += ' ';
    const bool plain = !word.empty() && word.find_first_not_of(
                                            "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                            "0123456789_-./=:,+@%") == std::string::npos;
    if (plain) {
      line += word;
    } else {
      line += '\'';
      for (char c : word) line += c == '\'' ? std::string("'\\''") : std::string(1, c);
      line += '\'';
    }
  }
  return line;
}

}  // namespace kinema::msgs
