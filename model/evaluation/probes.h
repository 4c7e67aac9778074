// The probes of the evaluation: pure functions of decoded poses (30 fps, Y up, the body facing
// +Z at frame 0 unless the motion says otherwise) that decide whether a generated motion did what
// its caption says, so they are tested on the procedural data set's own clips.
#pragma once

#include <string>
#include <vector>

#include "model/dataset/families.h"
#include "model/motion/smpl_body.h"

namespace kinema::model {

// What a probe measured and whether it counts as success.
struct ProbeResult {
  bool success = false;
  double value = 0.0;  // the probe's main measure (m, degrees or a fraction; see the probe)
  std::string detail;  // e.g. "advanced 1.42 m along the initial facing"
};

// A family the evaluation prompts for, the parameters its captions describe and its probe.
struct ProbedFamily {
  std::string name;         // e.g. "walk_forward"
  std::string criterion;    // the success rule in words, for the report
  std::string data_family;  // the data set's family whose sampler draws the caption parameters
  // Adjusts sampled parameters so that the caption says what the probe checks (e.g. a left
  // turn of 90 degrees); returns false to reject a draw.
  bool (*accept)(MotionParams* params);
  ProbeResult (*probe)(const std::vector<SmplPose>& poses, double fps);
};

// walk_forward, turn_left_90, jump, wave_right_hand, squat, spin: the six families the default
// model's targets are set on (model/README.md, "kinema_evaluate").
std::vector<ProbedFamily> ProbedFamilies();

// Yaw of each frame's root about +Y, unwrapped, radians; + = left (counter-clockwise from above).
std::vector<double> UnwrappedYaw(const std::vector<SmplPose>& poses);

// The pelvis height a motion starts from: the median of its first 5 frames (a single frame can
// be mid-transition in generated motion). `poses` must not be empty.
double StartingPelvisHeight(const std::vector<SmplPose>& poses);

}  // namespace kinema::model
