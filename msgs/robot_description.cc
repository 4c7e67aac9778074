#include "msgs/robot_description.h"

#include <cmath>

#include "msgs/limits.h"
#include "msgs/wire/reader.h"
#include "msgs/wire/writer.h"

namespace kinema::msgs {

std::string Encode(const RobotDescription& d) {
  wire::Writer w(RobotDescription::kType, RobotDescription::kVersion);
  w.String("robot", d.robot);
  w.StringArray("joints", d.joint_names);
  w.FloatArray("lower", d.lower_limits.data(), d.lower_limits.size());
  w.FloatArray("upper", d.upper_limits.data(), d.upper_limits.size());
  w.String("root_body", d.root_body);
  w.String("axes", d.axes);
  w.String("model_hash", d.model_hash);
  w.Uint("seq", d.seq);
  w.Int("t_wall", d.t_wall_ns);
  w.Uint("incarnation", d.incarnation);
  return w.Finish();
}

RobotDescription DecodeRobotDescription(std::string_view bytes) {
  const wire::Reader r(bytes, RobotDescription::kType, RobotDescription::kVersion);
  RobotDescription d;
  d.robot = r.String("robot", kMaxNameBytes);
  d.joint_names = r.StringVector("joints", kMaxRobotJoints, kMaxNameBytes);
  for (size_t i = 0; i < d.joint_names.size(); ++i) {
    if (d.joint_names[i].empty()) r.Fail("joints", "joint " + std::to_string(i) + " has no name");
  }
  const size_t n = d.joint_names.size();
  d.lower_limits.resize(n);
  d.upper_limits.resize(n);
  r.Floats("lower", d.lower_limits.data(), n, /*finite=*/true);
  r.Floats("upper", d.upper_limits.data(), n, /*finite=*/true);
  for (size_t i = 0; i < n; ++i) {
    if (d.lower_limits[i] > d.upper_limits[i]) {
      r.Fail("lower", "joint " + d.joint_names[i] + ": lower limit " +
                          std::to_string(d.lower_limits[i]) + " exceeds upper limit " +
                          std::to_string(d.upper_limits[i]));
    }
  }
  d.root_body = r.String("root_body", kMaxNameBytes);
  d.axes = r.String("axes", 16);
  if (d.axes != "z_up") r.Fail("axes", "expected \"z_up\", found \"" + d.axes + "\"");
  d.model_hash = r.String("model_hash", kMaxNameBytes);
  d.seq = r.Uint("seq");
  d.t_wall_ns = r.Int("t_wall");
  if (r.Find("incarnation") != nullptr) d.incarnation = r.Uint("incarnation");
  return d;
}

std::string Encode(const RobotFrame& f) {
  wire::Writer w(RobotFrame::kType, RobotFrame::kVersion);
  w.String("stream", f.stream);
  w.Uint("seq", f.seq);
  w.Uint("source_seq", f.source_seq);
  w.Uint("frame", f.frame);
  w.Int("t_mono", f.t_mono_ns);
  w.Int("t_wall", f.t_wall_ns);
  w.Int("source_t_mono", f.source_t_mono_ns);
  w.FloatArray("root_pos", f.root_position.data(), f.root_position.size());
  w.FloatArray("root_rot", f.root_orientation.data(), f.root_orientation.size());
  w.FloatArray("q", f.joint_positions.data(), f.joint_positions.size());
  w.FloatArray("qd", f.joint_velocities.data(), f.joint_velocities.size());
  w.Float("residual", f.residual);
  w.String("model_hash", f.model_hash);
  w.Bool("eos", f.end_of_stream);
  if (!f.end_reason.empty()) w.String("end_reason", f.end_reason);
  w.Uint("incarnation", f.incarnation);
  return w.Finish();
}

RobotFrame DecodeRobotFrame(std::string_view bytes) {
  const wire::Reader r(bytes, RobotFrame::kType, RobotFrame::kVersion);
  RobotFrame f;
  f.stream = r.StreamId("stream");
  f.seq = r.Uint("seq");
  f.source_seq = r.Uint("source_seq");
  f.frame = r.Uint("frame");
  f.t_mono_ns = r.Int("t_mono");
  f.t_wall_ns = r.Int("t_wall");
  f.source_t_mono_ns = r.Int("source_t_mono");
  r.Floats("root_pos", f.root_position.data(), 3, /*finite=*/true);
  r.Floats("root_rot", f.root_orientation.data(), 4, /*finite=*/true);
  const auto& q = f.root_orientation;
  const float norm = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  if (std::abs(norm - 1.0f) > 1e-3f) {
    r.Fail("root_rot", "quaternion has norm " + std::to_string(norm) + ", expected 1");
  }
  f.joint_positions = r.FloatVector("q", kMaxRobotJoints, /*finite=*/true);
  f.joint_velocities = r.FloatVector("qd", kMaxRobotJoints, /*finite=*/true);
  if (f.joint_velocities.size() != f.joint_positions.size()) {
    r.Fail("qd", "expected " + std::to_string(f.joint_positions.size()) +
                     " velocities (one per joint in q), found " +
                     std::to_string(f.joint_velocities.size()));
  }
  f.residual = r.Float("residual", /*finite=*/true);
  f.model_hash = r.String("model_hash", kMaxNameBytes);
  f.end_of_stream = r.Bool("eos");
  if (r.Find("end_reason") != nullptr) f.end_reason = r.String("end_reason", kMaxEndReasonBytes);
  if (r.Find("incarnation") != nullptr) f.incarnation = r.Uint("incarnation");
  return f;
}

}  // namespace kinema::msgs
