// What a motion did, measured from its decoded poses (30 fps, Y up, +X the body's left at frame
// 0) once for every probe of the held-out prompts (model/evaluation/prompt_probes.h): where the
// body went and how it turned, the pelvis's rises and dips, and each arm's and leg's actions.
#pragma once

#include <vector>

#include "model/motion/smpl_body.h"

namespace kinema::model {

struct MotionMeasures {
  double seconds = 0.0;
  // The pelvis's horizontal displacement in the frame of the first frame's facing, m.
  double advance = 0.0;          // + forward
  double lateral = 0.0;          // + to the body's left
  double displacement = 0.0;     // its length
  double path_length = 0.0;      // horizontal length of the pelvis's path, m
  double moving_speed = 0.0;     // median horizontal speed of the frames moving at >= 0.3 m/s, m/s
  double heading_change = 0.0;   // last frame's heading against the first's, deg, + = left
  double heading_extreme = 0.0;  // the largest |heading - first| over the motion, deg
  double rise = 0.0;             // pelvis above standing at its highest, m
  double drop = 0.0;             // pelvis below standing at its lowest, m
  double end_drop = 0.0;         // pelvis below standing at the last frame, m
  int jumps = 0;                 // rises above standing + 5 cm (hysteresis: back below + 2 cm)
  int dips = 0;                  // drops below standing - 15 cm (back above - 7 cm)
  // The longest stretch within 6 cm of the lowest pelvis height (when it drops >= 15 cm), s: a
  // crouch is held there, a squat passes through it.
  double bottom_hold_s = 0.0;
  int claps = 0;  // the wrists closing to 15 cm (apart again beyond 25 cm)
  // Per side, [0] left, [1] right.
  double raised_s[2] = {0, 0};  // the longest the wrist stayed at shoulder height or above, s
  double waving[2] = {0, 0};    // fraction of frames with the wrist above the shoulder
  int swings[2] = {0, 0};       // sideways reversals of the raised wrist (4 cm hysteresis)
  int kicks[2] = {0, 0};        // the ankle 25 cm above its start and 25 cm ahead of the pelvis
  // Thrusts of the wrist to 38 cm ahead of its shoulder near shoulder height, each standing out
  // by 12 cm from the guard before and after.
  int punches[2] = {0, 0};
  // The longest the wrist stayed 30 cm ahead of, 30 cm above, or 35 cm out to the side of its
  // shoulder, s.
  double reach_forward_s[2] = {0, 0};
  double reach_up_s[2] = {0, 0};
  double reach_out_s[2] = {0, 0};
};

MotionMeasures MeasureMotion(const std::vector<SmplPose>& poses, double fps);

// The value at `fraction` (0.5: the median) of the sorted values; 0 for none.
double Percentile(std::vector<double> values, double fraction);

}  // namespace kinema::model
