// Writes, or checks, the committed seed corpus of the decoder fuzz targets:
// tests/fuzz/corpus/<type>/<name>.msgpack, a handful of small valid messages per message type
// plus edge cases (extreme values, encodings that Encode never writes but decoders accept, and a
// future version that must be rejected).
//
//   build/tests/fuzz/write_seed_corpus tests/fuzz/corpus           # regenerate it
//   build/tests/fuzz/write_seed_corpus --check tests/fuzz/corpus   # is it current? (ctest)
//
// Each seed is decoded first: the valid ones must decode and the others must be rejected, so a
// schema change that invalidates the corpus fails here rather than silently weakening the
// fuzzers. Values use only + - * / and sqrt, which are exactly rounded, so every compiler writes
// the same bytes.
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <iterator>
#include <limits>
#include <map>
#include <msgpack.hpp>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "msgs/decode_error.h"
#include "msgs/limits.h"
#include "msgs/motion_command.h"
#include "msgs/node_status.h"
#include "msgs/robot_description.h"
#include "msgs/smpl_frame.h"

namespace kinema::msgs {
namespace {

namespace fs = std::filesystem;

struct Seed {
  std::string type;   // folder: the message's type tag
  std::string name;   // file name, without .msgpack
  std::string bytes;  // the message
  bool valid;         // whether its decoder must accept it
};

// ---- hand-made encodings ------------------------------------------------------------------

using ValueWriter = std::function<void(msgpack::packer<msgpack::sbuffer>&)>;

// `bytes` (a message map) with `key`'s value replaced, or the key appended when absent.
std::string WithKey(const std::string& bytes, const std::string& key, const ValueWriter& value) {
  const msgpack::object_handle h = msgpack::unpack(bytes.data(), bytes.size());
  const msgpack::object_map& map = h.get().via.map;
  bool present = false;
  for (uint32_t i = 0; i < map.size; ++i) present |= map.ptr[i].key.as<std::string>() == key;
  msgpack::sbuffer out;
  msgpack::packer<msgpack::sbuffer> p(out);
  p.pack_map(map.size + (present ? 0 : 1));
  for (uint32_t i = 0; i < map.size; ++i) {
    p.pack(map.ptr[i].key);
    if (map.ptr[i].key.as<std::string>() == key) {
      value(p);
    } else {
      p.pack(map.ptr[i].val);
    }
  }
  if (!present) {
    p.pack(key);
    value(p);
  }
  return std::string(out.data(), out.size());
}

// A float array written as float64 elements, which decoders accept for float32 fields: mutating
// such a seed reaches the float32 range checks, which float32 seeds almost never do.
ValueWriter Doubles(const std::vector<float>& values) {
  return [values](auto& p) { p.pack(std::vector<double>(values.begin(), values.end())); };
}
ValueWriter Double(double value) {
  return [value](auto& p) { p.pack_double(value); };
}

std::string FutureVersion(const std::string& bytes) {
  return WithKey(bytes, "v", [](auto& p) { p.pack(2); });
}

// ---- sample values ------------------------------------------------------------------------

std::array<float, 4> Unit(float w, float x, float y, float z) {
  const float n = std::sqrt(w * w + x * x + y * y + z * z);
  return {w / n, x / n, y / n, z / n};
}

// A mid-stride frame: every joint rotated a little about a different axis.
SmplFrame WalkFrame() {
  SmplFrame f;
  f.stream = "demo-walk";
  f.seq = 1041;
  f.frame = 40;
  f.segment = 1;
  f.t_mono_ns = 86'400'123'456'789;
  f.t_wall_ns = 1'765'500'000'123'456'789;
  f.root_translation = {0.125f, 0.93f, 1.5f};
  f.root_orientation = Unit(8.0f, 0.25f, 1.0f, -0.5f);
  for (int j = 0; j < kSmplJointCount; ++j) {
    const std::array<float, 4> q = j == 0 ? f.root_orientation
                                          : Unit(6.0f, 0.5f * (j % 3) - 0.5f,
                                                 0.25f * (j % 5) - 0.5f, 0.125f * (j % 7) - 0.375f);
    for (int k = 0; k < 4; ++k) f.local_rotations[4 * j + k] = q[k];
    f.joint_positions[3 * j] = 0.125f + 0.03125f * (j % 4) - 0.0625f * (j % 2);
    f.joint_positions[3 * j + 1] = 0.93f + 0.0625f * (j % 6) - 0.25f * (j % 3);
    f.joint_positions[3 * j + 2] = 1.5f + 0.015625f * j;
  }
  return f;
}

SmplFrame IdentityFrame() {
  SmplFrame f;
  f.stream = "s";
  for (int j = 0; j < kSmplJointCount; ++j) f.local_rotations[4 * j] = 1.0f;
  return f;
}

std::vector<std::string> G1JointNames() {
  std::vector<std::string> names;
  for (const char* side : {"left", "right"}) {
    for (const char* j : {"hip_pitch", "hip_roll", "hip_yaw", "knee", "ankle_pitch", "ankle_roll"})
      names.push_back(std::string(side) + "_" + j + "_joint");
  }
  for (const char* j : {"waist_yaw", "waist_roll", "waist_pitch"})
    names.push_back(j + std::string("_joint"));
  for (const char* side : {"left", "right"}) {
    for (const char* j : {"shoulder_pitch", "shoulder_roll", "shoulder_yaw", "elbow", "wrist_roll",
                          "wrist_pitch", "wrist_yaw"})
      names.push_back(std::string(side) + "_" + j + "_joint");
  }
  return names;
}

RobotDescription G1Description() {
  RobotDescription d;
  d.robot = "unitree_g1";
  d.joint_names = G1JointNames();
  for (size_t i = 0; i < d.joint_names.size(); ++i) {
    d.lower_limits.push_back(-2.5f + 0.125f * (i % 4));
    d.upper_limits.push_back(2.75f - 0.25f * (i % 3));
  }
  d.root_body = "pelvis";
  d.model_hash = "9f86d081884c7d659a2feaa0c55ad015a3bf4f1b2b0b822cd15d6c15b0f00a08";
  d.seq = 3;
  d.t_wall_ns = 1'765'500'000'000'000'000;
  return d;
}

RobotFrame G1Frame() {
  RobotFrame f;
  f.stream = "demo-walk";
  f.seq = 1040;
  f.source_seq = 1041;
  f.frame = 40;
  f.t_mono_ns = 86'400'125'000'000;
  f.t_wall_ns = 1'765'500'000'123'456'789;
  f.source_t_mono_ns = 86'400'123'456'789;
  f.root_position = {1.5f, -0.125f, 0.79f};
  f.root_orientation = Unit(8.0f, 0.0f, 0.0f, 1.0f);
  for (int i = 0; i < 29; ++i) {
    f.joint_positions.push_back(0.0625f * (i % 9) - 0.25f);
    f.joint_velocities.push_back(0.5f * (i % 5) - 1.0f);
  }
  f.residual = 0.0041f;
  f.model_hash = G1Description().model_hash;
  return f;
}

// ---- the corpus ---------------------------------------------------------------------------

void AddSmplFrames(std::vector<Seed>& seeds) {
  const char* t = SmplFrame::kType;
  const SmplFrame walk = WalkFrame();
  seeds.push_back({t, "walk", Encode(walk), true});
  seeds.push_back({t, "first_identity", Encode(IdentityFrame()), true});
  SmplFrame last = walk;
  last.end_of_stream = true;
  last.segment = UINT32_MAX;
  last.seq = UINT64_MAX;
  last.t_mono_ns = std::numeric_limits<int64_t>::min();
  last.fps = 120.0f;
  last.stream = std::string(kMaxStreamIdBytes, 'x');  // the longest stream id allowed
  seeds.push_back({t, "extremes_eos", Encode(last), true});
  // Numbers as msgpack integers and float64, and an unknown key: all accepted.
  std::string loose = WithKey(Encode(IdentityFrame()), "fps", [](auto& p) { p.pack(30); });
  loose = WithKey(loose, "root_pos", [](auto& p) { p.pack(std::vector<double>{0.5, 1, -2}); });
  loose = WithKey(loose, "extra", [](auto& p) { p.pack("ignored"); });
  seeds.push_back({t, "integers_and_doubles", loose, true});
  seeds.push_back({t, "future_version", FutureVersion(Encode(walk)), false});
}

void AddMotionCommands(std::vector<Seed>& seeds) {
  const char* t = MotionCommand::kType;
  MotionCommand start;
  start.stream = "demo-walk";
  start.text = "a person walks forward, then turns left and waves";
  seeds.push_back({t, "start", Encode(start), true});
  MotionCommand append = start;
  append.action = CommandAction::kAppend;
  append.text = "then sits down";
  append.embedding = std::vector<float>{0.5f, -0.25f, 0.125f, 0.0f, 1.0f, -1.0f, 0.75f, 0.0625f};
  append.seed = 42;
  append.guidance_scale = 4.0f;
  append.sampling_steps = 50;
  append.max_duration = 6.5f;
  msgpack::sbuffer options;
  msgpack::packer<msgpack::sbuffer>(options).pack(
      std::map<std::string, std::string>{{"idle_prompt", "a person stands still"}});
  append.options_msgpack.assign(options.data(), options.size());
  seeds.push_back({t, "append_all_options", Encode(append), true});
  MotionCommand stop;
  stop.stream = "demo-walk";
  stop.action = CommandAction::kStop;
  seeds.push_back({t, "stop", Encode(stop), true});
  MotionCommand embedding_only;
  embedding_only.stream = "e";
  embedding_only.embedding = std::vector<float>(16, 0.25f);
  embedding_only.sampling_steps = 1000;
  embedding_only.guidance_scale = 0.0f;
  seeds.push_back({t, "embedding_only", Encode(embedding_only), true});
  std::string doubles = WithKey(Encode(append), "embedding", Doubles(*append.embedding));
  doubles = WithKey(doubles, "guidance", Double(2.5));
  doubles = WithKey(doubles, "max_duration", Double(0.25));
  seeds.push_back({t, "doubles", doubles, true});
  // A nil optional counts as absent.
  seeds.push_back(
      {t, "nil_seed", WithKey(Encode(start), "seed", [](auto& p) { p.pack_nil(); }), true});
  seeds.push_back({t, "future_version", FutureVersion(Encode(start)), false});
}

void AddCommandReplies(std::vector<Seed>& seeds) {
  const char* t = CommandReply::kType;
  seeds.push_back({t, "accepted", Encode(CommandReply{true, "", "demo-walk", {}}), true});
  seeds.push_back(
      {t, "rejected",
       Encode(CommandReply{false, "motion_command.steps: expected 1 to 1000, found 0", "demo", {}}),
       true});
  seeds.push_back({t, "undecodable_command",
                   Encode(CommandReply{false, "motion_command: empty message", "", {}}), true});
  seeds.push_back({t, "unknown_words",
                   Encode(CommandReply{true, "started", "demo", {"briskly", "caf\xc3\xa9"}}),
                   true});
  seeds.push_back(
      {t, "future_version", FutureVersion(Encode(CommandReply{true, "", "s", {}})), false});
}

void AddRobotDescriptions(std::vector<Seed>& seeds) {
  const char* t = RobotDescription::kType;
  seeds.push_back({t, "unitree_g1", Encode(G1Description()), true});
  RobotDescription none;
  none.robot = "rigid";
  none.root_body = "base";
  seeds.push_back({t, "no_joints", Encode(none), true});
  RobotDescription most;  // kMaxRobotJoints joints, short names, equal limits allowed
  most.robot = "r";
  most.root_body = "b";
  for (size_t i = 0; i < kMaxRobotJoints; ++i) {
    most.joint_names.push_back("j" + std::to_string(i));
    most.lower_limits.push_back(0.25f * (i % 3));
    most.upper_limits.push_back(0.25f * (i % 3) + 0.5f * (i % 2));
  }
  seeds.push_back({t, "max_joints", Encode(most), true});
  const RobotDescription g1 = G1Description();
  seeds.push_back({t, "doubles",
                   WithKey(WithKey(Encode(g1), "lower", Doubles(g1.lower_limits)), "upper",
                           Doubles(g1.upper_limits)),
                   true});
  seeds.push_back({t, "future_version", FutureVersion(Encode(G1Description())), false});
}

void AddRobotFrames(std::vector<Seed>& seeds) {
  const char* t = RobotFrame::kType;
  seeds.push_back({t, "unitree_g1", Encode(G1Frame()), true});
  RobotFrame empty;
  empty.stream = "s";
  empty.end_of_stream = true;
  seeds.push_back({t, "no_joints_eos", Encode(empty), true});
  const RobotFrame g1 = G1Frame();
  std::string doubles = WithKey(Encode(g1), "q", Doubles(g1.joint_positions));
  doubles = WithKey(doubles, "qd", Doubles(g1.joint_velocities));
  doubles = WithKey(doubles, "root_pos", Doubles({1.5f, -0.125f, 0.79f}));
  doubles = WithKey(doubles, "residual", Double(0.004));
  seeds.push_back({t, "doubles", doubles, true});
  seeds.push_back({t, "future_version", FutureVersion(Encode(G1Frame())), false});
}

void AddNodeStatuses(std::vector<Seed>& seeds) {
  const char* t = NodeStatus::kType;
  NodeStatus running;
  running.node = "retarget";
  running.pid = 4242;
  running.state = NodeState::kRunning;
  running.uptime_s = 3600.25;
  running.seq = 3600;
  running.t_wall_ns = 1'765'500'000'000'000'000;
  running.counters = {108000, 108000, 3, 1, {}};
  running.last_errors = {{"decode", "smpl_frame.pos: expected an array of 66 numbers"}};
  running.endpoint = "ipc:///tmp/kinema/retarget.pub";
  running.topics = {"robot/description", "robot/frame", "retarget/status"};
  seeds.push_back({t, "running", Encode(running), true});
  NodeStatus starting;
  starting.node = "generation";
  starting.pid = UINT32_MAX;
  seeds.push_back({t, "starting_empty", Encode(starting), true});
  NodeStatus error = running;
  error.node = "sim";
  error.state = NodeState::kError;
  error.last_errors = {{"config", "sim.yaml: unknown key \"fsp\" (did you mean \"fps\"?)"},
                       {"model", "cannot open scene.xml"},
                       {"transport", "cannot bind ipc:///tmp/kinema/sim.pub"}};
  seeds.push_back({t, "error", Encode(error), true});
  seeds.push_back({t, "future_version", FutureVersion(Encode(running)), false});
}

void AddSimReports(std::vector<Seed>& seeds) {
  const char* t = SimReport::kType;
  SimReport rolling;
  rolling.stream = "demo-walk";
  rolling.seq = 7;
  rolling.t_wall_ns = 1'765'500'007'000'000'000;
  rolling.frames = 210;
  rolling.passed = true;
  rolling.metrics = {{"max_penetration_m", 0.0035}, {"foot_slide_mps", 0.021}};
  rolling.checks = {{"penetration", true}, {"foot_slide", true}};
  seeds.push_back({t, "rolling", Encode(rolling), true});
  SimReport final_report = rolling;
  final_report.final = true;
  final_report.passed = false;
  final_report.frames = 300;
  // Metrics may be NaN ("no contact frames") or infinite.
  final_report.metrics["contact_ratio"] = std::numeric_limits<double>::quiet_NaN();
  final_report.metrics["max_torque_ratio"] = std::numeric_limits<double>::infinity();
  final_report.checks["torque_limits"] = false;
  seeds.push_back({t, "final_failed_nan", Encode(final_report), true});
  SimReport empty;
  empty.stream = "s";
  seeds.push_back({t, "empty", Encode(empty), true});
  seeds.push_back({t, "future_version", FutureVersion(Encode(rolling)), false});
}

std::vector<Seed> Corpus() {
  std::vector<Seed> seeds;
  AddSmplFrames(seeds);
  AddMotionCommands(seeds);
  AddCommandReplies(seeds);
  AddRobotDescriptions(seeds);
  AddRobotFrames(seeds);
  AddNodeStatuses(seeds);
  AddSimReports(seeds);
  return seeds;
}

// ---- checking and writing -----------------------------------------------------------------

const std::map<std::string, std::function<void(std::string_view)>>& Decoders() {
  static const auto* decoders = new std::map<std::string, std::function<void(std::string_view)>>{
      {SmplFrame::kType, [](std::string_view b) { DecodeSmplFrame(b); }},
      {MotionCommand::kType, [](std::string_view b) { DecodeMotionCommand(b); }},
      {CommandReply::kType, [](std::string_view b) { DecodeCommandReply(b); }},
      {RobotDescription::kType, [](std::string_view b) { DecodeRobotDescription(b); }},
      {RobotFrame::kType, [](std::string_view b) { DecodeRobotFrame(b); }},
      {NodeStatus::kType, [](std::string_view b) { DecodeNodeStatus(b); }},
      {SimReport::kType, [](std::string_view b) { DecodeSimReport(b); }},
  };
  return *decoders;
}

// The decoder's error, or nullopt when it accepts the seed.
std::optional<std::string> DecodeSeed(const Seed& seed) {
  try {
    Decoders().at(seed.type)(seed.bytes);
    return std::nullopt;
  } catch (const DecodeError& e) {
    return std::string(e.what());
  }
}

std::optional<std::string> ReadFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::nullopt;
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

fs::path SeedPath(const fs::path& dir, const Seed& seed) {
  return dir / seed.type / (seed.name + ".msgpack");
}

int Run(const fs::path& dir, bool check) {
  const std::vector<Seed> seeds = Corpus();
  int problems = 0;
  for (const Seed& seed : seeds) {
    const std::optional<std::string> error = DecodeSeed(seed);
    if (seed.valid && error) {
      std::cerr << seed.type << "/" << seed.name << ": expected to decode, but: " << *error << "\n";
      ++problems;
    } else if (!seed.valid && !error) {
      std::cerr << seed.type << "/" << seed.name << ": expected a DecodeError, but it decoded\n";
      ++problems;
    }
  }
  if (problems > 0) return 1;

  std::set<fs::path> expected;
  for (const Seed& seed : seeds) {
    const fs::path path = SeedPath(dir, seed);
    expected.insert(path);
    if (check) {
      if (ReadFile(path) != seed.bytes) {
        std::cerr << path.string() << ": missing or out of date\n";
        ++problems;
      }
    } else {
      fs::create_directories(path.parent_path());
      std::ofstream(path, std::ios::binary) << seed.bytes;
    }
  }
  for (const auto& [type, decode] : Decoders()) {
    if (!fs::is_directory(dir / type)) continue;
    for (const fs::directory_entry& entry : fs::directory_iterator(dir / type)) {
      if (expected.count(entry.path()) > 0) continue;
      std::cerr << entry.path().string() << ": not a seed of this program"
                << (check ? "\n" : ", removed\n");
      if (check) {
        ++problems;
      } else {
        fs::remove(entry.path());
      }
    }
  }
  if (problems > 0) {
    std::cerr << "regenerate with: write_seed_corpus " << dir.string() << "\n";
    return 1;
  }
  std::cout << (check ? "checked " : "wrote ") << seeds.size() << " seeds in " << dir.string()
            << "\n";
  return 0;
}

}  // namespace
}  // namespace kinema::msgs

int main(int argc, char** argv) {
  const bool check = argc == 3 && std::string_view(argv[1]) == "--check";
  if (argc != 2 + (check ? 1 : 0)) {
    std::cerr << "usage: write_seed_corpus [--check] DIR   (DIR: tests/fuzz/corpus)\n";
    return 2;
  }
  try {
    return kinema::msgs::Run(argv[argc - 1], check);
  } catch (const std::exception& e) {
    std::cerr << "write_seed_corpus: " << e.what() << "\n";
    return 1;
  }
}
