#include "msgs/runtime/config.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <filesystem>
#include <sstream>

namespace kinema::msgs {
namespace {

std::vector<std::string> SplitKey(std::string_view key) {
  std::vector<std::string> parts;
  size_t start = 0;
  while (start <= key.size()) {
    const size_t dot = key.find('.', start);
    const size_t end = dot == std::string_view::npos ? key.size() : dot;
    parts.emplace_back(key.substr(start, end - start));
    start = end + 1;
  }
  return parts;
}

// The node at `key`, or an undefined node. Never modifies `root`.
YAML::Node Lookup(const YAML::Node& root, std::string_view key) {
  YAML::Node node;
  node.reset(root);  // refers to `root`; only const access follows, which creates nothing
  for (const std::string& part : SplitKey(key)) {
    const YAML::Node& current = node;
    if (!current.IsMap()) return YAML::Node(YAML::NodeType::Undefined);
    const YAML::Node child = current[part];
    if (!child.IsDefined()) return YAML::Node(YAML::NodeType::Undefined);
    node.reset(child);
  }
  return node;
}

void SetPath(YAML::Node node, const std::vector<std::string>& parts, size_t index,
             const YAML::Node& value) {
  if (index + 1 == parts.size()) {
    node[parts[index]] = value;
    return;
  }
  YAML::Node child = node[parts[index]];
  if (!child.IsMap()) child = YAML::Node(YAML::NodeType::Map);
  SetPath(child, parts, index + 1, value);
}

std::string Found(const YAML::Node& node) {
  if (node.IsScalar()) return "\"" + node.Scalar() + "\"";
  if (node.IsSequence()) return "a list";
  if (node.IsMap()) return "a mapping";
  return "nothing";
}

std::string Where(const std::string& source, const YAML::Node& node, std::string_view key) {
  std::string where = source + ": " + std::string(key);
  const YAML::Mark mark = node.Mark();
  if (mark.line >= 0) where += " (line " + std::to_string(mark.line + 1) + ")";
  return where;
}

std::string Element(std::string_view key, size_t index) {
  return std::string(key) + "[" + std::to_string(index) + "]";
}

template <typename T>
T Convert(const YAML::Node& node, const std::string& source, std::string_view key,
          const char* expected) {
  if (!node.IsScalar()) {
    throw ConfigError(Where(source, node, key) + ": expected " + expected + ", found " +
                      Found(node));
  }
  try {
    return node.as<T>();
  } catch (const YAML::Exception&) {
    throw ConfigError(Where(source, node, key) + ": expected " + expected + ", found " +
                      Found(node));
  }
}

}  // namespace

Config::Config(std::unique_ptr<YAML::Node> root, std::string source)
    : root_(std::move(root)), source_(std::move(source)) {}
Config::Config(const Config& other)
    : root_(std::make_unique<YAML::Node>(YAML::Clone(*other.root_))), source_(other.source_) {}
Config& Config::operator=(const Config& other) {
  if (this != &other) {
    root_ = std::make_unique<YAML::Node>(YAML::Clone(*other.root_));
    source_ = other.source_;
  }
  return *this;
}
Config::~Config() = default;

Config Config::Parse(const std::string& yaml, const std::string& source) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml);
  } catch (const YAML::Exception& e) {
    throw ConfigError(source + ": not valid YAML: " + e.what());
  }
  if (root.IsNull() || !root.IsDefined()) root = YAML::Node(YAML::NodeType::Map);
  if (!root.IsMap()) throw ConfigError(source + ": expected a mapping at the top level");
  return Config(std::make_unique<YAML::Node>(root), source);
}

Config Config::Load(const std::string& path, const std::vector<std::string>& overrides) {
  Config config = Parse("", "(defaults)");
  if (!path.empty()) {
    YAML::Node root;
    try {
      root = YAML::LoadFile(path);
    } catch (const YAML::BadFile&) {
      throw ConfigError(path + ": cannot open the configuration file");
    } catch (const YAML::Exception& e) {
      throw ConfigError(path + ": not valid YAML: " + e.what());
    }
    if (root.IsNull()) root = YAML::Node(YAML::NodeType::Map);
    if (!root.IsMap()) throw ConfigError(path + ": expected a mapping at the top level");
    config = Config(std::make_unique<YAML::Node>(root), path);
  }
  for (const std::string& override_text : overrides) {
    const size_t equals = override_text.find('=');
    if (equals == std::string::npos || equals == 0) {
      throw ConfigError("--set \"" + override_text + "\": expected key=value");
    }
    const std::string key = override_text.substr(0, equals);
    YAML::Node value;
    try {
      value = YAML::Load(override_text.substr(equals + 1));
    } catch (const YAML::Exception& e) {
      throw ConfigError("--set \"" + override_text + "\": value is not valid YAML: " + e.what());
    }
    SetPath(*config.root_, SplitKey(key), 0, value);
  }
  return config;
}

bool Config::Has(std::string_view key) const { return Lookup(*root_, key).IsDefined(); }

std::string Config::GetString(std::string_view key, const std::string& fallback) const {
  const YAML::Node node = Lookup(*root_, key);
  return node.IsDefined() ? Convert<std::string>(node, source_, key, "a string") : fallback;
}

int64_t Config::GetInt(std::string_view key, int64_t fallback) const {
  const YAML::Node node = Lookup(*root_, key);
  return node.IsDefined() ? Convert<int64_t>(node, source_, key, "an integer") : fallback;
}

double Config::GetDouble(std::string_view key, double fallback) const {
  const YAML::Node node = Lookup(*root_, key);
  return node.IsDefined() ? Convert<double>(node, source_, key, "a number") : fallback;
}

bool Config::GetBool(std::string_view key, bool fallback) const {
  const YAML::Node node = Lookup(*root_, key);
  return node.IsDefined() ? Convert<bool>(node, source_, key, "true or false") : fallback;
}

std::vector<std::string> Config::GetStringList(std::string_view key,
                                               const std::vector<std::string>& fallback) const {
  const YAML::Node node = Lookup(*root_, key);
  if (!node.IsDefined()) return fallback;
  if (node.IsScalar()) return {Convert<std::string>(node, source_, key, "a string")};
  if (!node.IsSequence()) {
    throw ConfigError(Where(source_, node, key) + ": expected a list of strings, found " +
                      Found(node));
  }
  std::vector<std::string> values;
  for (size_t i = 0; i < node.size(); ++i) {
    values.push_back(Convert<std::string>(
        node[i], source_, std::string(key) + "[" + std::to_string(i) + "]", "a string"));
  }
  return values;
}

std::vector<double> Config::GetDoubleList(std::string_view key,
                                          const std::vector<double>& fallback) const {
  const YAML::Node node = Lookup(*root_, key);
  if (!node.IsDefined()) return fallback;
  if (node.IsScalar()) return {Convert<double>(node, source_, key, "a number")};
  if (!node.IsSequence()) {
    throw ConfigError(Where(source_, node, key) + ": expected a list of numbers, found " +
                      Found(node));
  }
  std::vector<double> values;
  for (size_t i = 0; i < node.size(); ++i) {
    values.push_back(Convert<double>(node[i], source_,
                                     std::string(key) + "[" + std::to_string(i) + "]", "a number"));
  }
  return values;
}

YAML::Node Config::Require(std::string_view key) const {
  YAML::Node node = Lookup(*root_, key);
  if (!node.IsDefined()) throw ConfigError(source_ + ": " + std::string(key) + " is required");
  return node;
}

std::string Config::GetString(std::string_view key) const {
  return Convert<std::string>(Require(key), source_, key, "a string");
}

int64_t Config::GetInt(std::string_view key) const {
  return Convert<int64_t>(Require(key), source_, key, "an integer");
}

double Config::GetDouble(std::string_view key) const {
  return Convert<double>(Require(key), source_, key, "a number");
}

std::map<std::string, double> Config::GetDoubleMap(std::string_view key) const {
  const YAML::Node node = Lookup(*root_, key);
  std::map<std::string, double> values;
  if (!node.IsDefined() || node.IsNull()) return values;
  if (!node.IsMap()) {
    throw ConfigError(Where(source_, node, key) +
                      ": expected a mapping of names to numbers, found " + Found(node));
  }
  for (const auto& entry : node) {
    const std::string name = entry.first.as<std::string>();
    values[name] =
        Convert<double>(entry.second, source_, std::string(key) + "." + name, "a number");
  }
  return values;
}

std::map<std::string, std::vector<double>> Config::GetDoubleListMap(std::string_view key,
                                                                    size_t size) const {
  const YAML::Node node = Lookup(*root_, key);
  std::map<std::string, std::vector<double>> values;
  if (!node.IsDefined() || node.IsNull()) return values;
  const std::string expected =
      size > 0 ? "a list of " + std::to_string(size) + " numbers" : "a list of numbers";
  if (!node.IsMap()) {
    throw ConfigError(Where(source_, node, key) + ": expected a mapping of names to " + expected +
                      ", found " + Found(node));
  }
  for (const auto& entry : node) {
    const std::string name = std::string(key) + "." + entry.first.as<std::string>();
    const YAML::Node& list = entry.second;
    if (!list.IsSequence() || (size > 0 && list.size() != size)) {
      throw ConfigError(Where(source_, list, name) + ": expected " + expected + ", found " +
                        Found(list));
    }
    std::vector<double>& numbers = values[entry.first.as<std::string>()];
    for (size_t i = 0; i < list.size(); ++i) {
      numbers.push_back(Convert<double>(list[i], source_, Element(name, i), "a number"));
    }
  }
  return values;
}

std::vector<std::vector<std::string>> Config::GetStringListList(std::string_view key,
                                                                size_t size) const {
  const YAML::Node node = Lookup(*root_, key);
  std::vector<std::vector<std::string>> values;
  if (!node.IsDefined() || node.IsNull()) return values;
  const std::string expected =
      size > 0 ? "a list of " + std::to_string(size) + " strings" : "a list of strings";
  if (!node.IsSequence()) {
    throw ConfigError(Where(source_, node, key) + ": expected a list, each " + expected +
                      ", found " + Found(node));
  }
  for (size_t i = 0; i < node.size(); ++i) {
    const YAML::Node& list = node[i];
    if (!list.IsSequence() || (size > 0 && list.size() != size)) {
      throw ConfigError(Where(source_, list, Element(key, i)) + ": expected " + expected +
                        ", found " + Found(list));
    }
    std::vector<std::string>& strings = values.emplace_back();
    for (size_t j = 0; j < list.size(); ++j) {
      strings.push_back(
          Convert<std::string>(list[j], source_, Element(Element(key, i), j), "a string"));
    }
  }
  return values;
}

std::vector<std::string> Config::Keys(std::string_view section) const {
  const YAML::Node node = section.empty() ? *root_ : Lookup(*root_, section);
  if (!node.IsDefined() || node.IsNull()) return {};
  if (!node.IsMap()) {
    throw ConfigError(Where(source_, node, section) + ": expected a mapping, found " + Found(node));
  }
  std::vector<std::string> keys;
  for (const auto& entry : node) keys.push_back(entry.first.as<std::string>());
  return keys;
}

void Config::CheckKnownKeys(std::string_view section, const std::vector<std::string>& known) const {
  const YAML::Node node = section.empty() ? *root_ : Lookup(*root_, section);
  if (!node.IsDefined()) return;
  if (!node.IsMap()) {
    throw ConfigError(Where(source_, node, section) + ": expected a mapping, found " + Found(node));
  }
  std::vector<std::string> unknown;
  for (const auto& entry : node) {
    const std::string key = entry.first.as<std::string>();
    if (std::find(known.begin(), known.end(), key) == known.end()) unknown.push_back(key);
  }
  if (unknown.empty()) return;
  std::ostringstream message;
  message << source_ << ": unknown key";
  if (unknown.size() > 1) message << "s";
  for (size_t i = 0; i < unknown.size(); ++i) {
    message << (i == 0 ? " " : ", ") << (section.empty() ? "" : std::string(section) + ".")
            << unknown[i];
  }
  message << " (valid:";
  for (const std::string& k : known) message << " " << k;
  message << ")";
  throw ConfigError(message.str());
}

std::string Config::Dump() const {
  YAML::Emitter out;
  out << *root_;
  return out.c_str();
}

std::string PathBesideConfig(const std::string& config_path, const std::string& path) {
  if (path.empty() || config_path.empty() || std::filesystem::path(path).is_absolute()) return path;
  return (std::filesystem::path(config_path).parent_path() / path).lexically_normal().string();
}

}  // namespace kinema::msgs
