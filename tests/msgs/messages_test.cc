// Every message type round-trips, and every decoder rejects hand-built bad inputs with a
// DecodeError that names the field: wrong types, wrong lengths, NaN, missing keys, unknown
// type, future version, truncation, random bytes, huge declared lengths.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <msgpack.hpp>
#include <random>
#include <string>

#include "msgs/decode_error.h"
#include "msgs/motion_command.h"
#include "msgs/node_status.h"
#include "msgs/robot_description.h"
#include "msgs/smpl_frame.h"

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

  const CommandReply reply{false, "unknown stream \"x\"", "x"};
  const CommandReply reply_back = DecodeCommandReply(Encode(reply));
  EXPECT_EQ(reply_back.accepted, false);
  EXPECT_EQ(reply_back.reason, reply.reason);
  EXPECT_EQ(reply_back.stream, "x");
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
                    "smpl_frame.stream", "expected at most 256 bytes, found 300");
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

// Each decoder, run over inputs that are not valid messages, only ever throws DecodeError.
const std::vector<std::pair<std::string, std::function<void(std::string_view)>>>& Decoders() {
  static const auto* decoders =
      new std::vector<std::pair<std::string, std::function<void(std::string_view)>>>{
          {Encode(SampleFrame()), [](std::string_view b) { DecodeSmplFrame(b); }},
          {Encode(SampleCommand()), [](std::string_view b) { DecodeMotionCommand(b); }},
          {Encode(CommandReply{true, "ok", "demo"}),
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
