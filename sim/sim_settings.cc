#include "sim/sim_settings.h"

#include <fnmatch.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "msgs/strings.h"
#include "msgs/topics.h"

namespace kinema::sim {
namespace {

using msgs::Config;
using msgs::ConfigError;

void RequirePositive(double value, const std::string& key) {
  if (!(value > 0.0)) {
    throw ConfigError(key + ": expected a positive number, found " + std::to_string(value));
  }
}
void RequireNonNegative(double value, const std::string& key) {
  if (!(value >= 0.0)) {
    throw ConfigError(key + ": expected a number >= 0, found " + std::to_string(value));
  }
}
int IntIn(const Config& config, const std::string& key, int fallback, int lo, int hi) {
  const int64_t v = config.GetInt(key, fallback);
  if (v < lo || v > hi) {
    throw ConfigError(key + ": expected an integer in " + std::to_string(lo) + ".." +
                      std::to_string(hi) + ", found " + std::to_string(v));
  }
  return static_cast<int>(v);
}

}  // namespace

std::vector<std::string> CheckNames() {
  return {"has_frames",
          "input_valid",
          "input_complete",
          "penetration",
          "above_floor",
          "body_speed",
          "joint_limits",
          "joint_speed",
          "joint_accel",
          "self_collision",
          "foot_sliding",
          "support_force",
          "zmp",
          "no_fall",
          "tracking",
          "torque",
          "physics_stable",
          "assistance"};
}

bool MatchesPattern(const std::string& pattern, const std::string& name) {
  return fnmatch(pattern.c_str(), name.c_str(), 0) == 0;
}

namespace {

RobotSettings ReadRobot(const Config& config) {
  config.CheckKnownKeys("robot", {"mjcf", "scene", "feet", "fps"});
  RobotSettings r;
  r.mjcf = config.GetString("robot.mjcf", r.mjcf);
  r.scene = config.GetString("robot.scene", r.scene);
  r.feet = config.GetStringList("robot.feet", r.feet);
  r.fps = config.GetDouble("robot.fps", r.fps);
  RequirePositive(r.fps, "robot.fps");
  return r;
}

KinematicSettings ReadKinematic(const Config& config) {
  config.CheckKnownKeys("kinematic", {"foot_contact_distance_m", "self_collision_min_tree_distance",
                                      "self_collision_exclude"});
  KinematicSettings k;
  k.foot_contact_distance_m =
      config.GetDouble("kinematic.foot_contact_distance_m", k.foot_contact_distance_m);
  RequireNonNegative(k.foot_contact_distance_m, "kinematic.foot_contact_distance_m");
  k.self_collision_min_tree_distance = IntIn(config, "kinematic.self_collision_min_tree_distance",
                                             k.self_collision_min_tree_distance, 1, 1000);
  for (const std::vector<std::string>& pair :
       config.GetStringListList("kinematic.self_collision_exclude", 2)) {
    k.self_collision_exclude.emplace_back(pair[0], pair[1]);
  }
  return k;
}

DynamicsSettings ReadDynamics(const Config& config) {
  config.CheckKnownKeys("dynamics", {"enabled", "smoothing_frames", "contact_tolerance_frames",
                                     "friction_coefficient", "zmp_margin_m"});
  DynamicsSettings dy;
  dy.enabled = config.GetBool("dynamics.enabled", dy.enabled);
  dy.smoothing_frames = IntIn(config, "dynamics.smoothing_frames", dy.smoothing_frames, 1, 61);
  if (dy.smoothing_frames % 2 == 0) {
    throw ConfigError(
        "dynamics.smoothing_frames: expected an odd number (a centred window), "
        "found " +
        std::to_string(dy.smoothing_frames));
  }
  dy.contact_tolerance_frames = IntIn(config, "dynamics.contact_tolerance_frames",
                                      dy.contact_tolerance_frames, 0, dy.smoothing_frames / 2);
  dy.friction_coefficient =
      config.GetDouble("dynamics.friction_coefficient", dy.friction_coefficient);
  RequirePositive(dy.friction_coefficient, "dynamics.friction_coefficient");
  dy.zmp_margin_m = config.GetDouble("dynamics.zmp_margin_m", dy.zmp_margin_m);
  RequireNonNegative(dy.zmp_margin_m, "dynamics.zmp_margin_m");
  return dy;
}

PhysicsSettings ReadPhysics(const Config& config) {
  config.CheckKnownKeys("physics",
                        {"free", "assisted", "fall_min_root_height_m", "fall_max_tilt_rad",
                         "reset_after_fall", "saturation_ratio", "assist_frequency_hz",
                         "assist_damping_ratio", "pd_kp", "pd_kd", "pd_gains", "torque_limits"});
  PhysicsSettings p;
  p.free = config.GetBool("physics.free", p.free);
  p.assisted = config.GetBool("physics.assisted", p.assisted);
  p.fall_min_root_height_m =
      config.GetDouble("physics.fall_min_root_height_m", p.fall_min_root_height_m);
  p.fall_max_tilt_rad = config.GetDouble("physics.fall_max_tilt_rad", p.fall_max_tilt_rad);
  RequirePositive(p.fall_max_tilt_rad, "physics.fall_max_tilt_rad");
  p.reset_after_fall = config.GetBool("physics.reset_after_fall", p.reset_after_fall);
  p.saturation_ratio = config.GetDouble("physics.saturation_ratio", p.saturation_ratio);
  RequirePositive(p.saturation_ratio, "physics.saturation_ratio");
  p.assist_frequency_hz = config.GetDouble("physics.assist_frequency_hz", p.assist_frequency_hz);
  RequirePositive(p.assist_frequency_hz, "physics.assist_frequency_hz");
  p.assist_damping_ratio = config.GetDouble("physics.assist_damping_ratio", p.assist_damping_ratio);
  RequireNonNegative(p.assist_damping_ratio, "physics.assist_damping_ratio");
  p.pd_kp = config.GetDouble("physics.pd_kp", p.pd_kp);
  p.pd_kd = config.GetDouble("physics.pd_kd", p.pd_kd);
  RequireNonNegative(p.pd_kp, "physics.pd_kp");
  RequireNonNegative(p.pd_kd, "physics.pd_kd");
  for (const auto& [name, gains] : config.GetDoubleListMap("physics.pd_gains", 2)) {
    RequireNonNegative(gains[0], "physics.pd_gains." + name + "[0]");
    RequireNonNegative(gains[1], "physics.pd_gains." + name + "[1]");
    p.pd_gains[name] = {gains[0], gains[1]};
  }
  p.torque_limits = config.GetDoubleMap("physics.torque_limits");
  for (const auto& [name, limit] : p.torque_limits) {
    RequirePositive(limit, "physics.torque_limits." + name);
  }
  return p;
}

void CheckAdvisory(const std::vector<std::string>& advisory) {
  const std::vector<std::string> names = CheckNames();
  for (const std::string& name : advisory) {
    if (std::find(names.begin(), names.end(), name) == names.end()) {
      throw ConfigError("checks.advisory: unknown check \"" + name +
                        "\" (checks: " + msgs::Join(names) + ")");
    }
  }
}

CheckThresholds ReadChecks(const Config& config) {
  config.CheckKnownKeys(
      "checks", {"max_penetration_m", "min_body_height_m", "max_body_speed_mps",
                 "max_joint_speed_radps", "joint_speed_limits", "max_joint_accel_radps2",
                 "joint_limit_tolerance_rad", "max_self_penetration_m", "max_foot_slide_mps",
                 "max_tracking_rms_rad", "max_torque_saturation_fraction", "max_falls",
                 "max_assist_force_ratio", "max_input_loss_fraction", "max_unsupported_force_ratio",
                 "max_zmp_outside_fraction", "advisory"});
  CheckThresholds c;
  const auto threshold = [&](const char* key, double* value) {
    *value = config.GetDouble(std::string("checks.") + key, *value);
    if (std::isnan(*value)) throw ConfigError(std::string("checks.") + key + ": NaN");
  };
  threshold("max_penetration_m", &c.max_penetration_m);
  threshold("min_body_height_m", &c.min_body_height_m);
  threshold("max_body_speed_mps", &c.max_body_speed_mps);
  threshold("max_joint_speed_radps", &c.max_joint_speed_radps);
  threshold("max_joint_accel_radps2", &c.max_joint_accel_radps2);
  threshold("joint_limit_tolerance_rad", &c.joint_limit_tolerance_rad);
  threshold("max_self_penetration_m", &c.max_self_penetration_m);
  threshold("max_foot_slide_mps", &c.max_foot_slide_mps);
  threshold("max_tracking_rms_rad", &c.max_tracking_rms_rad);
  threshold("max_torque_saturation_fraction", &c.max_torque_saturation_fraction);
  threshold("max_falls", &c.max_falls);
  threshold("max_assist_force_ratio", &c.max_assist_force_ratio);
  threshold("max_input_loss_fraction", &c.max_input_loss_fraction);
  threshold("max_unsupported_force_ratio", &c.max_unsupported_force_ratio);
  threshold("max_zmp_outside_fraction", &c.max_zmp_outside_fraction);
  c.advisory = config.GetStringList("checks.advisory", c.advisory);
  CheckAdvisory(c.advisory);
  c.joint_speed_limits = config.GetDoubleMap("checks.joint_speed_limits");
  RequirePositive(c.max_joint_speed_radps, "checks.max_joint_speed_radps");
  for (const auto& [name, limit] : c.joint_speed_limits) {
    RequirePositive(limit, "checks.joint_speed_limits." + name);
  }
  return c;
}

RenderSettings ReadRender(const Config& config) {
  // In two parts: clang-format puts a braced list of more than 20 strings one per line.
  std::vector<std::string> keys = {
      "enabled", "width",  "height",    "shadows",          "reflections",  "msaa_samples",
      "video",   "ffmpeg", "video_fps", "max_video_frames", "sheet_columns"};
  keys.insert(keys.end(),
              {"sheet_rows", "tile_width", "tile_height", "camera_distance_m", "camera_azimuth_deg",
               "camera_elevation_deg", "camera_height_m", "show_physics", "physics_offset_m"});
  config.CheckKnownKeys("render", keys);
  RenderSettings v;
  v.enabled = config.GetBool("render.enabled", v.enabled);
  v.width = IntIn(config, "render.width", v.width, 16, 4096);
  v.height = IntIn(config, "render.height", v.height, 16, 4096);
  v.shadows = config.GetBool("render.shadows", v.shadows);
  v.reflections = config.GetBool("render.reflections", v.reflections);
  v.msaa_samples = IntIn(config, "render.msaa_samples", v.msaa_samples, 0, 16);
  v.video = config.GetString("render.video", v.video);
  if (v.video != "mp4" && v.video != "gif" && v.video != "none") {
    throw ConfigError("render.video: expected mp4, gif or none, found \"" + v.video + "\"");
  }
  v.ffmpeg = config.GetString("render.ffmpeg", v.ffmpeg);
  v.video_fps = config.GetDouble("render.video_fps", v.video_fps);
  RequirePositive(v.video_fps, "render.video_fps");
  v.max_video_frames = IntIn(config, "render.max_video_frames", v.max_video_frames, 2, 100000);
  v.sheet_columns = IntIn(config, "render.sheet_columns", v.sheet_columns, 1, 16);
  v.sheet_rows = IntIn(config, "render.sheet_rows", v.sheet_rows, 1, 16);
  v.tile_width = IntIn(config, "render.tile_width", v.tile_width, 16, 4096);
  v.tile_height = IntIn(config, "render.tile_height", v.tile_height, 16, 4096);
  v.camera_distance_m = config.GetDouble("render.camera_distance_m", v.camera_distance_m);
  RequirePositive(v.camera_distance_m, "render.camera_distance_m");
  v.camera_azimuth_deg = config.GetDouble("render.camera_azimuth_deg", v.camera_azimuth_deg);
  v.camera_elevation_deg = config.GetDouble("render.camera_elevation_deg", v.camera_elevation_deg);
  v.camera_height_m = config.GetDouble("render.camera_height_m", v.camera_height_m);
  v.show_physics = config.GetBool("render.show_physics", v.show_physics);
  v.physics_offset_m = config.GetDouble("render.physics_offset_m", v.physics_offset_m);
  RequireNonNegative(v.physics_offset_m, "render.physics_offset_m");
  return v;
}

StreamSettings ReadStream(const Config& config) {
  config.CheckKnownKeys("stream", {"realtime", "buffer_frames", "delay_s", "idle_timeout_s",
                                   "report_period_s", "max_streams"});
  StreamSettings t;
  t.realtime = config.GetBool("stream.realtime", t.realtime);
  t.buffer_frames = IntIn(config, "stream.buffer_frames", t.buffer_frames, 1, 100000);
  t.delay_s = config.GetDouble("stream.delay_s", t.delay_s);
  RequireNonNegative(t.delay_s, "stream.delay_s");
  t.idle_timeout_s = config.GetDouble("stream.idle_timeout_s", t.idle_timeout_s);
  RequirePositive(t.idle_timeout_s, "stream.idle_timeout_s");
  t.report_period_s = config.GetDouble("stream.report_period_s", t.report_period_s);
  RequirePositive(t.report_period_s, "stream.report_period_s");
  t.max_streams = IntIn(config, "stream.max_streams", t.max_streams, 1, 1000);
  return t;
}

NetworkSettings ReadNetwork(const Config& config) {
  config.CheckKnownKeys("network", {"retarget_endpoint", "pub_endpoint", "allow_remote"});
  NetworkSettings n;
  n.retarget_endpoint = config.GetString("network.retarget_endpoint", msgs::kRetargetPubEndpoint);
  n.pub_endpoint = config.GetString("network.pub_endpoint", msgs::kSimPubEndpoint);
  n.allow_remote = config.GetBool("network.allow_remote", n.allow_remote);
  return n;
}

}  // namespace

SimSettings LoadSimSettings(const Config& config) {
  config.CheckKnownKeys("", {"robot", "kinematic", "dynamics", "physics", "checks", "render",
                             "stream", "network", "output_dir", "threads"});
  SimSettings s;
  s.robot = ReadRobot(config);
  s.kinematic = ReadKinematic(config);
  s.dynamics = ReadDynamics(config);
  s.physics = ReadPhysics(config);
  s.checks = ReadChecks(config);
  s.render = ReadRender(config);
  s.stream = ReadStream(config);
  s.network = ReadNetwork(config);
  s.output_dir = config.GetString("output_dir", s.output_dir);
  s.threads = IntIn(config, "threads", s.threads, 1, 16);
  return s;
}

void ResolveRobotFiles(const std::string& config_path, const std::vector<std::string>& overrides,
                       RobotSettings* robot) {
  if (config_path.empty()) return;
  const std::filesystem::path folder = std::filesystem::path(config_path).parent_path();
  const auto resolve = [&](const std::string& key, std::string* file) {
    for (const std::string& o : overrides) {
      if (o.rfind(key + "=", 0) == 0) return;
    }
    if (!file->empty() && std::filesystem::path(*file).is_relative()) {
      *file = (folder / *file).lexically_normal().string();
    }
  };
  resolve("robot.mjcf", &robot->mjcf);
  resolve("robot.scene", &robot->scene);
}

}  // namespace kinema::sim
