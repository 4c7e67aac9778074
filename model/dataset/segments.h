// Generators of one segment each, from a start state: the body plan of every family that stays
// in place or side-steps (jumps are in jump.h; locomotion and turning go through the gait engine
// in locomotion.h). Each writes exactly `frames` frames at `fps` and ends standing still with
// both feet flat.
#pragma once

#include "model/dataset/body_plan.h"
#include "model/dataset/families.h"
#include "model/dataset/locomotion.h"

namespace kinema::model::synthesis {

struct SegmentContext {
  const BodyGeometry& geometry;
  const BodyStyle& style;
  StartState start;
  double fps = 30.0;
};

// Both feet planted at the start placements, the pelvis at the relaxed standing height over the
// start pelvis position, the style's rest upper body.
BodyPlan StandingPlan(const SegmentContext& context, int frames);

BodyPlan GenerateIdle(const SegmentContext& context, const IdleParams& params, int frames);
BodyPlan GenerateSquat(const SegmentContext& context, const SquatParams& params, int frames);
BodyPlan GenerateCrouch(const SegmentContext& context, const CrouchParams& params, int frames);
BodyPlan GenerateWave(const SegmentContext& context, const WaveParams& params, int frames);
BodyPlan GenerateRaiseArms(const SegmentContext& context, const RaiseArmsParams& params,
                           int frames);
BodyPlan GenerateReach(const SegmentContext& context, const ReachParams& params, int frames);
BodyPlan GenerateKick(const SegmentContext& context, const KickParams& params, int frames);
BodyPlan GeneratePunch(const SegmentContext& context, const PunchParams& params, int frames);
BodyPlan GenerateClap(const SegmentContext& context, const ClapParams& params, int frames);
BodyPlan GenerateSidestep(const SegmentContext& context, const SidestepParams& params, int frames);
}  // namespace kinema::model::synthesis
