// Settings of the sim node and its validation: the robot (which bodies are feet, where its
// files are), the kinematic and physics checks, the pass/fail thresholds, rendering, streaming
// and the network. Plain structs with defaults; LoadSimSettings fills them from a YAML
// configuration (msgs::Config), whose keys mirror the fields: `checks.max_penetration_m`, ...
//
// Per-robot values live in a YAML file such as assets/robots/unitree_g1/sim.yaml, the commented
// reference of every key. Nothing here is specific to one robot: the defaults suit a humanoid
// of about human size, and a robot's file overrides them.
#pragma once

#include <map>
#include <string>
#include <utility>
#include <vector>

#include "msgs/runtime/config.h"

namespace kinema::sim {

struct RobotSettings {
  // The robot MJCF the frames are computed for: its hash (retarget::RobotModel::hash) must be
  // the frames' model_hash. No default: given on the command line (--robot) or in the config.
  std::string mjcf;
  // Optional: an MJCF that includes the robot and adds a floor (and lights, textures) for
  // physics and pictures. Empty: `mjcf` itself, which then must contain a floor. Frames that
  // carry this file's hash are accepted as well.
  std::string scene;
  std::vector<std::string> feet;  // foot bodies, e.g. {"left_ankle_roll_link", ...}; >= 1
  double fps = 30.0;  // Hz, nominal rate of the robot frames (RobotFrame carries no rate)
};

struct KinematicSettings {
  // A foot is in contact when one of its collision geoms is within this distance of the
  // ground (m). Sliding is measured only while a foot is in contact.
  double foot_contact_distance_m = 0.01;
  // Bodies closer than this many edges in the kinematic tree never count as a self-collision
  // (1 = only parent and child are exempt; MuJoCo already filters those).
  int self_collision_min_tree_distance = 2;
  // Further body pairs that may touch (e.g. parts designed to rub), by body name.
  std::vector<std::pair<std::string, std::string>> self_collision_exclude;
};

// The dynamic feasibility check (dynamics_checker.h).
struct DynamicsSettings {
  bool enabled = true;
  // Frames the required ground wrench is averaged over (odd): finite-difference accelerations
  // of 30 fps frames are noisy, and a human's ground reaction is smooth over ~0.15 s.
  int smoothing_frames = 5;
  // Contacts of this many frames either side of a frame count as its support too (<= half the
  // smoothing window): a contact's onset is a threshold crossing between 30 fps frames.
  int contact_tolerance_frames = 1;
  double friction_coefficient = 0.7;  // foot on floor (rubber on concrete: 0.6-0.9)
  // How far outside the support polygon the zero-moment point may be before a frame counts:
  // contact points are sampled geom points, a real sole rolls over its edges, and the robot's
  // mass distribution is not the human's whose motion it replays.
  double zmp_margin_m = 0.05;
};

struct PhysicsSettings {
  bool free = true;      // simulate with a free floating base (does the robot stay up?)
  bool assisted = true;  // simulate with the root held on the reference by a spring-damper
  // Fall: the simulated root body is below this height (m) while the reference root is not,
  // or its up axis is more than fall_max_tilt_rad away from the reference root's up axis.
  double fall_min_root_height_m = 0.45;
  double fall_max_tilt_rad = 1.0;
  bool reset_after_fall = true;    // put the robot back on the reference after a fall and go on
  double saturation_ratio = 0.99;  // an actuator at >= this fraction of its limit is saturated
  // Assistance spring-damper: natural frequency (Hz) and damping ratio; the gains scale with
  // the robot's mass and its whole-body inertia about the root.
  double assist_frequency_hz = 2.0;
  double assist_damping_ratio = 1.0;
  // PD gains for joints without a position actuator (motors, or no actuator at all):
  // torque = kp * (q_ref - q) + kd * (qd_ref - qd). Per joint: name or glob pattern -> {kp, kd}.
  double pd_kp = 0.0;  // N·m/rad
  double pd_kd = 0.0;  // N·m·s/rad
  std::map<std::string, std::pair<double, double>> pd_gains;
  // Torque limits (N·m) for joints whose actuator has no force range (or that have none):
  // name or glob pattern -> limit. Joints without any limit are left out of torque use.
  std::map<std::string, double> torque_limits;
};

// Pass/fail thresholds. A check passes when its metric is within its threshold; a threshold of
// .inf (YAML) disables a check of the "at most" kind.
struct CheckThresholds {
  double max_penetration_m = 0.02;      // deepest robot-ground penetration, any frame
  double min_body_height_m = -0.05;     // lowest body origin (ProtoMotions rejects below -5 cm)
  double max_body_speed_mps = 15.0;     // fastest body origin (ProtoMotions: 15 m/s)
  double max_joint_speed_radps = 40.0;  // fastest joint (ProtoMotions: 40 rad/s)
  std::map<std::string, double> joint_speed_limits;  // per joint (name or glob), rad/s
  double max_joint_accel_radps2 = 1000.0;            // largest finite-difference joint acceleration
  double joint_limit_tolerance_rad = 0.01;           // how far outside its range a joint may go
  double max_self_penetration_m = 0.01;              // deepest contact between non-adjacent bodies
  double max_foot_slide_mps = 0.1;                   // mean horizontal foot speed while in contact
  double max_tracking_rms_rad = 0.25;  // mean per-frame RMS joint tracking error (free physics)
  double max_torque_saturation_fraction = 0.2;  // frames with a saturated actuator (free)
  double max_falls = 0;                         // falls in free physics
  double max_assist_force_ratio = 0.25;         // mean assistance force / robot weight (assisted)
  double max_input_loss_fraction = 0.05;        // (missing + late) / expected frames
  // Dynamic feasibility (dynamics): mean ground force the contacts cannot supply, fraction of
  // the weight, and the fraction of supported frames with the zero-moment point outside the
  // support polygon (beyond dynamics.zmp_margin_m). Calibrated on real motion capture (the
  // hopping and jumping clip of ../shared/data, retargeted): 0.05-0.08 and 0.11-0.14 on
  // kinema_humanoid and the G1; a floating motion needs 1.
  double max_unsupported_force_ratio = 0.15;
  double max_zmp_outside_fraction = 0.2;
  // Checks reported but not part of the verdict. By default the open-loop physics checks: a
  // position-servo robot with no balance controller falls replaying even real motion capture,
  // so falls, torque saturation and the assisting force measure the missing controller rather
  // than the motion (the dynamics checks judge the motion).
  std::vector<std::string> advisory = {"no_fall", "torque", "assistance"};
};

struct RenderSettings {
  bool enabled = true;  // pictures (contact sheet, video); plots never need OpenGL
  int width = 480;      // video frame size, pixels
  int height = 360;
  bool shadows = false;           // shadow mapping (about 2-3x slower in software rendering)
  bool reflections = false;       // mirror images in reflective floors (draws the scene twice)
  int msaa_samples = 4;           // multisampling of the offscreen buffer; 0 = off
  std::string video = "mp4";      // "mp4" (ffmpeg), "gif", "none"; mp4 falls back to gif
  std::string ffmpeg = "ffmpeg";  // program used for mp4
  double video_fps = 10.0;        // frames per second of the video (every k-th robot frame)
  int max_video_frames = 600;     // longer streams keep every 2nd, 4th, ... stored frame
  int sheet_columns = 4;          // contact sheet layout
  int sheet_rows = 2;
  int tile_width = 288;  // contact sheet tile size, pixels
  int tile_height = 216;
  double camera_distance_m = 3.0;     // camera from the look-at point
  double camera_azimuth_deg = 140.0;  // MuJoCo free-camera azimuth
  double camera_elevation_deg = -15.0;
  double camera_height_m = 0.75;  // look-at point height; x and y follow the root
  bool show_physics = true;       // draw the free-physics robot too, in orange
  // Where: beside the reference, this far to the camera's right (m); 0 overlays it on the
  // reference as a translucent ghost.
  double physics_offset_m = 0.9;
};

struct StreamSettings {
  bool realtime = true;          // play frames at their nominal times (false: on arrival)
  int buffer_frames = 90;        // bounded playout buffer; overflow drops the oldest frame
  double delay_s = 0.1;          // playout delay after the first frame of a stream, s
  double idle_timeout_s = 3.0;   // a stream without frames for this long ends (final report)
  double report_period_s = 1.0;  // rolling SimReport period, s
  int max_streams = 8;           // streams played at once; frames of further ones are dropped
};

struct NetworkSettings {
  std::string retarget_endpoint;  // where robot/frame and robot/description come from
  std::string pub_endpoint;       // where sim/report and sim/status go (bind)
  bool allow_remote = false;      // permit binding a non-loopback tcp address
};

struct SimSettings {
  RobotSettings robot;
  KinematicSettings kinematic;
  DynamicsSettings dynamics;
  PhysicsSettings physics;
  CheckThresholds checks;
  RenderSettings render;
  StreamSettings stream;
  NetworkSettings network;  // defaults: msgs/topics.h
  std::string output_dir;   // streaming: report files per finished stream (empty = none)
  int threads = 2;          // batch validation: stages run on up to this many threads
};

// Reads every section from `config` (missing keys keep their defaults). Throws
// msgs::ConfigError for an unknown key (naming the valid ones), a wrong type, or a value out
// of range (e.g. a negative distance, fps <= 0, an unknown video format).
SimSettings LoadSimSettings(const msgs::Config& config);

// Makes a relative robot.mjcf or robot.scene read from the config file at `config_path`
// relative to that file's folder, as the retargeting config's robot.mjcf (a value given with
// --set, one of `overrides`, stays relative to the working directory like any command-line path).
void ResolveRobotFiles(const std::string& config_path, const std::vector<std::string>& overrides,
                       RobotSettings* robot);

// The name of every check the verdict can make (report.h), in report order.
std::vector<std::string> CheckNames();

// Whether `name` matches the glob `pattern` ('*', '?', '[...]' as in fnmatch).
bool MatchesPattern(const std::string& pattern, const std::string& name);

}  // namespace kinema::sim
