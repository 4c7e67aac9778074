// Configuration: a YAML file plus command-line overrides, read through typed getters whose
// errors name the file, the dotted key, what was expected and what was found.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace YAML {
class Node;
}

namespace kinema::msgs {

// A configuration value is missing, mistyped or unknown. what() names the file, the dotted key,
// the expected type and the value found (and, for unknown keys, the valid ones).
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A YAML configuration tree. Keys are addressed with dots: "network.pub_endpoint".
class Config {
 public:
  // Parses `path` (empty: an empty configuration), then applies each override "a.b=value",
  // where value is YAML ("3", "true", "[1, 2]", "text"). Throws ConfigError.
  static Config Load(const std::string& path, const std::vector<std::string>& overrides);
  // Parses YAML text; `source` names it in errors. Throws ConfigError.
  static Config Parse(const std::string& yaml, const std::string& source);

  Config(const Config& other);
  Config& operator=(const Config& other);
  ~Config();

  bool Has(std::string_view key) const;
  // Typed getters: `fallback` when the key is absent; ConfigError when present but of the wrong
  // type (e.g. "node.yaml: threads: expected an integer, found \"two\"").
  std::string GetString(std::string_view key, const std::string& fallback) const;
  int64_t GetInt(std::string_view key, int64_t fallback) const;
  double GetDouble(std::string_view key, double fallback) const;
  bool GetBool(std::string_view key, bool fallback) const;
  std::vector<std::string> GetStringList(std::string_view key,
                                         const std::vector<std::string>& fallback) const;
  // A list of numbers ("[0.1, 0, -0.02]"; a single number is a list of one). ConfigError names
  // the element that is not a number.
  std::vector<double> GetDoubleList(std::string_view key,
                                    const std::vector<double>& fallback) const;

  // Required values: ConfigError "<source>: <key> is required" when the key is absent, as above
  // when it has the wrong type.
  std::string GetString(std::string_view key) const;
  int64_t GetInt(std::string_view key) const;
  double GetDouble(std::string_view key) const;

  // A mapping of names to numbers ("torque_limits: {knee: 80, hip: 120}"), in name order; empty
  // when the key is absent. The names are taken whole (a name may hold dots).
  std::map<std::string, double> GetDoubleMap(std::string_view key) const;
  // A mapping of names to lists of `size` numbers ("pd_gains: {knee: [100, 5]}"; size 0: any
  // length); empty when the key is absent.
  std::map<std::string, std::vector<double>> GetDoubleListMap(std::string_view key,
                                                              size_t size) const;
  // A list of lists of `size` strings ("[[pelvis, torso], [head, torso]]"; size 0: any length);
  // empty when the key is absent.
  std::vector<std::vector<std::string>> GetStringListList(std::string_view key, size_t size) const;
  // The keys of the mapping at `section` ("" = top level), in file order; empty when `section`
  // is absent or empty. Throws ConfigError when it is something else. For sections whose keys
  // are names (e.g. robot joints) that the reader checks itself.
  std::vector<std::string> Keys(std::string_view section) const;
  // Throws ConfigError naming every key in the mapping at `section` ("" = top level) that is
  // not in `known`, and listing the known ones: a typo is an error, not a silent default.
  void CheckKnownKeys(std::string_view section, const std::vector<std::string>& known) const;
  // The whole tree as YAML text (for --print-config).
  std::string Dump() const;
  // The file (or other source) the configuration was read from, as errors name it.
  const std::string& source() const { return source_; }

 private:
  Config(std::unique_ptr<YAML::Node> root, std::string source);
  YAML::Node Require(std::string_view key) const;  // the node at `key`; throws when absent
  std::unique_ptr<YAML::Node> root_;
  std::string source_;
};

// A file named in the config file at `config_path`, taken relative to that file's folder: `path`
// itself when it is absolute or empty, or when there is no config file ("").
std::string PathBesideConfig(const std::string& config_path, const std::string& path);

}  // namespace kinema::msgs
