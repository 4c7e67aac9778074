#include "msgs/smpl_frame.h"

#include <cmath>

#include "msgs/limits.h"
#include "msgs/wire/reader.h"
#include "msgs/wire/writer.h"

namespace kinema::msgs {
namespace {

constexpr float kQuaternionNormTolerance = 1e-3f;

void CheckUnitQuaternions(const wire::Reader& r, std::string_view key, const float* q, int count) {
  for (int i = 0; i < count; ++i) {
    const float norm = std::sqrt(q[4 * i] * q[4 * i] + q[4 * i + 1] * q[4 * i + 1] +
                                 q[4 * i + 2] * q[4 * i + 2] + q[4 * i + 3] * q[4 * i + 3]);
    if (std::abs(norm - 1.0f) > kQuaternionNormTolerance) {
      r.Fail(key, "quaternion " + std::to_string(i) + " has norm " + std::to_string(norm) +
                      ", expected 1");
    }
  }
}

}  // namespace

std::string Encode(const SmplFrame& f) {
  wire::Writer w(SmplFrame::kType, SmplFrame::kVersion);
  w.String("stream", f.stream);
  w.Uint("seq", f.seq);
  w.Uint("frame", f.frame);
  w.Uint("segment", f.segment);
  w.Int("t_mono", f.t_mono_ns);
  w.Int("t_wall", f.t_wall_ns);
  w.Float("fps", f.fps);
  w.FloatArray("root_pos", f.root_translation.data(), f.root_translation.size());
  w.FloatArray("root_rot", f.root_orientation.data(), f.root_orientation.size());
  w.FloatArray("rot", f.local_rotations.data(), f.local_rotations.size());
  w.FloatArray("pos", f.joint_positions.data(), f.joint_positions.size());
  w.Bool("eos", f.end_of_stream);
  if (!f.end_reason.empty()) w.String("end_reason", f.end_reason);
  w.Uint("incarnation", f.incarnation);
  return w.Finish();
}

SmplFrame DecodeSmplFrame(std::string_view bytes) {
  const wire::Reader r(bytes, SmplFrame::kType, SmplFrame::kVersion);
  SmplFrame f;
  f.stream = r.StreamId("stream");
  f.seq = r.Uint("seq");
  f.frame = r.Uint("frame");
  const uint64_t segment = r.Uint("segment");
  if (segment > UINT32_MAX)
    r.Fail("segment", "expected at most 2^32-1, found " + std::to_string(segment));
  f.segment = static_cast<uint32_t>(segment);
  f.t_mono_ns = r.Int("t_mono");
  f.t_wall_ns = r.Int("t_wall");
  f.fps = r.Float("fps", /*finite=*/true);
  if (!(f.fps > 0.0f))
    r.Fail("fps", "expected a positive frame rate, found " + std::to_string(f.fps));
  r.Floats("root_pos", f.root_translation.data(), f.root_translation.size(), true);
  r.Floats("root_rot", f.root_orientation.data(), f.root_orientation.size(), true);
  CheckUnitQuaternions(r, "root_rot", f.root_orientation.data(), 1);
  r.Floats("rot", f.local_rotations.data(), f.local_rotations.size(), true);
  CheckUnitQuaternions(r, "rot", f.local_rotations.data(), kSmplJointCount);
  r.Floats("pos", f.joint_positions.data(), f.joint_positions.size(), true);
  f.end_of_stream = r.Bool("eos");
  if (r.Find("end_reason") != nullptr) f.end_reason = r.String("end_reason", kMaxEndReasonBytes);
  if (r.Find("incarnation") != nullptr) f.incarnation = r.Uint("incarnation");
  return f;
}

}  // namespace kinema::msgs
