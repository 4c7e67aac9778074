#include "retarget/mapping.h"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <initializer_list>
#include <utility>

#include "msgs/smpl_skeleton.h"

namespace kinema::retarget {
namespace {

using msgs::Config;
using msgs::ConfigError;

constexpr double kDegree = M_PI / 180.0;

std::vector<std::string> SmplNames() {
  return std::vector<std::string>(msgs::kSmplJointNames.begin(), msgs::kSmplJointNames.end());
}

// "auto" (or absent) → nullopt; a number → that number.
std::optional<double> AutoOrNumber(const Config& config, const std::string& source,
                                   const std::string& key) {
  if (!config.Has(key)) return std::nullopt;
  const std::string text = config.GetString(key, "auto");
  if (text == "auto") return std::nullopt;
  char* end = nullptr;
  const double value = std::strtod(text.c_str(), &end);
  if (end == text.c_str() || *end != '\0' || !std::isfinite(value)) {
    throw ConfigError(source + ": " + key + ": expected a number or auto, found \"" + text + "\"");
  }
  return value;
}

double NonNegative(const Config& config, const std::string& source, const std::string& key,
                   double fallback) {
  const double value = config.GetDouble(key, fallback);
  if (!(value >= 0.0) || !std::isfinite(value)) {
    throw ConfigError(source + ": " + key + ": expected a finite number >= 0, found " +
                      std::to_string(value));
  }
  return value;
}

Eigen::Vector3d Vector3(const Config& config, const std::string& source, const std::string& key,
                        const Eigen::Vector3d& fallback) {
  const std::vector<double> values = config.GetDoubleList(key, {});
  if (!config.Has(key)) return fallback;
  if (values.size() != 3) {
    throw ConfigError(source + ": " + key + ": expected a list of 3 numbers [x, y, z], found " +
                      std::to_string(values.size()));
  }
  for (double v : values) {
    if (!std::isfinite(v)) throw ConfigError(source + ": " + key + ": values must be finite");
  }
  return Eigen::Vector3d(values[0], values[1], values[2]);
}

// A section of name → degrees, returned in radians.
std::map<std::string, double> JointAngles(const Config& config, const std::string& source,
                                          const std::string& section) {
  std::map<std::string, double> angles;
  for (const std::string& name : config.Keys(section)) {
    const double degrees = config.GetDouble(section + "." + name, 0.0);
    if (!std::isfinite(degrees)) {
      throw ConfigError(source + ": " + section + "." + name + ": expected a finite angle");
    }
    angles[name] = degrees * kDegree;
  }
  return angles;
}

FootConfig ParseFoot(const Config& config, const std::string& source, const std::string& side) {
  const std::string section = "feet." + side;
  config.CheckKnownKeys(section, {"body", "heel_x", "toe_x", "half_width", "sole_y", "bottom_z"});
  FootConfig foot;
  foot.body = config.GetString(section + ".body", "");
  if (foot.body.empty()) {
    throw ConfigError(source + ": " + section +
                      ".body: missing; name the robot's foot body (feet.left.body, "
                      "feet.right.body)");
  }
  const std::vector<std::string> sole_keys = {"heel_x", "toe_x", "half_width", "bottom_z"};
  int given = 0;
  for (const std::string& key : sole_keys) given += config.Has(section + "." + key) ? 1 : 0;
  if (given == 0) return foot;  // sole_auto
  if (given != static_cast<int>(sole_keys.size())) {
    throw ConfigError(source + ": " + section +
                      ": give all of heel_x, toe_x, half_width and bottom_z (the sole "
                      "rectangle), or none of them to measure it from the collision geoms");
  }
  foot.sole_auto = false;
  foot.heel_x = config.GetDouble(section + ".heel_x", 0.0);
  foot.toe_x = config.GetDouble(section + ".toe_x", 0.0);
  foot.half_width = config.GetDouble(section + ".half_width", 0.0);
  foot.sole_y = config.GetDouble(section + ".sole_y", 0.0);
  foot.bottom_z = config.GetDouble(section + ".bottom_z", 0.0);
  if (!(foot.toe_x > foot.heel_x) || !(foot.half_width > 0.0)) {
    throw ConfigError(source + ": " + section +
                      ": the sole needs toe_x > heel_x and half_width > 0, found heel_x " +
                      std::to_string(foot.heel_x) + ", toe_x " + std::to_string(foot.toe_x) +
                      ", half_width " + std::to_string(foot.half_width));
  }
  return foot;
}

void CheckOrder(const std::string& source, const std::string& on_key, double on,
                const std::string& off_key, double off) {
  if (!(off >= on)) {
    throw ConfigError(source + ": contact." + off_key + " (" + std::to_string(off) +
                      ") must be >= contact." + on_key + " (" + std::to_string(on) +
                      "): release happens after planting");
  }
}

// Reads each `section.key` of `fields` as a finite number >= 0 into its member of `out`, whose
// value is the default.
template <typename T>
void ReadNonNegative(const Config& config, const std::string& source, const std::string& section,
                     std::initializer_list<std::pair<const char*, double T::*>> fields, T* out) {
  for (const auto& [key, field] : fields) {
    out->*field = NonNegative(config, source, section + "." + key, out->*field);
  }
}

std::vector<BodyTarget> ParseTargets(const Config& config, const std::string& source) {
  config.CheckKnownKeys("targets", SmplNames());
  std::vector<BodyTarget> targets;
  for (int j = 0; j < msgs::kSmplJointCount; ++j) {
    const std::string section = "targets." + std::string(msgs::kSmplJointNames[j]);
    if (!config.Has(section)) continue;
    config.CheckKnownKeys(section, {"body", "position_offset", "rotation_offset", "position_weight",
                                    "orientation_weight"});
    BodyTarget target;
    target.smpl_joint = j;
    target.body = config.GetString(section + ".body", "");
    if (target.body.empty()) {
      throw ConfigError(source + ": " + section + ".body: missing; name the robot body");
    }
    target.position_offset =
        Vector3(config, source, section + ".position_offset", Eigen::Vector3d::Zero());
    target.rotation_offset =
        Vector3(config, source, section + ".rotation_offset", Eigen::Vector3d::Zero()) * kDegree;
    target.position_weight = NonNegative(config, source, section + ".position_weight", 1.0);
    target.orientation_weight = NonNegative(config, source, section + ".orientation_weight", 0.0);
    targets.push_back(target);
  }
  if (targets.empty()) {
    throw ConfigError(source + ": targets: no SMPL joint is mapped to a robot body");
  }
  return targets;
}

InitialPose ParseInitialPose(const Config& config, const std::string& source) {
  config.CheckKnownKeys("initial_pose", {"keyframe", "root_height", "joints"});
  InitialPose pose;
  pose.keyframe = config.GetString("initial_pose.keyframe", "");
  if (config.Has("initial_pose.root_height")) {
    pose.root_height = config.GetDouble("initial_pose.root_height", 0.0);
  }
  pose.joints = JointAngles(config, source, "initial_pose.joints");
  return pose;
}

ScaleConfig ParseScale(const Config& config, const std::string& source) {
  config.CheckKnownKeys("scale", {"global", "legs", "arms", "spine"});
  ScaleConfig scale;
  scale.global = AutoOrNumber(config, source, "scale.global");
  scale.legs = AutoOrNumber(config, source, "scale.legs");
  scale.arms = AutoOrNumber(config, source, "scale.arms");
  scale.spine = AutoOrNumber(config, source, "scale.spine");
  for (const auto& [name, value] : {std::pair{"global", scale.global},
                                    {"legs", scale.legs},
                                    {"arms", scale.arms},
                                    {"spine", scale.spine}}) {
    if (value && !(*value > 0.0)) {
      throw ConfigError(source + ": scale." + name + ": expected a number > 0 or auto, found " +
                        std::to_string(*value));
    }
  }
  return scale;
}

// The top-level settings of how the human is placed: ankle height, bone correction, height
// offset, heading and recentring.
void ParsePlacement(const Config& config, const std::string& source, MappingConfig* m) {
  m->human_ankle_height = NonNegative(config, source, "human_ankle_height", m->human_ankle_height);
  m->bone_correction = config.GetDouble("bone_correction", m->bone_correction);
  if (!(m->bone_correction >= 0.0 && m->bone_correction <= 1.0)) {
    throw ConfigError(source + ": bone_correction: expected a number in [0, 1], found " +
                      std::to_string(m->bone_correction));
  }
  m->height_offset = AutoOrNumber(config, source, "height_offset");
  m->align_heading = config.GetBool("align_heading", m->align_heading);
  m->recenter = config.GetBool("recenter", m->recenter);
}

ContactConfig ParseContact(const Config& config, const std::string& source) {
  config.CheckKnownKeys(
      "contact", {"enabled", "human_floor", "heel_height_on", "heel_height_off", "toe_height_on",
                  "toe_height_off", "speed_on", "speed_off", "ground_height", "plant_weight",
                  "ground_weight", "swing_clearance", "swing_ramp_s", "pivot_after",
                  "foot_separation", "sole_clearance", "contact_distance"});
  ContactConfig c;
  c.enabled = config.GetBool("contact.enabled", c.enabled);
  c.human_floor = config.GetDouble("contact.human_floor", c.human_floor);
  ReadNonNegative(config, source, "contact",
                  {{"heel_height_on", &ContactConfig::heel_height_on},
                   {"heel_height_off", &ContactConfig::heel_height_off},
                   {"toe_height_on", &ContactConfig::toe_height_on},
                   {"toe_height_off", &ContactConfig::toe_height_off},
                   {"speed_on", &ContactConfig::speed_on},
                   {"speed_off", &ContactConfig::speed_off}},
                  &c);
  c.ground_height = config.GetDouble("contact.ground_height", c.ground_height);
  ReadNonNegative(config, source, "contact",
                  {{"plant_weight", &ContactConfig::plant_weight},
                   {"ground_weight", &ContactConfig::ground_weight},
                   {"swing_clearance", &ContactConfig::swing_clearance},
                   {"swing_ramp_s", &ContactConfig::swing_ramp_s},
                   {"pivot_after", &ContactConfig::pivot_after},
                   {"foot_separation", &ContactConfig::foot_separation},
                   {"sole_clearance", &ContactConfig::sole_clearance},
                   {"contact_distance", &ContactConfig::contact_distance}},
                  &c);
  CheckOrder(source, "heel_height_on", c.heel_height_on, "heel_height_off", c.heel_height_off);
  CheckOrder(source, "toe_height_on", c.toe_height_on, "toe_height_off", c.toe_height_off);
  CheckOrder(source, "speed_on", c.speed_on, "speed_off", c.speed_off);
  if (c.enabled && !config.Has("feet")) {
    throw ConfigError(source +
                      ": feet: missing; contact handling needs feet.left.body and "
                      "feet.right.body (or contact.enabled: false)");
  }
  return c;
}

SolverConfig ParseSolver(const Config& config, const std::string& source) {
  config.CheckKnownKeys(
      "solver",
      {"iterations", "first_frame_iterations", "tolerance", "damping", "max_step",
       "velocity_weight", "acceleration_weight", "root_velocity_weight", "root_acceleration_weight",
       "posture_weight", "qp_iterations", "max_joint_speed", "max_joint_acceleration"});
  SolverConfig s;
  s.iterations = static_cast<int>(config.GetInt("solver.iterations", s.iterations));
  s.first_frame_iterations =
      static_cast<int>(config.GetInt("solver.first_frame_iterations", s.first_frame_iterations));
  s.qp_iterations = static_cast<int>(config.GetInt("solver.qp_iterations", s.qp_iterations));
  if (s.iterations < 1 || s.first_frame_iterations < 1 || s.qp_iterations < 1) {
    throw ConfigError(source +
                      ": solver.iterations, first_frame_iterations and qp_iterations must be "
                      ">= 1");
  }
  ReadNonNegative(config, source, "solver",
                  {{"tolerance", &SolverConfig::tolerance},
                   {"damping", &SolverConfig::damping},
                   {"max_step", &SolverConfig::max_step}},
                  &s);
  if (!(s.max_step > 0.0)) throw ConfigError(source + ": solver.max_step must be > 0");
  s.max_joint_speed = config.GetDouble("solver.max_joint_speed", s.max_joint_speed);
  s.max_joint_acceleration =
      config.GetDouble("solver.max_joint_acceleration", s.max_joint_acceleration);
  if (!(s.max_joint_speed > 0.0) || !(s.max_joint_acceleration > 0.0)) {
    throw ConfigError(source +
                      ": solver.max_joint_speed and max_joint_acceleration must be > 0 "
                      "(.inf: no limit)");
  }
  ReadNonNegative(config, source, "solver",
                  {{"velocity_weight", &SolverConfig::velocity_weight},
                   {"acceleration_weight", &SolverConfig::acceleration_weight},
                   {"root_velocity_weight", &SolverConfig::root_velocity_weight},
                   {"root_acceleration_weight", &SolverConfig::root_acceleration_weight},
                   {"posture_weight", &SolverConfig::posture_weight}},
                  &s);
  return s;
}

BalanceConfig ParseBalance(const Config& config, const std::string& source) {
  config.CheckKnownKeys("balance", {"enabled", "preview_frames", "history_frames",
                                    "acceleration_frames", "gain", "contact_height", "max_shift"});
  BalanceConfig b;
  b.enabled = config.GetBool("balance.enabled", b.enabled);
  b.preview_frames = static_cast<int>(config.GetInt("balance.preview_frames", b.preview_frames));
  b.history_frames = static_cast<int>(config.GetInt("balance.history_frames", b.history_frames));
  b.acceleration_frames =
      static_cast<int>(config.GetInt("balance.acceleration_frames", b.acceleration_frames));
  if (b.preview_frames < 0 || b.preview_frames > 120 || b.history_frames < 0 ||
      b.history_frames > 600 || b.acceleration_frames < 0 || b.acceleration_frames > 10) {
    throw ConfigError(source +
                      ": balance.preview_frames must be in [0, 120], history_frames in [0, 600] "
                      "and acceleration_frames in [0, 10]");
  }
  ReadNonNegative(config, source, "balance",
                  {{"gain", &BalanceConfig::gain},
                   {"contact_height", &BalanceConfig::contact_height},
                   {"max_shift", &BalanceConfig::max_shift}},
                  &b);
  return b;
}

SelfCollisionConfig ParseSelfCollision(const Config& config, const std::string& source) {
  config.CheckKnownKeys("self_collision", {"enabled", "clearance", "activation", "weight",
                                           "max_rows", "refresh_iterations", "repair_iterations",
                                           "min_tree_distance", "exclude"});
  SelfCollisionConfig c;
  c.enabled = config.GetBool("self_collision.enabled", c.enabled);
  ReadNonNegative(config, source, "self_collision",
                  {{"clearance", &SelfCollisionConfig::clearance},
                   {"activation", &SelfCollisionConfig::activation},
                   {"weight", &SelfCollisionConfig::weight}},
                  &c);
  if (!(c.activation > c.clearance)) {
    throw ConfigError(source + ": self_collision.activation (" + std::to_string(c.activation) +
                      ") must be > self_collision.clearance (" + std::to_string(c.clearance) + ")");
  }
  c.max_rows = static_cast<int>(config.GetInt("self_collision.max_rows", c.max_rows));
  c.refresh_iterations =
      static_cast<int>(config.GetInt("self_collision.refresh_iterations", c.refresh_iterations));
  c.repair_iterations =
      static_cast<int>(config.GetInt("self_collision.repair_iterations", c.repair_iterations));
  c.min_tree_distance =
      static_cast<int>(config.GetInt("self_collision.min_tree_distance", c.min_tree_distance));
  if (c.max_rows < 1 || c.max_rows > 256 || c.refresh_iterations < 1 || c.repair_iterations < 0 ||
      c.repair_iterations > 100 || c.min_tree_distance < 1) {
    throw ConfigError(source +
                      ": self_collision.max_rows must be in [1, 256], refresh_iterations >= 1, "
                      "repair_iterations in [0, 100] and min_tree_distance >= 1");
  }
  for (const std::vector<std::string>& pair :
       config.GetStringListList("self_collision.exclude", 2)) {
    c.exclude.emplace_back(pair[0], pair[1]);
  }
  return c;
}

}  // namespace

MappingConfig ParseMappingConfig(const Config& config, const std::string& source_name) {
  MappingConfig m;
  m.source = source_name;
  config.CheckKnownKeys(
      "", {"robot", "targets", "feet", "rest_pose", "initial_pose", "scale", "human_ankle_height",
           "bone_correction", "height_offset", "align_heading", "recenter", "contact", "solver",
           "balance", "self_collision", "node"});
  const std::string& source = m.source;

  config.CheckKnownKeys("robot", {"mjcf", "root_body"});
  m.robot_mjcf = config.GetString("robot.mjcf", "");
  m.root_body = config.GetString("robot.root_body", "");
  m.targets = ParseTargets(config, source);
  config.CheckKnownKeys("feet", {"left", "right"});
  if (config.Has("feet")) {
    m.feet[0] = ParseFoot(config, source, "left");
    m.feet[1] = ParseFoot(config, source, "right");
  }
  m.rest_pose = JointAngles(config, source, "rest_pose");
  m.initial_pose = ParseInitialPose(config, source);
  m.scale = ParseScale(config, source);
  ParsePlacement(config, source, &m);
  m.contact = ParseContact(config, source);
  m.solver = ParseSolver(config, source);
  m.balance = ParseBalance(config, source);
  m.self_collision = ParseSelfCollision(config, source);
  return m;
}

MappingConfig LoadMappingConfig(const std::string& path,
                                const std::vector<std::string>& overrides) {
  const Config config = Config::Load(path, overrides);
  MappingConfig mapping = ParseMappingConfig(config, path.empty() ? "(no mapping file)" : path);
  bool mjcf_overridden = false;
  for (const std::string& o : overrides) mjcf_overridden |= o.rfind("robot.mjcf=", 0) == 0;
  if (!mapping.robot_mjcf.empty() && !mjcf_overridden && !path.empty()) {
    const std::filesystem::path mjcf(mapping.robot_mjcf);
    if (mjcf.is_relative()) {
      mapping.robot_mjcf = (std::filesystem::path(path).parent_path() / mjcf).lexically_normal();
    }
  }
  return mapping;
}

}  // namespace kinema::retarget
