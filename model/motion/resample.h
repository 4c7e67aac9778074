// Resampling a motion to another frame rate, with rotation interpolation on the sphere.
#pragma once

#include <vector>

#include "model/motion/smpl_body.h"

namespace kinema::model {

// Output frame k is the motion at time k / fps_out, for every such time within the input's span
// [0, (T - 1) / fps_in]: n_out = floor((T - 1) * fps_out / fps_in) + 1. Between the two nearest
// input frames, local rotations are slerped (model/motion/rotation.h Slerp, shorter arc) and the
// root position, `positions` and `fk_positions` are interpolated linearly; root_orientation and the
// matrices follow the quaternions. When an output time falls on an input frame (always, for an
// integer ratio such as 120 -> 30 or 60 -> 30) that frame is copied bit for bit.
//
// Linear interpolation of positions is exact for route B only at input frames; callers that need
// exact kinematics at in-between times recompute ForwardKinematics from the rotations.
//
// Throws CodecError if `poses` is empty or a rate is not finite and > 0.
std::vector<SmplPose> ResampleMotion(const std::vector<SmplPose>& poses, double fps_in,
                                     double fps_out);

}  // namespace kinema::model
