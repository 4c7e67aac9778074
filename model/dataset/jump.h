// Jumps in place, forward, backward and sideways: a countermovement, a push, a ballistic flight
// and a landing that absorbs it, from the same start state as every other segment.
#pragma once

#include "model/dataset/segments.h"

namespace kinema::model::synthesis {

// Phase durations of a jump sequence, s (a function of the parameters only).
struct JumpTiming {
  double crouch = 0.0;          // countermovement from standing
  double rebound_crouch = 0.0;  // countermovement straight from a landing
  double push = 0.0;            // propulsion
  double flight = 0.0;          // both feet off the floor
  double absorb = 0.0;          // landing to the lowest point
  double recover = 0.0;         // back to standing
  double total = 0.0;           // the whole segment, lead-in and settling included
};
JumpTiming TimeJump(const JumpParams& params);

BodyPlan GenerateJump(const SegmentContext& context, const JumpParams& params, int frames);

}  // namespace kinema::model::synthesis
