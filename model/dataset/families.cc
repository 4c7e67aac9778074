// The registry of motion families and their samplers of randomised parameters.
#include "model/dataset/families.h"

#include <algorithm>
#include <cmath>

#include "model/dataset/curves.h"
#include "model/dataset/jump.h"
#include "model/dataset/segments.h"

namespace kinema::model {
namespace {

using synthesis::kPi;

constexpr double kDeg = kPi / 180.0;

// A duration within the budget, preferring [lo, hi].
double DrawDuration(Rng& rng, const SegmentBudget& budget, double lo, double hi) {
  lo = std::clamp(lo, budget.min_seconds, budget.max_seconds);
  hi = std::clamp(hi, budget.min_seconds, budget.max_seconds);
  return rng.Uniform(lo, std::max(lo, hi));
}

Side DrawSide(Rng& rng, double both) {
  const double u = rng.Uniform();
  if (u < both) return Side::kBoth;
  return u < both + 0.55 * (1.0 - both) ? Side::kRight : Side::kLeft;
}

// Fits a counted motion into the budget: fewer repetitions when too long, more lead-in (then more
// repetitions) when too short. `count` and `lead_in` point into `params`, which is changed in
// place and returned.
template <typename P>
P Fit(P& params, int* count, double* lead_in, int max_count, const SegmentBudget& budget) {
  for (int guard = 0; guard < 16; ++guard) {
    const double d = MotionDuration(params);
    if (d > budget.max_seconds && count != nullptr && *count > 1) {
      --*count;
    } else if (d > budget.max_seconds && *lead_in > 0.15) {
      *lead_in = std::max(0.15, *lead_in - (d - budget.max_seconds));
    } else if (d < budget.min_seconds && count != nullptr && *count < max_count) {
      ++*count;
    } else if (d < budget.min_seconds) {
      *lead_in += budget.min_seconds - d;
    } else {
      break;
    }
  }
  return params;
}

LocomotionParams DrawLocomotion(Rng& rng, const SegmentBudget& budget, Gait gait,
                                TravelDirection direction) {
  LocomotionParams p;
  p.gait = gait;
  p.direction = direction;
  p.stride_scale = rng.Uniform(0.9, 1.1);
  p.step_width = rng.Uniform(0.06, 0.14);
  p.arm_swing = rng.Uniform(0.7, 1.3);
  p.lean = rng.TruncatedNormal(0.0, 0.03, -0.06, 0.06);
  p.bounce = rng.Uniform(0.8, 1.2);
  p.start_moving = budget.allow_mid_motion && rng.Bernoulli(0.5);
  p.stop_at_end = budget.end_at_rest || rng.Bernoulli(0.15);
  p.duration = DrawDuration(rng, budget, 3.0, 8.0);
  return p;
}

MotionParams SampleIdle(Rng& rng, const SegmentBudget& budget) {
  IdleParams p;
  p.duration = DrawDuration(rng, budget, 2.5, 7.0);
  p.sway_amplitude = rng.Uniform(0.015, 0.045);
  p.sway_period = rng.Uniform(2.5, 6.0);
  p.look_amplitude = rng.Bernoulli(0.3) ? 0.0 : rng.Uniform(0.1, 0.6);
  p.look_period = rng.Uniform(3.0, 7.0);
  p.breathing = rng.Uniform(0.01, 0.03);
  p.phase = rng.Uniform();
  return p;
}

MotionParams SampleWalkForward(Rng& rng, const SegmentBudget& budget) {
  LocomotionParams p = DrawLocomotion(rng, budget, Gait::kWalk, TravelDirection::kForward);
  const int pace = rng.UniformInt(3);
  p.speed = pace == 0   ? rng.Uniform(0.55, 0.95)
            : pace == 1 ? rng.Uniform(1.05, 1.5)
                        : rng.Uniform(1.6, 2.05);
  return p;
}

MotionParams SampleWalkBackward(Rng& rng, const SegmentBudget& budget) {
  LocomotionParams p = DrawLocomotion(rng, budget, Gait::kWalk, TravelDirection::kBackward);
  p.speed = rng.Uniform(0.35, 1.0);
  p.arm_swing *= 0.8;
  return p;
}

MotionParams SampleWalkSideways(Rng& rng, const SegmentBudget& budget) {
  const TravelDirection d = rng.Bernoulli(0.5) ? TravelDirection::kLeft : TravelDirection::kRight;
  LocomotionParams p = DrawLocomotion(rng, budget, Gait::kWalk, d);
  p.speed = rng.Uniform(0.25, 0.45);
  // Wide enough that the trailing foot never reaches the leading one: the feet's lateral gap
  // shrinks by speed * (half a gait cycle) every step.
  const double half_cycle = 60.0 / (80.0 + 50.0 * p.speed);
  p.step_width = std::max(rng.Uniform(0.3, 0.4), 0.09 + p.speed * half_cycle);
  return p;
}

MotionParams SampleJog(Rng& rng, const SegmentBudget& budget) {
  LocomotionParams p = DrawLocomotion(rng, budget, Gait::kJog, TravelDirection::kForward);
  p.speed = rng.Uniform(2.0, 3.0);
  p.step_width = rng.Uniform(0.04, 0.1);
  p.start_moving = budget.allow_mid_motion && rng.Bernoulli(0.65);
  return p;
}

MotionParams SampleRun(Rng& rng, const SegmentBudget& budget) {
  LocomotionParams p = DrawLocomotion(rng, budget, Gait::kRun, TravelDirection::kForward);
  p.speed = rng.Uniform(3.2, 4.5);
  p.step_width = rng.Uniform(0.03, 0.09);
  p.start_moving = budget.allow_mid_motion && rng.Bernoulli(0.65);
  p.duration = DrawDuration(rng, budget, 2.5, 6.0);
  return p;
}

MotionParams SampleWalkCurve(Rng& rng, const SegmentBudget& budget) {
  LocomotionParams p = DrawLocomotion(rng, budget, Gait::kWalk, TravelDirection::kForward);
  p.path = PathShape::kCurve;
  p.speed = rng.Uniform(0.8, 1.5);
  p.duration = DrawDuration(rng, budget, 3.5, 8.0);
  // 60-180 deg over the segment, on a radius of at least 1.5 m (tighter turns need crossover
  // steps the gait does not make).
  const double angle = rng.Uniform(60.0, 180.0) * kDeg;
  const double rate = std::min(angle / std::max(p.duration - 1.0, 1.0), p.speed / 1.5);
  p.turn_rate = rng.Sign() * rate;
  return p;
}

MotionParams SampleWalkCircle(Rng& rng, const SegmentBudget& budget) {
  LocomotionParams p = DrawLocomotion(rng, budget, Gait::kWalk, TravelDirection::kForward);
  p.path = PathShape::kCircle;
  p.speed = rng.Uniform(0.7, 1.2);
  p.duration = DrawDuration(rng, budget, 6.0, 10.0);
  const double laps = rng.Uniform(0.8, 1.1);
  const double moving = std::max(p.duration - 1.0, 1.0);
  const double radius = std::clamp(p.speed * moving / (2.0 * kPi * laps), 1.0, 2.5);
  p.turn_rate = rng.Sign() * p.speed / radius;
  // Too short for most of a circle (a short second segment): it is a curve.
  if (std::abs(p.turn_rate) * moving < 1.2 * kPi) p.path = PathShape::kCurve;
  return p;
}

MotionParams SampleTurn(Rng& rng, const SegmentBudget& budget) {
  TurnParams p;
  const double angles[] = {45.0, 90.0, 135.0, 180.0};
  // One draw per statement: the order of the draws is part of the data set.
  const double sign = rng.Sign();
  const double nominal = angles[rng.UniformInt(4)];
  p.angle = sign * (nominal + rng.Uniform(-4.0, 4.0)) * kDeg;
  p.duration = std::clamp(std::abs(p.angle) / rng.Uniform(1.0, 1.6), 0.8, 3.5);
  p.lead_in = rng.Uniform(0.2, 0.8);
  p.spin = false;
  return Fit(p, nullptr, &p.lead_in, 1, budget);
}

MotionParams SampleSpin(Rng& rng, const SegmentBudget& budget) {
  TurnParams p;
  const double angles[] = {180.0, 360.0, 360.0, 540.0, 720.0};
  const double sign = rng.Sign();
  const double nominal = angles[rng.UniformInt(5)];
  p.angle = sign * (nominal + rng.Uniform(-5.0, 5.0)) * kDeg;
  p.duration = std::clamp(std::abs(p.angle) / rng.Uniform(3.0, 5.0), 0.6, 4.0);
  p.lead_in = rng.Uniform(0.2, 0.8);
  p.spin = true;
  return Fit(p, nullptr, &p.lead_in, 1, budget);
}

JumpParams DrawJump(Rng& rng) {
  JumpParams p;
  p.count = rng.UniformInt(1, 3);
  // Ranges matched to the real clip in ../shared/data (flight 0.17-0.5 s, crouch 0.08-0.28 m,
  // landing knee flexion 46-82 deg).
  p.height = rng.Uniform(0.06, 0.22);
  p.crouch_depth = rng.Uniform(0.07, 0.25);
  p.landing_depth = rng.Uniform(0.06, 0.18);
  p.turn = rng.TruncatedNormal(0.0, 0.1, -0.25, 0.25);
  p.rest = rng.Bernoulli(0.5) ? 0.0 : rng.Uniform(0.2, 0.8);
  p.tempo = rng.Uniform(0.85, 1.2);
  p.arm_swing = rng.Uniform(0.6, 1.3);
  p.lead_in = rng.Uniform(0.2, 0.8);
  return p;
}

MotionParams SampleJumpInPlace(Rng& rng, const SegmentBudget& budget) {
  JumpParams p = DrawJump(rng);
  return Fit(p, &p.count, &p.lead_in, 4, budget);
}

MotionParams SampleJumpForward(Rng& rng, const SegmentBudget& budget) {
  JumpParams p = DrawJump(rng);
  p.distance = rng.Uniform(0.3, 1.0);
  p.direction = rng.TruncatedNormal(0.0, 0.08, -0.2, 0.2);
  return Fit(p, &p.count, &p.lead_in, 4, budget);
}

MotionParams SampleJumpBackward(Rng& rng, const SegmentBudget& budget) {
  JumpParams p = DrawJump(rng);
  p.distance = rng.Uniform(0.2, 0.5);
  p.height = rng.Uniform(0.05, 0.16);
  p.direction = kPi + rng.TruncatedNormal(0.0, 0.08, -0.2, 0.2);
  return Fit(p, &p.count, &p.lead_in, 4, budget);
}

MotionParams SampleJumpSideways(Rng& rng, const SegmentBudget& budget) {
  JumpParams p = DrawJump(rng);
  p.distance = rng.Uniform(0.2, 0.6);
  const double side = rng.Sign();
  p.direction = side * 0.5 * kPi + rng.TruncatedNormal(0.0, 0.08, -0.2, 0.2);
  return Fit(p, &p.count, &p.lead_in, 4, budget);
}

MotionParams SampleSquat(Rng& rng, const SegmentBudget& budget) {
  SquatParams p;
  p.count = rng.UniformInt(1, 4);
  p.depth = rng.Uniform(0.22, 0.45);
  p.down_time = rng.Uniform(0.7, 1.3);
  p.hold = rng.Bernoulli(0.3) ? 0.0 : rng.Uniform(0.1, 0.5);
  p.up_time = rng.Uniform(0.6, 1.2);
  p.rest = rng.Uniform(0.2, 0.6);
  p.arms_forward = rng.Bernoulli(0.6);
  p.lead_in = rng.Uniform(0.2, 0.7);
  return Fit(p, &p.count, &p.lead_in, 6, budget);
}

MotionParams SampleCrouch(Rng& rng, const SegmentBudget& budget) {
  CrouchParams p;
  p.depth = rng.Uniform(0.35, 0.5);
  p.down_time = rng.Uniform(0.7, 1.4);
  p.hold = rng.Uniform(0.8, 3.0);
  p.up_time = rng.Uniform(0.7, 1.3);
  p.hands_on_knees = rng.Bernoulli(0.4);
  p.lead_in = rng.Uniform(0.2, 0.7);
  while (MotionDuration(p) > budget.max_seconds && p.hold > 0.3) {
    p.hold = std::max(0.3, p.hold - (MotionDuration(p) - budget.max_seconds));
  }
  return Fit(p, nullptr, &p.lead_in, 1, budget);
}

MotionParams SampleWave(Rng& rng, const SegmentBudget& budget) {
  WaveParams p;
  p.hand = DrawSide(rng, 0.2);
  p.waves = rng.UniformInt(2, 6);
  p.frequency = rng.Uniform(1.5, 3.0);
  p.amplitude = rng.Uniform(0.3, 0.6);
  p.overhead = rng.Bernoulli(0.3);
  p.raise_time = rng.Uniform(0.4, 0.8);
  p.lead_in = rng.Uniform(0.2, 0.7);
  return Fit(p, &p.waves, &p.lead_in, 20, budget);
}

MotionParams SampleRaiseArms(Rng& rng, const SegmentBudget& budget) {
  RaiseArmsParams p;
  p.arms = DrawSide(rng, 0.5);
  p.style = static_cast<RaiseStyle>(rng.UniformInt(3));
  p.count = rng.UniformInt(1, 3);
  p.raise_time = rng.Uniform(0.5, 1.1);
  p.hold = rng.Uniform(0.3, 1.5);
  p.lower_time = rng.Uniform(0.5, 1.1);
  p.lead_in = rng.Uniform(0.2, 0.7);
  return Fit(p, &p.count, &p.lead_in, 5, budget);
}

MotionParams SampleReach(Rng& rng, const SegmentBudget& budget) {
  ReachParams p;
  p.hand = DrawSide(rng, 0.3);
  p.height = rng.Uniform(0.8, 1.5);
  p.distance = rng.Uniform(0.35, 0.65);
  p.lean = std::clamp(rng.Uniform(0.0, 0.3) + 0.4 * (1.2 - p.height), 0.0, 0.45);
  p.reach_time = rng.Uniform(0.6, 1.2);
  p.hold = rng.Uniform(0.3, 1.2);
  p.return_time = rng.Uniform(0.6, 1.2);
  p.lead_in = rng.Uniform(0.2, 0.7);
  return Fit(p, nullptr, &p.lead_in, 1, budget);
}

MotionParams SampleKick(Rng& rng, const SegmentBudget& budget) {
  KickParams p;
  p.leg = rng.Bernoulli(0.55) ? Side::kRight : Side::kLeft;
  p.count = rng.UniformInt(1, 3);
  p.height = rng.Uniform(0.35, 0.85);
  p.speed = rng.Uniform(0.85, 1.25);
  p.rest = rng.Uniform(0.2, 0.8);
  p.lead_in = rng.Uniform(0.2, 0.7);
  return Fit(p, &p.count, &p.lead_in, 5, budget);
}

MotionParams SamplePunch(Rng& rng, const SegmentBudget& budget) {
  PunchParams p;
  p.hand = DrawSide(rng, 0.3);
  p.count = rng.UniformInt(1, 6);
  p.interval = rng.Uniform(0.4, 0.8);
  p.height = rng.Uniform(1.2, 1.5);
  p.lead_in = rng.Uniform(0.2, 0.6);
  return Fit(p, &p.count, &p.lead_in, 12, budget);
}

MotionParams SampleClap(Rng& rng, const SegmentBudget& budget) {
  ClapParams p;
  p.count = rng.UniformInt(2, 8);
  p.frequency = rng.Uniform(1.5, 3.0);
  p.overhead = rng.Bernoulli(0.2);
  p.lead_in = rng.Uniform(0.2, 0.6);
  return Fit(p, &p.count, &p.lead_in, 20, budget);
}

MotionParams SampleSidestep(Rng& rng, const SegmentBudget& budget) {
  SidestepParams p;
  p.direction = rng.Bernoulli(0.5) ? TravelDirection::kLeft : TravelDirection::kRight;
  p.count = rng.UniformInt(1, 4);
  p.step_length = rng.Uniform(0.25, 0.5);
  p.step_time = rng.Uniform(0.7, 1.2);
  p.lead_in = rng.Uniform(0.2, 0.6);
  return Fit(p, &p.count, &p.lead_in, 8, budget);
}

}  // namespace

std::vector<MotionFamily> MotionFamilies() {
  return {
      {"stand_idle", "standing still: weight shifts, looking around, breathing", 0.6, SampleIdle},
      {"walk_forward", "walking forward slowly, at a normal pace or fast", 1.4, SampleWalkForward},
      {"walk_backward", "walking backward", 0.8, SampleWalkBackward},
      {"walk_sideways", "walking sideways to the left or right", 0.8, SampleWalkSideways},
      {"jog", "jogging forward (2-3 m/s)", 0.9, SampleJog},
      {"run", "running forward (3.2-4.5 m/s)", 0.9, SampleRun},
      {"walk_curve", "walking along a curve to the left or right", 0.9, SampleWalkCurve},
      {"walk_circle", "walking in a circle, clockwise or counter-clockwise", 0.8, SampleWalkCircle},
      {"turn_in_place", "turning in place by 45 to 180 degrees, left or right", 1.0, SampleTurn},
      {"spin", "spinning on the balls of the feet by 180 to 720 degrees", 0.7, SampleSpin},
      {"jump_in_place", "jumping in place, one to four times", 0.9, SampleJumpInPlace},
      {"jump_forward", "jumping forward 0.3-1 m, one to four times", 0.9, SampleJumpForward},
      {"jump_backward", "jumping backward", 0.5, SampleJumpBackward},
      {"jump_sideways", "jumping to the left or right", 0.6, SampleJumpSideways},
      {"squat", "squatting down and up, one or more times", 0.9, SampleSquat},
      {"crouch", "crouching down low, staying, and standing up", 0.7, SampleCrouch},
      {"wave", "waving with the left, right or both hands", 1.0, SampleWave},
      {"raise_arms", "raising one or both arms forward, sideways or overhead", 1.0,
       SampleRaiseArms},
      {"reach_forward", "reaching forward with one or both hands", 0.8, SampleReach},
      {"kick", "kicking forward with the left or right leg", 1.0, SampleKick},
      {"punch", "punching forward with the left, right or alternating hands", 0.9, SamplePunch},
      {"clap", "clapping the hands", 0.8, SampleClap},
      {"sidestep", "side steps to the left or right (step, then close the feet)", 0.8,
       SampleSidestep},
  };
}

const MotionFamily* FindMotionFamily(const std::vector<MotionFamily>& families,
                                     std::string_view name) {
  for (const MotionFamily& family : families) {
    if (family.name == name) return &family;
  }
  return nullptr;
}

double MotionDuration(const MotionParams& params) {
  struct Visitor {
    double operator()(const IdleParams& p) const { return p.duration; }
    double operator()(const LocomotionParams& p) const { return p.duration; }
    double operator()(const TurnParams& p) const { return p.lead_in + p.duration + 1.4; }
    double operator()(const JumpParams& p) const { return synthesis::TimeJump(p).total; }
    double operator()(const SquatParams& p) const {
      return p.lead_in + p.count * (p.down_time + p.hold + p.up_time) + (p.count - 1) * p.rest +
             0.3;
    }
    double operator()(const CrouchParams& p) const {
      return p.lead_in + p.down_time + p.hold + p.up_time + 0.3;
    }
    double operator()(const WaveParams& p) const {
      return p.lead_in + 2.0 * p.raise_time + p.waves / p.frequency + 0.2;
    }
    double operator()(const RaiseArmsParams& p) const {
      return p.lead_in + p.count * (p.raise_time + p.hold + p.lower_time) + (p.count - 1) * 0.3 +
             0.2;
    }
    double operator()(const ReachParams& p) const {
      return p.lead_in + p.reach_time + p.hold + p.return_time + 0.2;
    }
    double operator()(const KickParams& p) const {
      return p.lead_in + p.count * 1.74 / p.speed + (p.count - 1) * p.rest + 0.2;
    }
    double operator()(const PunchParams& p) const {
      return p.lead_in + 0.4 + p.count * p.interval + 0.5 + 0.2;
    }
    double operator()(const ClapParams& p) const {
      return p.lead_in + 0.9 + p.count / p.frequency + 0.2;
    }
    double operator()(const SidestepParams& p) const {
      return p.lead_in + p.count * p.step_time + 0.3;
    }
  };
  return std::visit(Visitor{}, params);
}

}  // namespace kinema::model
