// Arm actions layered over a segment that moves the legs: a person walks, jogs or turns while
// waving, raising the arms, punching, clapping or reaching. The segment's own plan keeps its
// legs, pelvis, root, spine and head; the arm chains the action moves (collar, shoulder, elbow,
// wrist) come from the action planned standing over the same frames, blended in at the
// segment's start and out at its end over kLayerBlendSeconds.
#pragma once

#include <vector>

#include "model/dataset/body_plan.h"
#include "model/dataset/families.h"

namespace kinema::model::synthesis {

// How long the arms take to go from the segment's own arms to the action's and back, s.
inline constexpr double kLayerBlendSeconds = 0.3;

// Whether the parameters are an arm action that can be layered (wave, raise arms, punch, clap,
// reach).
bool IsArmAction(const MotionParams& params);

// The arm sides an arm action moves: its hand or arms; both for punches (the other hand keeps
// its guard) and claps. Empty for parameters that are not an arm action.
std::vector<int> ArmActionSides(const MotionParams& params);

// The action stretched to fill a segment of `seconds` (>= 3): a short lead-in, and then as many
// repetitions (waves, raises, punches, claps) as fit, a raise or reach held for the rest, so the
// action runs for most of the segment and ends, arms lowered, just before it. Parameters that
// are not an arm action are returned unchanged.
MotionParams FitArmAction(const MotionParams& action, double seconds);

// Replaces the arm chains of the `frames` frames from `segment` by those of `action` (an arm
// action; throws std::invalid_argument otherwise) planned standing for `style`, blended in and
// out. Only the upper-body rotations of the arm chains change.
void LayerArmAction(const BodyGeometry& geometry, const BodyStyle& style,
                    const MotionParams& action, double fps, int frames, BodyFrame* segment);

}  // namespace kinema::model::synthesis
