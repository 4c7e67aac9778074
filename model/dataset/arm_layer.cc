#include "model/dataset/arm_layer.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <type_traits>

#include "model/dataset/curves.h"
#include "model/dataset/segments.h"
#include "model/dataset/upper_body.h"

namespace kinema::model::synthesis {
namespace {

// The lead-in of a layered action, s, and the time it leaves at the end of the segment, s.
constexpr double kLayerLeadIn = 0.2;
constexpr double kLayerTail = 0.1;

std::vector<int> SidesOf(Side side) {
  if (side == Side::kBoth) return {kLeftSide, kRightSide};
  return {side == Side::kLeft ? kLeftSide : kRightSide};
}

BodyPlan PlanArmAction(const SegmentContext& context, const MotionParams& action, int frames) {
  if (const auto* p = std::get_if<WaveParams>(&action)) return GenerateWave(context, *p, frames);
  if (const auto* p = std::get_if<RaiseArmsParams>(&action)) {
    return GenerateRaiseArms(context, *p, frames);
  }
  if (const auto* p = std::get_if<PunchParams>(&action)) return GeneratePunch(context, *p, frames);
  if (const auto* p = std::get_if<ClapParams>(&action)) return GenerateClap(context, *p, frames);
  if (const auto* p = std::get_if<ReachParams>(&action)) return GenerateReach(context, *p, frames);
  throw std::invalid_argument(
      "arm layer: expected the parameters of wave, raise_arms, punch, clap or reach_forward");
}

// Seconds an action may take: the segment less the lead-in, the action's own settling (0.2 s,
// model/dataset/families.cc MotionDuration) and the tail.
double Room(double seconds) { return seconds - kLayerLeadIn - 0.2 - kLayerTail; }

WaveParams Fit(WaveParams p, double seconds) {
  p.lead_in = kLayerLeadIn;
  const double room = Room(seconds);
  // At least one wave: shorter raises first.
  p.raise_time = std::min(p.raise_time, std::max(0.3, 0.5 * (room - 1.0 / p.frequency)));
  p.waves = std::max(1, static_cast<int>(std::floor((room - 2.0 * p.raise_time) * p.frequency)));
  return p;
}

RaiseArmsParams Fit(RaiseArmsParams p, double seconds) {
  p.lead_in = kLayerLeadIn;
  const double room = Room(seconds);
  constexpr double kRest = 0.3;  // between raises (MotionDuration)
  const double cycle = p.raise_time + p.hold + p.lower_time;
  p.count = std::max(1, static_cast<int>(std::floor((room + kRest) / (cycle + kRest))));
  const double spare = room - p.count * cycle - (p.count - 1) * kRest;
  if (spare >= 0.0) {
    p.hold += spare / p.count;  // held up for the rest of the segment
  } else {
    const double scale = room / cycle;  // one raise longer than the segment: quicker
    p.raise_time *= scale;
    p.hold *= scale;
    p.lower_time *= scale;
  }
  return p;
}

PunchParams Fit(PunchParams p, double seconds) {
  p.lead_in = kLayerLeadIn;
  const double punching = Room(seconds) - 0.9;  // the guard rises over 0.4 s, drops over 0.5 s
  p.count = std::max(1, static_cast<int>(std::floor(punching / p.interval)));
  return p;
}

ClapParams Fit(ClapParams p, double seconds) {
  p.lead_in = kLayerLeadIn;
  const double clapping = Room(seconds) - 0.9;  // the hands come together over 0.45 s, part too
  p.count = std::max(1, static_cast<int>(std::floor(clapping * p.frequency)));
  return p;
}

ReachParams Fit(ReachParams p, double seconds) {
  p.lead_in = kLayerLeadIn;
  const double room = Room(seconds);
  const double moving = p.reach_time + p.return_time;
  if (moving + 0.2 > room) {
    const double scale = (room - 0.2) / moving;
    p.reach_time *= scale;
    p.return_time *= scale;
  }
  p.hold = std::max(0.2, room - p.reach_time - p.return_time);
  return p;
}

}  // namespace

bool IsArmAction(const MotionParams& params) {
  return std::holds_alternative<WaveParams>(params) ||
         std::holds_alternative<RaiseArmsParams>(params) ||
         std::holds_alternative<PunchParams>(params) ||
         std::holds_alternative<ClapParams>(params) || std::holds_alternative<ReachParams>(params);
}

std::vector<int> ArmActionSides(const MotionParams& params) {
  if (const auto* p = std::get_if<WaveParams>(&params)) return SidesOf(p->hand);
  if (const auto* p = std::get_if<RaiseArmsParams>(&params)) return SidesOf(p->arms);
  if (const auto* p = std::get_if<ReachParams>(&params)) return SidesOf(p->hand);
  if (IsArmAction(params)) return {kLeftSide, kRightSide};
  return {};
}

MotionParams FitArmAction(const MotionParams& action, double seconds) {
  return std::visit(
      [seconds](const auto& p) -> MotionParams {
        using P = std::decay_t<decltype(p)>;
        if constexpr (std::is_same_v<P, WaveParams> || std::is_same_v<P, RaiseArmsParams> ||
                      std::is_same_v<P, PunchParams> || std::is_same_v<P, ClapParams> ||
                      std::is_same_v<P, ReachParams>) {
          return Fit(p, seconds);
        } else {
          return p;
        }
      },
      action);
}

void LayerArmAction(const BodyGeometry& geometry, const BodyStyle& style,
                    const MotionParams& action, double fps, int frames, BodyFrame* segment) {
  const SegmentContext context{geometry, style, StandingStart(geometry, style), fps};
  const BodyPlan arms = PlanArmAction(context, action, frames);
  const std::vector<int> sides = ArmActionSides(action);
  const double ramp = std::max(1.0, std::min(kLayerBlendSeconds * fps, 0.5 * frames));
  for (int i = 0; i < frames; ++i) {
    const double w = MinJerk(Clamp01(i / ramp)) * MinJerk(Clamp01((frames - 1 - i) / ramp));
    for (int side : sides) BlendArm(side, arms[static_cast<size_t>(i)].upper, w, &segment[i].upper);
  }
}

}  // namespace kinema::model::synthesis
