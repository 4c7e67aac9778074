// Every message type round-trips, and every decoder rejects hand-built bad inputs with a
// DecodeError that names the field: wrong types, wrong lengths, NaN, missing keys, unknown
// type, future version, truncation, random bytes, huge declared lengths.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <msgpack.hpp>
#include <random>
#include <regex>
#include <set>
#include <sstream>
#include <string>

#include "msgs/decode_error.h"
#include "msgs/limits.h"
#include "msgs/motion_command.h"
#include "msgs/node_status.h"
#include "msgs/robot_description.h"
#include "msgs/smpl_frame.h"
#include "msgs/text_rules.h"

namespace kinema::msgs {
namespace {

SmplFrame SampleFrame() {
  SmplFrame f;
  f.stream = "demo";
  f.seq = 41;
  f.frame = 40;
  f.segment = 1;
  f.t_mono_ns = 123456789012;
  f.t_wall_ns = 1765500000000000000;
  f.fps = 30.0f;
  f.root_translation = {0.1f, 0.95f, -2.0f};
  const float h = std::sqrt(0.5f);
  f.root_orientation = {h, 0.0f, h, 0.0f};
  for (int j = 0; j < kSmplJointCount; ++j) {
    f.local_rotations[4 * j] = 1.0f;  // identity quaternions...
    for (int k = 0; k < 3; ++k) f.joint_positions[3 * j + k] = 0.01f * j + k;
  }
  f.local_rotations[0] = h;  // ...except the root, which equals root_orientation
  f.local_rotations[2] = h;
  f.end_of_stream = true;
  return f;
}

MotionCommand SampleCommand() {
  MotionCommand c;
  c.stream = "demo";
  c.action = CommandAction::kAppend;
  c.text = "a person turns left and waves";
  c.embedding = std::vector<float>{0.5f, -0.25f, 0.0f};
  c.seed = 7;
  c.guidance_scale = 4.0f;
  c.sampling_steps = 50;
  c.sampler = "dpm-solver++";
  c.max_duration = 6.5f;
  msgpack::sbuffer options;
  msgpack::packer<msgpack::sbuffer> p(options);
  p.pack_map(1);
  p.pack("idle_prompt");
  p.pack("a person stands still");
  c.options_msgpack.assign(options.data(), options.size());
  return c;
}

RobotDescription SampleDescription() {
  RobotDescription d;
  d.robot = "kinema_humanoid";
  d.joint_names = {"left_hip_pitch", "left_knee", "waist_yaw"};
  d.lower_limits = {-2.5f, 0.0f, -2.6f};
  d.upper_limits = {2.8f, 2.8f, 2.6f};
  d.root_body = "pelvis";
  d.model_hash = "9f86d081884c7d65";
  d.seq = 3;
  d.t_wall_ns = 1765500000000000000;
  return d;
}

RobotFrame SampleRobotFrame() {
  RobotFrame f;
  f.stream = "demo";
  f.seq = 10;
  f.source_seq = 41;
  f.frame = 40;
  f.t_mono_ns = 5;
  f.t_wall_ns = 6;
  f.source_t_mono_ns = 4;
  f.root_position = {0.0f, 0.0f, 0.79f};
  f.joint_positions = {0.1f, 1.2f, -0.3f};
  f.joint_velocities = {0.0f, -1.0f, 2.0f};
  f.residual = 0.004f;
  f.model_hash = "9f86d081884c7d65";
  return f;
}

NodeStatus SampleStatus() {
  NodeStatus s;
  s.node = "retarget";
  s.pid = 4242;
  s.state = NodeState::kDegraded;
  s.uptime_s = 12.5;
  s.seq = 12;
  s.t_wall_ns = 1;
  s.counters = {100, 99, 1, 2, {}};
  s.last_errors = {{"decode", "smpl_frame.pos: expected an array of 66 numbers"}};
  s.endpoint = "ipc:///tmp/kinema/retarget.pub";
  s.topics = {"robot/description", "robot/frame", "retarget/status"};
  return s;
}

SimReport SampleReport() {
  SimReport r;
  r.stream = "demo";
  r.seq = 2;
  r.t_wall_ns = 3;
  r.frames = 300;
  r.final = true;
  r.passed = false;
  r.metrics = {{"max_penetration_m", 0.012}, {"foot_slide_mps", 0.03}};
  r.checks = {{"penetration", false}, {"joint_limits", true}};
  return r;
}

TEST(MessagesTest, SmplFrameRoundTripsExactly) {
  const SmplFrame f = SampleFrame();
  const SmplFrame back = DecodeSmplFrame(Encode(f));
  EXPECT_EQ(back.stream, f.stream);
  EXPECT_EQ(back.seq, f.seq);
  EXPECT_EQ(back.frame, f.frame);
  EXPECT_EQ(back.segment, f.segment);
  EXPECT_EQ(back.t_mono_ns, f.t_mono_ns);
  EXPECT_EQ(back.t_wall_ns, f.t_wall_ns);
  EXPECT_EQ(back.fps, f.fps);
  EXPECT_EQ(back.root_translation, f.root_translation);
  EXPECT_EQ(back.root_orientation, f.root_orientation);
  EXPECT_EQ(back.local_rotations, f.local_rotations);
  EXPECT_EQ(back.joint_positions, f.joint_positions);
  EXPECT_EQ(back.end_of_stream, f.end_of_stream);
}

TEST(MessagesTest, FloatArraysAreFloat32OnTheWireEvenForIntegralValues) {
  const std::string bytes = Encode(SampleFrame());
  const msgpack::object_handle h = msgpack::unpack(bytes.data(), bytes.size());
  const auto map = h.get().as<std::map<std::string, msgpack::object>>();
  for (const char* key : {"root_pos", "root_rot", "rot", "pos"}) {
    for (uint32_t i = 0; i < map.at(key).via.array.size; ++i) {
      EXPECT_EQ(map.at(key).via.array.ptr[i].type, msgpack::type::FLOAT32)
          << key << "[" << i << "]";
    }
  }
  // 161 floats at 5 bytes each dominate the size; keys and scalars add about 130 bytes.
  EXPECT_LT(bytes.size(), 161u * 5u + 160u);
}

TEST(MessagesTest, MotionCommandAndReplyRoundTrip) {
  const MotionCommand c = SampleCommand();
  const MotionCommand back = DecodeMotionCommand(Encode(c));
  EXPECT_EQ(back.stream, c.stream);
  EXPECT_EQ(back.action, c.action);
  EXPECT_EQ(back.text, c.text);
  EXPECT_EQ(back.embedding, c.embedding);
  EXPECT_EQ(back.seed, c.seed);
  EXPECT_EQ(back.guidance_scale, c.guidance_scale);
  EXPECT_EQ(back.sampling_steps, c.sampling_steps);
  EXPECT_EQ(back.sampler, c.sampler);
  EXPECT_EQ(back.max_duration, c.max_duration);
  EXPECT_EQ(back.options_msgpack, c.options_msgpack);

  MotionCommand stop;
  stop.stream = "demo";
  stop.action = CommandAction::kStop;
  const MotionCommand stop_back = DecodeMotionCommand(Encode(stop));
  EXPECT_EQ(stop_back.action, CommandAction::kStop);
  EXPECT_FALSE(stop_back.embedding.has_value());
  EXPECT_FALSE(stop_back.seed.has_value());

  const CommandReply reply{false, "unknown stream \"x\"", "x", {}};
  const CommandReply reply_back = DecodeCommandReply(Encode(reply));
  EXPECT_EQ(reply_back.accepted, false);
  EXPECT_EQ(reply_back.reason, reply.reason);
  EXPECT_EQ(reply_back.stream, "x");
  EXPECT_TRUE(reply_back.unknown_words.empty());

  CommandReply words{true, "started", "x", {}};
  words.unknown_words = {"salsa", "dances"};
  EXPECT_EQ(DecodeCommandReply(Encode(words)).unknown_words, words.unknown_words);
  words.unknown_words.assign(kMaxUnknownWords + 1, "w");
  EXPECT_THROW(DecodeCommandReply(Encode(words)), DecodeError);
}

TEST(MessagesTest, RobotMessagesRoundTrip) {
  const RobotDescription d = SampleDescription();
  const RobotDescription d_back = DecodeRobotDescription(Encode(d));
  EXPECT_EQ(d_back.robot, d.robot);
  EXPECT_EQ(d_back.joint_names, d.joint_names);
  EXPECT_EQ(d_back.lower_limits, d.lower_limits);
  EXPECT_EQ(d_back.upper_limits, d.upper_limits);
  EXPECT_EQ(d_back.root_body, d.root_body);
  EXPECT_EQ(d_back.axes, "z_up");
  EXPECT_EQ(d_back.model_hash, d.model_hash);
  EXPECT_EQ(d_back.seq, d.seq);

  const RobotFrame f = SampleRobotFrame();
  const RobotFrame f_back = DecodeRobotFrame(Encode(f));
  EXPECT_EQ(f_back.source_seq, f.source_seq);
  EXPECT_EQ(f_back.source_t_mono_ns, f.source_t_mono_ns);
  EXPECT_EQ(f_back.root_position, f.root_position);
  EXPECT_EQ(f_back.joint_positions, f.joint_positions);
  EXPECT_EQ(f_back.joint_velocities, f.joint_velocities);
  EXPECT_EQ(f_back.residual, f.residual);
  EXPECT_EQ(f_back.model_hash, f.model_hash);
}

TEST(MessagesTest, StatusAndReportRoundTrip) {
  const NodeStatus s = SampleStatus();
  const NodeStatus s_back = DecodeNodeStatus(Encode(s));
  EXPECT_EQ(s_back.node, s.node);
  EXPECT_EQ(s_back.pid, s.pid);
  EXPECT_EQ(s_back.state, NodeState::kDegraded);
  EXPECT_EQ(s_back.uptime_s, s.uptime_s);
  EXPECT_EQ(s_back.counters.dropped, 1u);
  EXPECT_EQ(s_back.counters.decode_errors, 2u);
  EXPECT_EQ(s_back.last_errors, s.last_errors);
  EXPECT_EQ(s_back.topics, s.topics);
  EXPECT_TRUE(s_back.counters.extra.empty());
  NodeStatus with_extra = s;
  with_extra.counters.extra = {{"underruns", 3}, {"streams_active", 2}};
  const NodeStatus extra_back = DecodeNodeStatus(Encode(with_extra));
  EXPECT_EQ(extra_back.counters.extra, with_extra.counters.extra);
  EXPECT_EQ(extra_back.counters.received, 100u);

  const SimReport r = SampleReport();
  const SimReport r_back = DecodeSimReport(Encode(r));
  EXPECT_EQ(r_back.metrics, r.metrics);
  EXPECT_EQ(r_back.checks, r.checks);
  EXPECT_EQ(r_back.final, true);
  EXPECT_EQ(r_back.passed, false);
  EXPECT_TRUE(r_back.rules.empty());
}

// --- Bad input ---------------------------------------------------------------------------

// Rewrites one key of an encoded message (nullopt value: removes the key).
using ValueWriter = std::function<void(msgpack::packer<msgpack::sbuffer>&)>;
std::string WithKey(const std::string& bytes, const std::string& key,
                    const std::optional<ValueWriter>& value) {
  const msgpack::object_handle h = msgpack::unpack(bytes.data(), bytes.size());
  const msgpack::object_map& map = h.get().via.map;
  msgpack::sbuffer out;
  msgpack::packer<msgpack::sbuffer> p(out);
  bool present = false;
  for (uint32_t i = 0; i < map.size; ++i) present |= map.ptr[i].key.as<std::string>() == key;
  p.pack_map(map.size + (present ? 0 : 1) - (present && !value ? 1 : 0));
  for (uint32_t i = 0; i < map.size; ++i) {
    const std::string k = map.ptr[i].key.as<std::string>();
    if (k == key) {
      if (!value) continue;
      p.pack(k);
      (*value)(p);
    } else {
      p.pack(map.ptr[i].key);
      p.pack(map.ptr[i].val);
    }
  }
  if (!present && value) {
    p.pack(key);
    (*value)(p);
  }
  return std::string(out.data(), out.size());
}

void ExpectDecodeError(const std::function<void()>& decode, const std::string& field,
                       const std::string& needle) {
  try {
    decode();
    ADD_FAILURE() << "decoded; expected an error on " << field;
  } catch (const DecodeError& e) {
    EXPECT_EQ(e.field(), field) << e.what();
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(MessagesTest, SimReportRulesRoundTripAndMustBeConsistent) {
  SimReport r = SampleReport();
  r.rules["penetration"] = CheckRule{"max_penetration_m", 0.01, true, false};
  r.rules["joint_limits"] = CheckRule{"min_limit_margin_rad", -0.02, false, false};
  r.rules["no_fall"] = CheckRule{"physics_falls", 0.0, true, true};
  const SimReport back = DecodeSimReport(Encode(r));
  ASSERT_EQ(back.rules.size(), 3u);
  EXPECT_EQ(back.rules.at("joint_limits").metric, "min_limit_margin_rad");
  EXPECT_EQ(back.rules.at("joint_limits").threshold, -0.02);
  EXPECT_FALSE(back.rules.at("joint_limits").at_most);
  EXPECT_TRUE(back.rules.at("penetration").at_most);
  EXPECT_FALSE(back.rules.at("penetration").advisory);
  EXPECT_TRUE(back.rules.at("no_fall").advisory);

  // A threshold without its metric, or a flag naming a check without a rule, is refused.
  const std::string bytes = Encode(r);
  const auto one_metric = [](msgpack::packer<msgpack::sbuffer>& p) {
    p.pack_map(1);
    p.pack(std::string("penetration"));
    p.pack(std::string("max_penetration_m"));
  };
  ExpectDecodeError([&] { DecodeSimReport(WithKey(bytes, "threshold_metrics", one_metric)); },
                    "sim_report.threshold_metrics", "no metric for the check \"joint_limits\"");
  const auto unknown_check = [](msgpack::packer<msgpack::sbuffer>& p) {
    p.pack_array(1);
    p.pack(std::string("zmp"));
  };
  ExpectDecodeError([&] { DecodeSimReport(WithKey(bytes, "at_least", unknown_check)); },
                    "sim_report.at_least", "names \"zmp\", a check without a threshold");
}

TEST(MessagesTest, SmplFrameRejectsEachKindOfBadField) {
  const std::string good = Encode(SampleFrame());
  auto decode = [](const std::string& b) { return [b] { DecodeSmplFrame(b); }; };
  ExpectDecodeError(decode(WithKey(good, "pos", std::nullopt)), "smpl_frame.pos",
                    "missing required key");
  ExpectDecodeError(decode(WithKey(good, "seq", [](auto& p) { p.pack("forty-one"); })),
                    "smpl_frame.seq", "expected a non-negative integer, found a string");
  ExpectDecodeError(
      decode(WithKey(good, "pos", [](auto& p) { p.pack(std::vector<float>(65, 0.0f)); })),
      "smpl_frame.pos", "expected an array of 66 numbers, found an array of 65");
  ExpectDecodeError(
      decode(
          WithKey(good, "root_pos",
                  [](auto& p) {
                    p.pack(std::vector<float>{0.0f, std::numeric_limits<float>::quiet_NaN(), 0.0f});
                  })),
      "smpl_frame.root_pos", "element 1: expected a finite number");
  ExpectDecodeError(
      decode(WithKey(good, "rot", [](auto& p) { p.pack(std::vector<float>(88, 0.0f)); })),
      "smpl_frame.rot", "quaternion 0 has norm 0");
  ExpectDecodeError(decode(WithKey(good, "fps", [](auto& p) { p.pack(-30.0f); })), "smpl_frame.fps",
                    "positive frame rate");
  ExpectDecodeError(decode(WithKey(good, "v", [](auto& p) { p.pack(2); })), "smpl_frame.v",
                    "message is version 2 but this software only supports versions 1 to 1");
  ExpectDecodeError(decode(WithKey(good, "type", [](auto& p) { p.pack("robot_frame"); })),
                    "smpl_frame.type", "expected \"smpl_frame\", found \"robot_frame\"");
  ExpectDecodeError(decode(WithKey(good, "stream", [](auto& p) { p.pack(std::string(300, 's')); })),
                    "smpl_frame.stream", "expected at most 64 bytes, found 300");
}

TEST(MessagesTest, ValidQuaternionsOfAnyDirectionAreAccepted) {
  // (0.5, 0.5, 0.5, 0.5) for every joint: unit quaternions, though not the identity.
  const std::string bytes =
      WithKey(Encode(SampleFrame()), "rot", [](auto& p) { p.pack(std::vector<float>(88, 0.5f)); });
  EXPECT_NO_THROW(DecodeSmplFrame(bytes));
}

TEST(MessagesTest, UnknownKeysAreIgnored) {
  const std::string bytes =
      WithKey(Encode(SampleFrame()), "future_field", [](auto& p) { p.pack("anything"); });
  EXPECT_EQ(DecodeSmplFrame(bytes).seq, 41u);
}

TEST(MessagesTest, OtherDecodersRejectInconsistentFields) {
  const std::string d = Encode(SampleDescription());
  ExpectDecodeError(
      [&] {
        DecodeRobotDescription(WithKey(d, "lower", [](auto& p) {
          p.pack(std::vector<float>{0, 0});
        }));
      },
      "robot_description.lower", "expected an array of 3 numbers");
  ExpectDecodeError(
      [&] {
        DecodeRobotDescription(WithKey(d, "lower", [](auto& p) {
          p.pack(std::vector<float>{3, 0, 0});
        }));
      },
      "robot_description.lower", "exceeds upper limit");
  const std::string f = Encode(SampleRobotFrame());
  ExpectDecodeError(
      [&] {
        DecodeRobotFrame(WithKey(f, "qd", [](auto& p) { p.pack(std::vector<float>{0, 0}); }));
      },
      "robot_frame.qd", "expected 3 velocities");
  const std::string c = Encode(SampleCommand());
  ExpectDecodeError(
      [&] { DecodeMotionCommand(WithKey(c, "action", [](auto& p) { p.pack("jump"); })); },
      "motion_command.action", "found \"jump\"");
  ExpectDecodeError([&] { DecodeMotionCommand(WithKey(c, "steps", [](auto& p) { p.pack(0); })); },
                    "motion_command.steps", "expected 1 to 1000, found 0");
  ExpectDecodeError(
      [&] { DecodeMotionCommand(WithKey(c, "sampler", [](auto& p) { p.pack(""); })); },
      "motion_command.sampler", "expected a sampler name");
  ExpectDecodeError(
      [&] {
        DecodeMotionCommand(WithKey(c, "embedding", [](auto& p) {
          p.pack(std::vector<double>{1.0, std::numeric_limits<double>::infinity()});
        }));
      },
      "motion_command.embedding", "element 1: expected a finite number");
  const std::string s = Encode(SampleStatus());
  ExpectDecodeError([&] { DecodeNodeStatus(WithKey(s, "state", [](auto& p) { p.pack("dead"); })); },
                    "node_status.state", "found \"dead\"");
  ExpectDecodeError(
      [&] {
        DecodeNodeStatus(WithKey(s, "counters", [](auto& p) {
          p.pack(std::map<std::string, int>{{"received", 1}});
        }));
      },
      "node_status.counters.published", "missing required key");
}

// Found by the fuzzers (round-trip oracle): a finite float64 beyond the float32 range passed the
// finite check and was narrowed to ±Inf, so a decoded frame held an infinity its own decoder
// rejects once re-encoded. The crash inputs had root_pos[0] = -7.3e47 (smpl_frame_fuzz) and
// embedding[2] = -3.0e48 (motion_command_fuzz), both as float64; rebuilt here by hand, with the
// other float32 fields that shared the bug.
TEST(MessagesTest, Float64BeyondTheFloat32RangeIsNotFinite) {
  const auto pack = [](double x) { return [x](auto& p) { p.pack_double(x); }; };
  const std::string frame = Encode(SampleFrame());
  ExpectDecodeError(
      [&] {
        DecodeSmplFrame(WithKey(frame, "root_pos", [](auto& p) {
          p.pack(std::vector<double>{-7.307508186654515e47, 1.0, -2.0});
        }));
      },
      "smpl_frame.root_pos", "element 0: expected a finite number, found number -7307");
  ExpectDecodeError([&] { DecodeSmplFrame(WithKey(frame, "fps", pack(1e300))); }, "smpl_frame.fps",
                    "beyond the float32 range");
  const std::string command = Encode(SampleCommand());
  ExpectDecodeError(
      [&] {
        DecodeMotionCommand(WithKey(command, "embedding", [](auto& p) {
          p.pack(std::vector<double>{0.5, -0.25, -2.9672479531356906e48});
        }));
      },
      "motion_command.embedding", "element 2: expected a finite number");
  ExpectDecodeError([&] { DecodeMotionCommand(WithKey(command, "guidance", pack(4e38))); },
                    "motion_command.guidance", "beyond the float32 range");
  // Positive as float64 but 0 as float32: the duration check applies to the float32 value.
  ExpectDecodeError([&] { DecodeMotionCommand(WithKey(command, "max_duration", pack(1e-50))); },
                    "motion_command.max_duration", "expected seconds > 0");
  const std::string robot = Encode(SampleRobotFrame());
  ExpectDecodeError([&] { DecodeRobotFrame(WithKey(robot, "residual", pack(-1e39))); },
                    "robot_frame.residual", "beyond the float32 range");
  ExpectDecodeError(
      [&] {
        DecodeRobotDescription(WithKey(Encode(SampleDescription()), "upper", [](auto& p) {
          p.pack(std::vector<double>{1.0, 1e39, 1.0});
        }));
      },
      "robot_description.upper", "element 1: expected a finite number");
  // The float32 range itself is accepted: FLT_MAX as a float64 decodes to FLT_MAX.
  const float max = std::numeric_limits<float>::max();
  EXPECT_EQ(DecodeRobotFrame(WithKey(robot, "residual", pack(max))).residual, max);
}

// Found by sim_report_fuzz (round trip under UBSan): a metric sent as the integer 2^64-1 decodes
// to the double 2^64, and re-encoding it with msgpack-cxx's pack_double cast 2^64 to uint64_t
// (undefined behaviour) while testing whether to write it as an integer. Doubles are now always
// float64 on the wire, integral or not.
TEST(MessagesTest, DoublesAreFloat64OnTheWireEvenWhenIntegral) {
  const std::string sent = WithKey(Encode(SampleReport()), "metrics", [](auto& p) {
    p.pack_map(1);
    p.pack("max_torque_nm");
    p.pack_uint64(UINT64_MAX);
  });
  const SimReport report = DecodeSimReport(sent);
  EXPECT_EQ(report.metrics.at("max_torque_nm"), 18446744073709551616.0);
  const std::string bytes = Encode(report);
  EXPECT_EQ(DecodeSimReport(bytes).metrics, report.metrics);

  // The wire type of top-level `key`, or of the first value when it is a map.
  const auto wire_type = [](const std::string& b, const std::string& key) {
    const msgpack::object_handle h = msgpack::unpack(b.data(), b.size());
    const msgpack::object value = h.get().as<std::map<std::string, msgpack::object>>().at(key);
    return value.type == msgpack::type::MAP ? value.via.map.ptr[0].val.type : value.type;
  };
  EXPECT_EQ(wire_type(bytes, "metrics"), msgpack::type::FLOAT64);
  NodeStatus status = SampleStatus();
  status.uptime_s = 12.0;
  EXPECT_EQ(wire_type(Encode(status), "uptime"), msgpack::type::FLOAT64);
}

TEST(MessagesTest, UntrustedTextInErrorsIsEscapedAndBounded) {
  const std::string s = Encode(SampleStatus());
  ExpectDecodeError(
      [&] {
        DecodeNodeStatus(WithKey(s, "counters", [](auto& p) {
          p.pack(std::map<std::string, std::string>{{"bad\nkey\\", "x"}});
        }));
      },
      "node_status.counters.bad\\x0akey\\x5c", "expected a non-negative integer");
  const std::string tag(std::string("evil\0\x1b[2J", 9) + std::string(100, 'A'));
  try {
    DecodeSmplFrame(WithKey(Encode(SampleFrame()), "type", [&](auto& p) { p.pack(tag); }));
    ADD_FAILURE();
  } catch (const DecodeError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("found \"evil\\x00\\x1b[2JAAAA"), std::string::npos) << what;
    EXPECT_NE(what.find("...\""), std::string::npos) << what;
    EXPECT_EQ(what.find('\x1b'), std::string::npos);
    EXPECT_LT(what.size(), 160u);
  }
}

// ---- Text rules: stream ids, prompts, UTF-8 everywhere ------------------------------------

// `bytes` (a message map) with one more entry, written as is: a key may repeat or not be a
// string.
std::string WithExtraEntry(const std::string& bytes, const ValueWriter& key,
                           const ValueWriter& value) {
  const msgpack::object_handle h = msgpack::unpack(bytes.data(), bytes.size());
  const msgpack::object_map& map = h.get().via.map;
  msgpack::sbuffer out;
  msgpack::packer<msgpack::sbuffer> p(out);
  p.pack_map(map.size + 1);
  for (uint32_t i = 0; i < map.size; ++i) {
    p.pack(map.ptr[i].key);
    p.pack(map.ptr[i].val);
  }
  key(p);
  value(p);
  return std::string(out.data(), out.size());
}

ValueWriter Str(const std::string& text) {
  return [text](auto& p) {
    p.pack_str(static_cast<uint32_t>(text.size()));
    p.pack_str_body(text.data(), static_cast<uint32_t>(text.size()));
  };
}

// The messages with a stream id: type, an encoding and its decoder.
struct StreamMessage {
  std::string type;
  std::string bytes;
  std::function<void(std::string_view)> decode;
};

std::vector<StreamMessage> StreamMessages() {
  MotionCommand stop;
  stop.stream = "demo";
  stop.action = CommandAction::kStop;
  return {
      {SmplFrame::kType, Encode(SampleFrame()), [](std::string_view b) { DecodeSmplFrame(b); }},
      {MotionCommand::kType, Encode(SampleCommand()),
       [](std::string_view b) { DecodeMotionCommand(b); }},
      {MotionCommand::kType, Encode(stop), [](std::string_view b) { DecodeMotionCommand(b); }},
      {RobotFrame::kType, Encode(SampleRobotFrame()),
       [](std::string_view b) { DecodeRobotFrame(b); }},
      {SimReport::kType, Encode(SampleReport()), [](std::string_view b) { DecodeSimReport(b); }},
  };
}

TEST(MessagesTest, StreamIdsAreFileNamesOfAtMost64Bytes) {
  const std::vector<std::string> good = {
      "demo", std::string(kMaxStreamIdBytes, 'x'), "a", "_x", "Walk-1.take_2", "0"};
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"", "expected a stream id, found an empty string"},
      {std::string(kMaxStreamIdBytes + 1, 'x'), "expected at most 64 bytes, found 65"},
      {"a b", "byte 1 ( ) is not allowed in a stream id"},
      {std::string("a\0b", 3), "byte 1 (\\x00) is not allowed in a stream id"},
      {"a/b", "byte 1 (/) is not allowed"},
      {"..", "byte 0 (.): a stream id may not start with '.' or '-'"},
      {".hidden", "may not start with '.' or '-'"},
      {"-rf", "may not start with '.' or '-'"},
      {"caf\xc3\xa9", "byte 3 (\\xc3) is not allowed in a stream id"},
      {"x\xff", "invalid UTF-8 at byte 1 (\\xff)"},
  };
  for (const StreamMessage& m : StreamMessages()) {
    for (const std::string& id : good) {
      EXPECT_NO_THROW(m.decode(WithKey(m.bytes, "stream", Str(id)))) << m.type << " " << id;
    }
    for (const auto& [id, needle] : bad) {
      const std::string bytes = WithKey(m.bytes, "stream", Str(id));
      ExpectDecodeError([&] { m.decode(bytes); }, m.type + ".stream", needle);
    }
  }
  // A command_reply names the command's stream, or none when the command did not decode.
  EXPECT_NO_THROW(DecodeCommandReply(Encode(CommandReply{false, "malformed", "", {}})));
  ExpectDecodeError(
      [] {
        DecodeCommandReply(Encode(CommandReply{false, "no", "a b", {}}));
      },
      "command_reply.stream", "not allowed in a stream id");
  EXPECT_EQ(StreamIdProblem(std::string(kMaxStreamIdBytes, 'a')), "");
}

TEST(MessagesTest, PromptsAreUtf8WithoutControlsAndNotBlank) {
  MotionCommand start;
  start.stream = "demo";
  start.action = CommandAction::kStart;
  const std::string good = Encode(start);  // no text yet: rejected, tested below
  const auto decode = [](const std::string& b) { return [b] { DecodeMotionCommand(b); }; };
  // Other scripts, and exactly the limit in multi-byte characters (3 bytes each).
  const std::string kana = "\xe6\xad\xa9\xe3\x81\x8f";  // "歩く"
  std::string at_limit;
  while (at_limit.size() + 3 <= kMaxPromptBytes) at_limit += "\xe6\xad\xa9";
  at_limit += std::string(kMaxPromptBytes - at_limit.size(), 'a');
  for (const std::string& text :
       {std::string("a person walks"), kana, std::string("\xd0\xb8\xd0\xb4\xd1\x82\xd0\xb8"),
        std::string("walks \xf0\x9f\x9a\xb6"), std::string("  a person waves  "), at_limit}) {
    EXPECT_EQ(DecodeMotionCommand(WithKey(good, "text", Str(text))).text, text);
  }
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"", "expected a prompt for \"start\", found none"},
      {std::string(kMaxPromptBytes + 1, 'a'), "expected at most 1024 bytes, found 1025"},
      {"   ", "found only white space"},
      {"\xc2\xa0\xe3\x80\x80 ", "found only white space"},  // no-break and ideographic spaces
      {"a\tb", "byte 1 (\\x09) is a control character"},
      {"walk\n", "byte 4 (\\x0a) is a control character"},
      {std::string("a\0", 2), "byte 1 (\\x00) is a control character"},
      {"a\x7f", "byte 1 (\\x7f) is a control character"},
      {"a\xc2\x85", "byte 1 (\\xc2\\x85) is a control character"},  // C1: NEL
      {"a\xc0\xaf", "invalid UTF-8 at byte 1 (\\xc0): an overlong encoding"},
      {"\xe0\x80\xaf", "an overlong encoding"},
      {"\xf0\x80\x80\xaf", "an overlong encoding"},
      {"\xed\xa0\x80", "a UTF-16 surrogate"},
      {"\xf4\x90\x80\x80", "a code point beyond U+10FFFF"},
      {"\xf5\x80\x80\x80", "a code point beyond U+10FFFF"},
      {"ab\xe3\x81", "invalid UTF-8 at byte 2 (\\xe3): a truncated sequence"},
      {"\x80", "a continuation byte without a lead byte"},
      {"\xff", "a byte that UTF-8 never uses"},
  };
  for (const auto& [text, needle] : bad) {
    ExpectDecodeError(decode(WithKey(good, "text", Str(text))), "motion_command.text", needle);
  }
  // The same rules for a command built in code.
  MotionCommand blank = start;
  blank.text = " ";
  ExpectDecodeError([&] { CheckMotionCommand(blank); }, "motion_command.text", "white space");
  blank.text = "a person walks";
  EXPECT_NO_THROW(CheckMotionCommand(blank));
}

TEST(MessagesTest, EveryStringOfEveryMessageIsUtf8) {
  const std::string invalid = "ab\xc3";
  const std::string s = Encode(SampleStatus());
  ExpectDecodeError([&] { DecodeNodeStatus(WithKey(s, "node", Str(invalid))); }, "node_status.node",
                    "invalid UTF-8 at byte 2 (\\xc3): a truncated sequence");
  ExpectDecodeError(
      [&] {
        DecodeNodeStatus(WithKey(s, "errors", [&](auto& p) {
          p.pack_map(1);
          p.pack("decode");
          Str(invalid)(p);
        }));
      },
      "node_status.errors.decode", "invalid UTF-8");
  ExpectDecodeError(
      [&] {
        DecodeNodeStatus(WithKey(s, "topics", [&](auto& p) {
          p.pack_array(2);
          p.pack("robot/frame");
          Str(invalid)(p);
        }));
      },
      "node_status.topics[1]", "invalid UTF-8");
  const std::string d = Encode(SampleDescription());
  ExpectDecodeError(
      [&] {
        DecodeRobotDescription(WithKey(d, "joints", [&](auto& p) {
          p.pack_array(3);
          p.pack("a");
          Str("\xed\xbf\xbf")(p);
          p.pack("c");
        }));
      },
      "robot_description.joints[1]", "a UTF-16 surrogate");
  ExpectDecodeError(
      [&] {
        DecodeCommandReply(Encode(CommandReply{false, "\xc0\x80", "x", {}}));
      },
      "command_reply.reason", "overlong");
  ExpectDecodeError(
      [&] {
        DecodeSimReport(WithKey(Encode(SampleReport()), "metrics", [&](auto& p) {
          p.pack_map(1);
          Str("bad\xff")(p);
          p.pack(1.0);
        }));
      },
      "sim_report.metrics", "the key \"bad\\xff\": invalid UTF-8 at byte 3");
  // Inside `options`, at any depth, and in a key the decoder does not know.
  ExpectDecodeError(
      [&] {
        DecodeMotionCommand(WithKey(Encode(SampleCommand()), "options", [&](auto& p) {
          p.pack_map(1);
          p.pack("nested");
          p.pack_array(1);
          Str(invalid)(p);
        }));
      },
      "motion_command.options.nested[0]", "invalid UTF-8");
  ExpectDecodeError(
      [&] { DecodeSmplFrame(WithKey(Encode(SampleFrame()), "future", Str(invalid))); },
      "smpl_frame.future", "invalid UTF-8");
  EXPECT_EQ(Utf8Problem("\xf4\x8f\xbf\xbf"), "");  // U+10FFFF itself
  EXPECT_EQ(Utf8Problem("\xef\xbf\xbf"), "");      // U+FFFF
}

TEST(MessagesTest, DuplicateAndNonStringKeysAreRejectedAnywhere) {
  const std::string c = Encode(SampleCommand());
  ExpectDecodeError([&] { DecodeMotionCommand(WithExtraEntry(c, Str("stream"), Str("other"))); },
                    "motion_command", "duplicate key \"stream\"");
  ExpectDecodeError(
      [&] { DecodeSmplFrame(WithExtraEntry(Encode(SampleFrame()), Str("seq"), Str("x"))); },
      "smpl_frame", "duplicate key \"seq\"");
  ExpectDecodeError(
      [&] {
        DecodeMotionCommand(WithExtraEntry(
            c, [](auto& p) { p.pack(7); }, Str("x")));
      },
      "motion_command", "expected string keys, found the key integer 7");
  ExpectDecodeError(
      [&] {
        DecodeMotionCommand(WithKey(c, "options", [](auto& p) {
          p.pack_map(2);
          p.pack("idle_prompt");
          p.pack("a");
          p.pack("idle_prompt");
          p.pack("b");
        }));
      },
      "motion_command.options", "duplicate key \"idle_prompt\"");
  ExpectDecodeError(
      [&] {
        DecodeMotionCommand(WithKey(c, "options", [](auto& p) {
          p.pack_map(1);
          p.pack(1);
          p.pack("a");
        }));
      },
      "motion_command.options", "expected string keys, found the key integer 1");
  ExpectDecodeError(
      [&] {
        DecodeMotionCommand(WithKey(c, "options", [](auto& p) {
          p.pack_map(1);
          p.pack("inner");
          p.pack_map(2);
          p.pack("k");
          p.pack(1);
          p.pack("k");
          p.pack(2);
        }));
      },
      "motion_command.options.inner", "duplicate key \"k\"");
  ExpectDecodeError(
      [&] {
        DecodeNodeStatus(WithKey(Encode(SampleStatus()), "counters", [](auto& p) {
          p.pack_map(5);
          for (const char* k : {"received", "published", "dropped", "decode_errors", "dropped"}) {
            p.pack(k);
            p.pack(1);
          }
        }));
      },
      "node_status.counters", "duplicate key \"dropped\"");
  ExpectDecodeError(
      [&] {
        DecodeSimReport(WithKey(Encode(SampleReport()), "checks", [](auto& p) {
          p.pack_map(1);
          p.pack(true);
          p.pack(true);
        }));
      },
      "sim_report.checks", "expected string keys, found the key true");
}

TEST(MessagesTest, CommandNumbersStayWithinTheWireLimits) {
  const std::string c = Encode(SampleCommand());
  const auto command = [&](const std::string& key, double value) {
    return WithKey(c, key, [value](auto& p) { p.pack(value); });
  };
  EXPECT_FLOAT_EQ(*DecodeMotionCommand(command("guidance", kMaxGuidanceScale)).guidance_scale,
                  static_cast<float>(kMaxGuidanceScale));
  EXPECT_FLOAT_EQ(*DecodeMotionCommand(command("guidance", 0)).guidance_scale, 0.0f);
  ExpectDecodeError([&] { DecodeMotionCommand(command("guidance", 20.5)); },
                    "motion_command.guidance",
                    "expected a guidance scale from 0 to 20, found 20.5");
  ExpectDecodeError([&] { DecodeMotionCommand(command("guidance", -1)); },
                    "motion_command.guidance", "found -1");
  EXPECT_FLOAT_EQ(*DecodeMotionCommand(command("max_duration", kMaxDurationSeconds)).max_duration,
                  static_cast<float>(kMaxDurationSeconds));
  ExpectDecodeError([&] { DecodeMotionCommand(command("max_duration", 601)); },
                    "motion_command.max_duration", "at most 600, found 601");
  ExpectDecodeError([&] { DecodeMotionCommand(command("max_duration", 0)); },
                    "motion_command.max_duration", "expected seconds > 0");
  ExpectDecodeError(
      [&] { DecodeMotionCommand(WithKey(c, "steps", [](auto& p) { p.pack(uint64_t{1} << 32); })); },
      "motion_command.steps", "expected 1 to 1000, found 4294967296");
  EXPECT_EQ(*DecodeMotionCommand(WithKey(c, "steps", [](auto& p) { p.pack(1000); })).sampling_steps,
            1000u);
  ExpectDecodeError(
      [&] {
        DecodeMotionCommand(WithKey(
            c, "sampler", [](auto& p) { p.pack(std::string(kMaxSamplerNameBytes + 1, 's')); }));
      },
      "motion_command.sampler", "expected at most 32 bytes, found 33");
  ExpectDecodeError(
      [&] {
        DecodeMotionCommand(WithKey(c, "embedding", [](auto& p) {
          p.pack(std::vector<float>(kMaxEmbeddingValues + 1, 0.0f));
        }));
      },
      "motion_command.embedding", "at most 16384 numbers");
  // The same limits for a command built in code.
  MotionCommand built = SampleCommand();
  built.guidance_scale = 21.0f;
  ExpectDecodeError([&] { CheckMotionCommand(built); }, "motion_command.guidance", "found 21");
  built = SampleCommand();
  built.sampling_steps = 0;
  ExpectDecodeError([&] { CheckMotionCommand(built); }, "motion_command.steps", "found 0");
  built = SampleCommand();
  built.embedding = std::vector<float>{std::numeric_limits<float>::quiet_NaN()};
  ExpectDecodeError([&] { CheckMotionCommand(built); }, "motion_command.embedding",
                    "element 0: expected a finite number");
}

// ---- The documented limits are the code's ------------------------------------------------

std::string ReadSource(const std::string& path) {
  std::ifstream in(std::string(KINEMA_SOURCE_DIR) + "/" + path);
  EXPECT_TRUE(in.good()) << path;
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// The value of each constant of msgs/limits.h.
const std::map<std::string, double>& LimitConstants() {
  static const auto* constants = new std::map<std::string, double>{
      {"kMaxStreamIdBytes", kMaxStreamIdBytes},
      {"kMaxPromptBytes", kMaxPromptBytes},
      {"kMaxEmbeddingValues", kMaxEmbeddingValues},
      {"kMaxSamplingSteps", static_cast<double>(kMaxSamplingSteps)},
      {"kMaxSamplerNameBytes", kMaxSamplerNameBytes},
      {"kMaxGuidanceScale", kMaxGuidanceScale},
      {"kMaxDurationSeconds", kMaxDurationSeconds},
      {"kMaxReasonBytes", kMaxReasonBytes},
      {"kMaxUnknownWords", kMaxUnknownWords},
      {"kMaxRequestBytes", kMaxRequestBytes},
      {"kMaxRequestFrameBytes", kMaxRequestFrameBytes},
      {"kMaxNameBytes", kMaxNameBytes},
      {"kMaxRobotJoints", kMaxRobotJoints},
      {"kMaxErrorTextBytes", kMaxErrorTextBytes},
      {"kMaxEndReasonBytes", kMaxEndReasonBytes},
      {"kMaxMapEntries", kMaxMapEntries},
      {"kMaxKeyBytes", kMaxKeyBytes},
      {"kMaxNestingDepth", kMaxNestingDepth},
      {"kMaxPublishedMessageBytes", kMaxPublishedMessageBytes},
  };
  return *constants;
}

TEST(MessagesTest, TheReadmeLimitsTableIsLimitsH) {
  // Every constant declared in msgs/limits.h is in LimitConstants() (so in the check below).
  const std::string header = ReadSource("msgs/limits.h");
  const std::regex declaration(R"(inline constexpr \w+ (k\w+) = )");
  std::set<std::string> declared;
  for (auto it = std::sregex_iterator(header.begin(), header.end(), declaration);
       it != std::sregex_iterator(); ++it) {
    declared.insert((*it)[1]);
  }
  std::set<std::string> known;
  for (const auto& [name, value] : LimitConstants()) known.insert(name);
  EXPECT_EQ(declared, known);

  // The README's table: "| what | limit | `kName` |", one row per constant, values equal.
  const std::string readme = ReadSource("msgs/README.md");
  const size_t section = readme.find("\n### Limits\n");
  ASSERT_NE(section, std::string::npos) << "msgs/README.md has no \"### Limits\" section";
  std::istringstream lines(readme.substr(section));
  std::string line;
  bool in_table = false;
  std::map<std::string, double> documented;
  const std::regex row(R"(^\| [^|]+ \| ([0-9.]+) \| `(k\w+)` \|$)");
  while (std::getline(lines, line)) {
    if (line.rfind("|", 0) != 0) {
      if (in_table) break;  // the end of the table
      continue;
    }
    in_table = true;
    if (line.rfind("| what", 0) == 0 || line.rfind("| ---", 0) == 0) continue;
    std::smatch m;
    ASSERT_TRUE(std::regex_match(line, m, row)) << "not a limit row: " << line;
    EXPECT_EQ(documented.count(m[2]), 0u) << m[2] << " is documented twice";
    documented[m[2]] = std::stod(m[1]);
  }
  EXPECT_EQ(documented, LimitConstants());

  // The Python client's copies.
  const std::string client = ReadSource("examples/python/kinema_client.py");
  const std::map<std::string, std::string> python = {
      {"MAX_STREAM_ID_BYTES", "kMaxStreamIdBytes"},
      {"MAX_PROMPT_BYTES", "kMaxPromptBytes"},
      {"MAX_REQUEST_FRAME_BYTES", "kMaxRequestFrameBytes"},
      {"MAX_MESSAGE_BYTES", "kMaxPublishedMessageBytes"}};
  for (const auto& [name, constant] : python) {
    std::smatch m;
    ASSERT_TRUE(std::regex_search(client, m, std::regex("\n" + name + R"( = (\d+)(?: << (\d+))?)")))
        << name;
    const double value = std::stod(m[1]) * (m[2].matched ? std::pow(2.0, std::stod(m[2])) : 1.0);
    EXPECT_EQ(value, LimitConstants().at(constant)) << name;
  }
}

// Each decoder, run over inputs that are not valid messages, only ever throws DecodeError.
const std::vector<std::pair<std::string, std::function<void(std::string_view)>>>& Decoders() {
  static const auto* decoders =
      new std::vector<std::pair<std::string, std::function<void(std::string_view)>>>{
          {Encode(SampleFrame()), [](std::string_view b) { DecodeSmplFrame(b); }},
          {Encode(SampleCommand()), [](std::string_view b) { DecodeMotionCommand(b); }},
          {Encode(CommandReply{true, "ok", "demo", {}}),
           [](std::string_view b) { DecodeCommandReply(b); }},
          {Encode(SampleDescription()), [](std::string_view b) { DecodeRobotDescription(b); }},
          {Encode(SampleRobotFrame()), [](std::string_view b) { DecodeRobotFrame(b); }},
          {Encode(SampleStatus()), [](std::string_view b) { DecodeNodeStatus(b); }},
          {Encode(SampleReport()), [](std::string_view b) { DecodeSimReport(b); }},
      };
  return *decoders;
}

TEST(MessagesTest, EveryTruncationIsADecodeError) {
  for (const auto& [bytes, decode] : Decoders()) {
    EXPECT_NO_THROW(decode(bytes));
    for (size_t n = 0; n < bytes.size(); ++n) {
      EXPECT_THROW(decode(std::string_view(bytes).substr(0, n)), DecodeError) << "length " << n;
    }
    EXPECT_THROW(decode(bytes + '\0'), DecodeError);  // trailing bytes
  }
}

TEST(MessagesTest, RandomBytesAndBitFlipsNeverEscapeAsAnythingElse) {
  std::mt19937 rng(1234);
  for (const auto& [bytes, decode] : Decoders()) {
    for (int trial = 0; trial < 2000; ++trial) {
      std::string mutated = bytes;
      if (trial % 2 == 0) {
        for (char& c : mutated) c = static_cast<char>(rng());
      } else {
        for (int flips = 0; flips < 3; ++flips) {
          mutated[rng() % mutated.size()] ^= static_cast<char>(1 << (rng() % 8));
        }
      }
      try {
        decode(mutated);
      } catch (const DecodeError&) {
      }  // any other exception fails the test by escaping
    }
  }
}

TEST(MessagesTest, HugeDeclaredLengthsAreRejectedWithoutAllocating) {
  // A map with one key whose value claims 2^32-1 array elements (5 bytes of header), and nested
  // arrays each claiming 65535 elements: both must fail fast on the size budget.
  std::string huge = "\x81\xa3pos\xdd\xff\xff\xff\xff";
  std::string nested = "\xdc\xff\xff";
  for (int i = 0; i < 300; ++i) nested += "\xdc\xff\xff";
  for (const std::string& bytes : {huge, nested}) {
    for (const auto& [good, decode] : Decoders()) {
      try {
        decode(bytes);
        ADD_FAILURE();
      } catch (const DecodeError& e) {
        EXPECT_NE(std::string(e.what()).find("exceeds the message size"), std::string::npos)
            << e.what();
      }
    }
  }
}

}  // namespace
}  // namespace kinema::msgs
