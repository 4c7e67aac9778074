// Standing families: idle, squat, crouch, wave, raise arms, reach, kick, punch, clap, sidestep.
#include "model/dataset/segments.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "model/dataset/curves.h"
#include "model/dataset/upper_body.h"
#include "model/motion/rotation.h"

namespace kinema::model::synthesis {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector2d;
using Eigen::Vector3d;

std::vector<int> SidesOf(Side side) {
  if (side == Side::kBoth) return {kLeftSide, kRightSide};
  return {side == Side::kLeft ? kLeftSide : kRightSide};
}

double Time(int i, double fps) { return i / fps; }

// A keyframed 0 -> 1 -> 1 -> 0 profile, repeated: ramps up over `up`, holds, ramps down over
// `down`, rests, starting at `begin`.
KeyTrack Pulses(double begin, int count, double up, double hold, double down, double rest) {
  std::vector<std::pair<double, double>> keys;
  double t = begin;
  keys.emplace_back(t, 0.0);
  for (int k = 0; k < count; ++k) {
    keys.emplace_back(t + up, 1.0);
    if (hold > 1e-3) keys.emplace_back(t + up + hold, 1.0);
    keys.emplace_back(t + up + hold + down, 0.0);
    t += up + hold + down + rest;
    if (k + 1 < count && rest > 1e-3) keys.emplace_back(t, 0.0);
  }
  return KeyTrack(keys);
}

// Small idle motion shared by the standing families: breathing and a slow 1 cm weight shift.
void AddBreathing(const BodyStyle& style, double t, double heading, BodyFrame* frame) {
  const double shift = 0.008 * std::sin(2.0 * kPi * t / 5.3) * style.energy;
  frame->pelvis += RotationY(heading) * Vector3d(shift, 0.0, 0.0);
  frame->pelvis_rotation = frame->pelvis_rotation * RotationZ(0.6 * shift);
}

double Breath(double t) { return 0.012 * std::sin(2.0 * kPi * t / 3.9); }

void SetTrunkAndHead(const BodyStyle& style, const TrunkPose& trunk, double pelvis_tilt,
                     double head_yaw, JointQuaternions* upper) {
  SetTrunk(trunk, upper);
  HeadPose head;
  head.pitch = style.head_pitch - 0.85 * (trunk.flex + pelvis_tilt);
  head.yaw = head_yaw;
  head.roll = -0.5 * trunk.bend;
  SetHead(head, upper);
}

// How the body goes down in a squat or a crouch, per metre of pelvis drop.
struct Lowering {
  double back;      // m of pelvis travel backward
  double tilt;      // rad of pelvis tilt forward
  double trunk;     // rad of trunk flexion
  double knees_in;  // share of the knees' outward turn taken away at the bottom (per unit of u)
};
constexpr Lowering kSquatLowering{0.42, 0.9, 0.6, 0.7};
constexpr Lowering kCrouchLowering{0.3, 0.75, 1.0, 0.5};

// Lowers a standing frame (with breathing) by `drop` m, at `u` in [0, 1] of the way down, hips
// back, and poses the trunk and head over it.
void Lower(const BodyStyle& style, const Lowering& lowering, double t, double heading, double u,
           double drop, BodyFrame* f) {
  AddBreathing(style, t, heading, f);
  f->pelvis += RotationY(heading) * Vector3d(0.0, -drop, -lowering.back * drop);
  const double tilt = lowering.tilt * drop;
  f->pelvis_rotation = f->pelvis_rotation * RotationX(tilt);
  for (int side = 0; side < 2; ++side) f->knee_yaw[side] *= 1.0 - lowering.knees_in * u;
  TrunkPose trunk;
  trunk.flex = style.trunk_lean + lowering.trunk * drop + Breath(t);
  SetTrunkAndHead(style, trunk, tilt, 0.0, &f->upper);
}

}  // namespace

BodyPlan StandingPlan(const SegmentContext& context, int frames) {
  const BodyGeometry& geometry = context.geometry;
  const StartState& start = context.start;
  BodyPlan plan(static_cast<size_t>(frames));
  const Vector2d xz(start.pelvis.x(), start.pelvis.z());
  const double height =
      StandingPelvisHeight(geometry, context.style, start.feet, xz, start.heading);
  BodyFrame frame;
  frame.pelvis = Vector3d(xz.x(), height, xz.y());
  frame.pelvis_rotation = RotationY(start.heading);
  for (int side = 0; side < 2; ++side) {
    frame.feet[side].pose =
        PlantedFoot(geometry, side, start.feet[side], start.feet[side].yaw, 0.0);
    frame.feet[side].contact = FootContact::kFlat;
    frame.knee_yaw[side] = -0.6 * WrapAngle(start.feet[side].yaw - start.heading);
  }
  SetRestUpperBody(geometry, context.style, &frame.upper);
  std::fill(plan.begin(), plan.end(), frame);
  return plan;
}

BodyPlan GenerateIdle(const SegmentContext& context, const IdleParams& p, int frames) {
  BodyPlan plan = StandingPlan(context, frames);
  const BodyStyle& style = context.style;
  const double heading = context.start.heading;
  const double end = frames / context.fps;
  for (int i = 0; i < frames; ++i) {
    const double t = Time(i, context.fps);
    BodyFrame& f = plan[static_cast<size_t>(i)];
    const double env = Envelope(t, 0.0, 0.8, end, 0.8);
    const double phase = 2.0 * kPi * (t / p.sway_period + p.phase);
    const double lateral = env * p.sway_amplitude * std::sin(phase) * style.energy;
    const double roll = 0.9 * lateral;
    f.pelvis += RotationY(heading) * Vector3d(lateral, -0.15 * std::abs(lateral), 0.0);
    f.pelvis_rotation =
        RotationY(heading + 0.03 * env * std::sin(0.5 * phase + 1.0)) * RotationZ(roll);
    TrunkPose trunk;
    trunk.flex = style.trunk_lean + p.breathing * std::sin(2.0 * kPi * t / 3.8);
    trunk.bend = 0.6 * roll;
    trunk.twist = 0.04 * env * std::sin(0.7 * phase);
    const double look = Envelope(t, 0.3, 1.0, end - 0.2, 1.0) * p.look_amplitude *
                        std::sin(2.0 * kPi * t / p.look_period);
    SetTrunkAndHead(style, trunk, 0.0, look, &f.upper);
    for (int side = 0; side < 2; ++side) {
      SetArm(context.geometry, side,
             SwingArm(side, 0.05 + 0.6 * p.breathing * std::sin(2.0 * kPi * t / 3.8),
                      style.arm_abduction, style.elbow_rest),
             &f.upper);
    }
  }
  return plan;
}

BodyPlan GenerateSquat(const SegmentContext& context, const SquatParams& p, int frames) {
  BodyPlan plan = StandingPlan(context, frames);
  const BodyStyle& style = context.style;
  const double heading = context.start.heading;
  const KeyTrack depth = Pulses(p.lead_in, p.count, p.down_time, p.hold, p.up_time, p.rest);
  for (int i = 0; i < frames; ++i) {
    const double t = Time(i, context.fps);
    BodyFrame& f = plan[static_cast<size_t>(i)];
    const double u = depth(t);
    Lower(style, kSquatLowering, t, heading, u, p.depth * u, &f);
    for (int side = 0; side < 2; ++side) {
      const double flexion = p.arms_forward ? 0.05 + 1.45 * u : 0.05 + 0.35 * u;
      const double elbow = style.elbow_rest + (p.arms_forward ? -0.15 : 0.3) * u;
      const double abduction = style.arm_abduction * (1.0 - 0.6 * u);
      SetArm(context.geometry, side, SwingArm(side, flexion, abduction, std::max(elbow, 0.05)),
             &f.upper);
    }
  }
  return plan;
}

BodyPlan GenerateCrouch(const SegmentContext& context, const CrouchParams& p, int frames) {
  BodyPlan plan = StandingPlan(context, frames);
  const BodyStyle& style = context.style;
  const double heading = context.start.heading;
  const KeyTrack depth = Pulses(p.lead_in, 1, p.down_time, p.hold, p.up_time, 0.0);
  for (int i = 0; i < frames; ++i) {
    const double t = Time(i, context.fps);
    BodyFrame& f = plan[static_cast<size_t>(i)];
    const double u = depth(t);
    Lower(style, kCrouchLowering, t, heading, u, p.depth * u, &f);
    for (int side = 0; side < 2; ++side) {
      const double flexion = p.hands_on_knees ? 0.05 + 0.55 * u : 0.05 + 1.0 * u;
      const double elbow = style.elbow_rest + (p.hands_on_knees ? 0.35 : 0.1) * u;
      SetArm(context.geometry, side, SwingArm(side, flexion, style.arm_abduction + 0.1 * u, elbow),
             &f.upper);
    }
  }
  return plan;
}

BodyPlan GenerateWave(const SegmentContext& context, const WaveParams& p, int frames) {
  BodyPlan plan = StandingPlan(context, frames);
  const BodyStyle& style = context.style;
  const double heading = context.start.heading;
  const double raised = p.lead_in + p.raise_time;
  const double waving_end = raised + p.waves / p.frequency;
  const double lowered = waving_end + p.raise_time;
  const std::vector<int> sides = SidesOf(p.hand);
  for (int i = 0; i < frames; ++i) {
    const double t = Time(i, context.fps);
    BodyFrame& f = plan[static_cast<size_t>(i)];
    AddBreathing(style, t, heading, &f);
    const double e = Envelope(t, p.lead_in, p.raise_time, lowered, p.raise_time);
    const double a = Envelope(t, raised - 0.2, 0.3, waving_end + 0.2, 0.3);
    const double osc = a * std::sin(2.0 * kPi * p.frequency * (t - raised));
    TrunkPose trunk;
    trunk.flex = style.trunk_lean + Breath(t);
    if (sides.size() == 1) trunk.bend = -SideSign(sides[0]) * 0.05 * e;
    SetTrunkAndHead(style, trunk, 0.0, 0.0, &f.upper);
    JointQuaternions target = f.upper;
    for (int side : sides) {
      const double s = SideSign(side);
      ArmPose arm;
      if (p.overhead) {
        const Matrix3d r = RotationZ(s * (kPi - 0.4 + 0.6 * p.amplitude * osc)) * RotationX(-0.15);
        arm.upper_dir = r * (-Vector3d::UnitY());
        arm.bend_dir = Vector3d(-s, 0.2, 0.3).normalized();
        arm.elbow = 0.25;
      } else {
        const Matrix3d r = RotationX(-0.35) * RotationZ(s * (1.3 + 0.15 * p.amplitude * osc));
        arm.upper_dir = r * (-Vector3d::UnitY());
        arm.bend_dir = Vector3d(0.0, 1.0, 0.25).normalized();
        arm.elbow = 1.45 - 0.9 * p.amplitude * osc;
      }
      SetArm(context.geometry, side, arm, &target);
      BlendArm(side, target, e, &f.upper);
    }
  }
  return plan;
}

BodyPlan GenerateRaiseArms(const SegmentContext& context, const RaiseArmsParams& p, int frames) {
  BodyPlan plan = StandingPlan(context, frames);
  const BodyStyle& style = context.style;
  const double heading = context.start.heading;
  const KeyTrack lift = Pulses(p.lead_in, p.count, p.raise_time, p.hold, p.lower_time, 0.3);
  const std::vector<int> sides = SidesOf(p.arms);
  for (int i = 0; i < frames; ++i) {
    const double t = Time(i, context.fps);
    BodyFrame& f = plan[static_cast<size_t>(i)];
    AddBreathing(style, t, heading, &f);
    const double u = lift(t);
    TrunkPose trunk;
    trunk.flex = style.trunk_lean + Breath(t) - (p.style == RaiseStyle::kOverhead ? 0.06 * u : 0.0);
    SetTrunkAndHead(style, trunk, 0.0, 0.0, &f.upper);
    for (int side : sides) {
      double flexion = 0.05, abduction = style.arm_abduction, elbow = style.elbow_rest;
      switch (p.style) {
        case RaiseStyle::kForward:
          flexion = 0.05 + u * 1.5;
          abduction = style.arm_abduction * (1.0 - u) + 0.08 * u;
          elbow = style.elbow_rest * (1.0 - u) + 0.1 * u;
          break;
        case RaiseStyle::kSideways:
          abduction = style.arm_abduction + u * (1.5 - style.arm_abduction);
          elbow = style.elbow_rest * (1.0 - u) + 0.1 * u;
          break;
        case RaiseStyle::kOverhead:
          flexion = 0.05 + u * 2.75;
          abduction = style.arm_abduction + u * (0.25 - style.arm_abduction);
          elbow = style.elbow_rest * (1.0 - u) + 0.15 * u;
          f.upper[13 + side] = QuaternionFromMatrix(RotationZ(SideSign(side) * 0.2 * u * u));
          break;
      }
      SetArm(context.geometry, side, SwingArm(side, flexion, abduction, elbow), &f.upper);
    }
  }
  return plan;
}

BodyPlan GenerateReach(const SegmentContext& context, const ReachParams& p, int frames) {
  BodyPlan plan = StandingPlan(context, frames);
  const BodyGeometry& geometry = context.geometry;
  const BodyStyle& style = context.style;
  const double heading = context.start.heading;
  const KeyTrack extend = Pulses(p.lead_in, 1, p.reach_time, p.hold, p.return_time, 0.0);
  const std::vector<int> sides = SidesOf(p.hand);
  const BodyFrame rest_frame = plan.front();
  const ThoraxFrame rest = ComputeThorax(geometry, rest_frame.upper);
  for (int i = 0; i < frames; ++i) {
    const double t = Time(i, context.fps);
    BodyFrame& f = plan[static_cast<size_t>(i)];
    const double e = extend(t);
    AddBreathing(style, t, heading, &f);
    // Hips go back as the trunk leans, keeping the centre of mass over the feet.
    f.pelvis += RotationY(heading) * Vector3d(0.0, -0.03 * e, -0.12 * p.lean * e);
    f.pelvis_rotation = f.pelvis_rotation * RotationX(0.3 * p.lean * e);
    TrunkPose trunk;
    trunk.flex = style.trunk_lean + 0.7 * p.lean * e + Breath(t);
    SetTrunkAndHead(style, trunk, 0.3 * p.lean * e, 0.0, &f.upper);
    const Eigen::Matrix3d to_pelvis = f.pelvis_rotation.transpose();
    for (int side : sides) {
      const double s = SideSign(side);
      const Vector3d rest_wrist = WristPosition(geometry, side, f.upper);
      // The target in the heading frame of the start pelvis, then in the current pelvis frame.
      const double inward = sides.size() == 2 ? 0.75 : 0.45;
      const Vector3d target_heading(s * inward * std::abs(rest.shoulder[side].x()),
                                    p.height - rest_frame.pelvis.y(),
                                    rest.shoulder[side].z() + p.distance);
      const Vector3d world = rest_frame.pelvis + RotationY(heading) * target_heading;
      const Vector3d target = to_pelvis * (world - f.pelvis);
      const Vector3d wrist = rest_wrist + (target - rest_wrist) * e;
      ReachArm(geometry, side, wrist, Vector3d(s * 0.4, -1.0, -0.3).normalized(), &f.upper);
    }
  }
  return plan;
}

BodyPlan GenerateKick(const SegmentContext& context, const KickParams& p, int frames) {
  BodyPlan plan = StandingPlan(context, frames);
  const BodyGeometry& geometry = context.geometry;
  const BodyStyle& style = context.style;
  const double heading = context.start.heading;
  const Matrix3d turn = RotationY(heading);
  const int kick = p.leg == Side::kLeft ? kLeftSide : kRightSide;
  const int support = 1 - kick;
  const double sp = p.speed;
  const double cycle = 1.74 / sp;
  const BodyFrame base = plan.front();
  const FootPose kick_foot = base.feet[kick].pose;
  const FootPose support_foot = base.feet[support].pose;
  // Pelvis shift over the support foot (horizontal, 70 % of the way).
  Vector3d shift = 0.7 * (support_foot.ankle - base.pelvis);
  shift.y() = -0.025;
  for (int k = 0; k < p.count; ++k) {
    const double t0 = p.lead_in + k * (cycle + p.rest);
    const double t1 = t0 + 0.35 / sp, t2 = t1 + 0.25 / sp, t3 = t2 + 0.26 / sp;
    const double t4 = t3 + 0.28 / sp, t5 = t4 + 0.3 / sp, t6 = t5 + 0.3 / sp;
    // Apex: the foot at `height`, as far forward as the (almost straight) leg reaches.
    const Vector3d hip = base.pelvis + shift + turn * geometry.hip[kick];
    const double rise = std::max(0.05, hip.y() - p.height);
    const double reach = 0.93 * geometry.leg_reach[kick];
    const double forward = std::sqrt(std::max(reach * reach - rise * rise, 0.01));
    const Vector3d hip_heading = turn.transpose() * (hip - kick_foot.ankle);
    const Vector3d apex(0.6 * hip_heading.x(), p.height - kick_foot.ankle.y(),
                        hip_heading.z() + forward);
    const std::vector<std::pair<double, Vector3d>> keys = {
        {t1, Vector3d::Zero()},
        {t2, Vector3d(0.0, 0.12, -0.14)},
        {t3, apex},
        {t4, Vector3d(0.3 * apex.x(), 0.24, 0.12)},
        {t5, Vector3d::Zero()}};
    std::array<KeyTrack, 3> ankle;
    for (int c = 0; c < 3; ++c) {
      std::vector<std::pair<double, double>> values;
      for (const auto& key : keys) values.emplace_back(key.first, key.second[c]);
      ankle[c] = KeyTrack(values);
    }
    const KeyTrack pitch({{t1, 0.0}, {t2, 0.6}, {t3, 0.3}, {t4, 0.5}, {t5, 0.0}});
    const KeyTrack weight({{t0, 0.0}, {t1, 1.0}, {t5, 1.0}, {t6, 0.0}});
    const KeyTrack shank({{t1, 0.0}, {t2, 1.0}, {t4, 1.0}, {t5, 0.0}});
    const KeyTrack lean({{t1, 0.0}, {t3, 1.0}, {t5, 0.0}});
    const double strength = std::clamp(p.height / 0.6, 0.3, 1.6);
    for (int i = 0; i < frames; ++i) {
      const double t = Time(i, context.fps);
      if (t < t0 || t > t6) continue;
      BodyFrame& f = plan[static_cast<size_t>(i)];
      const double w = weight(t), l = lean(t);
      f.pelvis = base.pelvis + shift * w;
      f.pelvis_rotation =
          turn * RotationX(-0.12 * strength * l) * RotationZ(SideSign(support) * 0.04 * w);
      if (t > t1 && t < t5) {
        const Vector3d offset(ankle[0](t), ankle[1](t), ankle[2](t));
        f.feet[kick].pose.ankle = kick_foot.ankle + turn * offset;
        f.feet[kick].pose.rotation = RotationY(kick_foot.yaw) * RotationX(pitch(t));
        f.feet[kick].pose.yaw = kick_foot.yaw;
        f.feet[kick].shank_weight = shank(t);
        f.feet[kick].ankle_flexion = 0.35;
        KeepAboveFloor(geometry, kick, &f.feet[kick].pose);
        f.feet[kick].contact = FootContact::kNone;
        f.knee_yaw[kick] = 0.0;
      }
      TrunkPose trunk;
      trunk.flex = style.trunk_lean - 0.18 * strength * l;
      trunk.bend = SideSign(kick) * 0.04 * w;
      SetTrunkAndHead(style, trunk, -0.12 * strength * l, 0.0, &f.upper);
      for (int side = 0; side < 2; ++side) {
        const bool same = side == kick;
        const double flexion = 0.05 + (same ? -0.45 : 0.6) * l;
        const double abduction = style.arm_abduction + 0.35 * w;
        SetArm(geometry, side, SwingArm(side, flexion, abduction, style.elbow_rest + 0.3 * w),
               &f.upper);
      }
    }
  }
  return plan;
}

BodyPlan GeneratePunch(const SegmentContext& context, const PunchParams& p, int frames) {
  BodyPlan plan = StandingPlan(context, frames);
  const BodyGeometry& geometry = context.geometry;
  const BodyStyle& style = context.style;
  const double heading = context.start.heading;
  const ThoraxFrame rest = ComputeThorax(geometry, plan.front().upper);
  const double arm_length = (geometry.upper_arm[0].norm() + geometry.forearm[0].norm());
  const double guard_up = p.lead_in + 0.4;
  const double punches_end = guard_up + p.count * p.interval;
  const double pelvis_height = plan.front().pelvis.y();
  std::vector<KeyTrack> strikes;
  for (int k = 0; k < p.count; ++k) {
    const double tp = guard_up + k * p.interval;
    const double out = std::min(0.14, 0.3 * p.interval);
    strikes.push_back(KeyTrack({{tp, 0.0},
                                {tp + out, 1.0},
                                {tp + out + 0.05, 1.0},
                                {tp + std::min(p.interval, out + 0.05 + 0.22), 0.0}}));
  }
  for (int i = 0; i < frames; ++i) {
    const double t = Time(i, context.fps);
    BodyFrame& f = plan[static_cast<size_t>(i)];
    AddBreathing(style, t, heading, &f);
    const double g = Envelope(t, p.lead_in, 0.4, punches_end + 0.5, 0.5);
    std::array<double, 2> extension = {0.0, 0.0};
    for (int k = 0; k < p.count; ++k) {
      int side = p.hand == Side::kLeft ? kLeftSide : kRightSide;
      if (p.hand == Side::kBoth) side = k % 2 == 0 ? kRightSide : kLeftSide;
      extension[side] = std::max(extension[side], strikes[static_cast<size_t>(k)](t));
    }
    TrunkPose trunk;
    trunk.flex = style.trunk_lean + 0.06 * g + Breath(t);
    trunk.twist = 0.35 * (extension[kRightSide] - extension[kLeftSide]);
    f.pelvis_rotation = f.pelvis_rotation * RotationY(0.3 * trunk.twist);
    SetTrunkAndHead(style, trunk, 0.0, -0.6 * trunk.twist, &f.upper);
    JointQuaternions target = f.upper;
    for (int side = 0; side < 2; ++side) {
      const double s = SideSign(side);
      const Vector3d shoulder = rest.shoulder[side];
      const Vector3d guard(s * 0.11, shoulder.y() - 0.1, shoulder.z() + 0.24);
      const Vector3d strike(s * 0.03, p.height - pelvis_height, shoulder.z() + 0.93 * arm_length);
      const Vector3d wrist = guard + (strike - guard) * extension[side];
      ReachArm(geometry, side, wrist, Vector3d(s * 0.5, -1.0, -0.1).normalized(), &target);
      BlendArm(side, target, g, &f.upper);
    }
  }
  return plan;
}

BodyPlan GenerateClap(const SegmentContext& context, const ClapParams& p, int frames) {
  BodyPlan plan = StandingPlan(context, frames);
  const BodyGeometry& geometry = context.geometry;
  const BodyStyle& style = context.style;
  const double heading = context.start.heading;
  const ThoraxFrame rest = ComputeThorax(geometry, plan.front().upper);
  const double ready = p.lead_in + 0.45;
  const double clapping_end = ready + p.count / p.frequency;
  for (int i = 0; i < frames; ++i) {
    const double t = Time(i, context.fps);
    BodyFrame& f = plan[static_cast<size_t>(i)];
    AddBreathing(style, t, heading, &f);
    const double g = Envelope(t, p.lead_in, 0.45, clapping_end + 0.45, 0.45);
    const double tau = std::clamp(t - ready, 0.0, p.count / p.frequency);
    const double open = 0.5 + 0.5 * std::cos(2.0 * kPi * p.frequency * tau);
    TrunkPose trunk;
    trunk.flex = style.trunk_lean + Breath(t);
    SetTrunkAndHead(style, trunk, 0.0, 0.0, &f.upper);
    JointQuaternions target = f.upper;
    for (int side = 0; side < 2; ++side) {
      const double s = SideSign(side);
      const Vector3d shoulder = rest.shoulder[side];
      const double half_gap = 0.045 + 0.17 * open;
      const Vector3d wrist = p.overhead
                                 ? Vector3d(s * half_gap, shoulder.y() + 0.42, shoulder.z() + 0.1)
                                 : Vector3d(s * half_gap, shoulder.y() - 0.2, shoulder.z() + 0.3);
      const Vector3d pole = p.overhead ? Vector3d(s, 0.0, -0.3).normalized()
                                       : Vector3d(s * 0.6, -1.0, 0.0).normalized();
      ReachArm(geometry, side, wrist, pole, &target);
      BlendArm(side, target, g, &f.upper);
    }
  }
  return plan;
}

BodyPlan GenerateSidestep(const SegmentContext& context, const SidestepParams& p, int frames) {
  const BodyGeometry& geometry = context.geometry;
  const BodyStyle& style = context.style;
  const StartState& start = context.start;
  BodyPlan plan = StandingPlan(context, frames);
  const Matrix3d turn = RotationY(start.heading);
  const int lead = p.direction == TravelDirection::kLeft ? kLeftSide : kRightSide;
  const int trail = 1 - lead;
  const double dir = SideSign(lead);
  const Vector3d step = turn * Vector3d(dir * p.step_length, 0.0, 0.0);
  std::array<std::vector<Stance>, 2> stances;
  for (int side = 0; side < 2; ++side) {
    Stance first;
    first.t_on = -std::numeric_limits<double>::infinity();
    first.placement = start.feet[side];
    stances[side].push_back(first);
  }
  const double height0 = plan.front().pelvis.y();
  const Vector3d pelvis0 = plan.front().pelvis;
  std::vector<std::pair<double, double>> lateral_keys = {{0.0, 0.0}};
  std::vector<std::pair<double, double>> height_keys = {{0.0, 0.0}};
  const double wide_drop = 0.015 + 0.06 * p.step_length;
  for (int k = 0; k < p.count; ++k) {
    const double tb = p.lead_in + k * p.step_time, T = p.step_time;
    const auto add_step = [&](int side, double lift, double land, int index) {
      Stance& previous = stances[side].back();
      previous.t_off = lift;
      previous.lift_pitch = 0.12;
      previous.heel_rise_time = lift - 0.1 * T;
      previous.swing_height = 0.05;
      previous.swing_peak = 0.45;
      Stance next;
      next.t_on = land;
      next.placement = start.feet[side];
      next.placement.toe += step * (index + 1);
      next.land_pitch = 0.0;
      stances[side].push_back(next);
    };
    add_step(lead, tb + 0.12 * T, tb + 0.42 * T, k);
    add_step(trail, tb + 0.58 * T, tb + 0.88 * T, k);
    lateral_keys.emplace_back(tb + 0.1 * T, k - 0.04);
    lateral_keys.emplace_back(tb + 0.45 * T, k + 0.45);
    lateral_keys.emplace_back(tb + 0.55 * T, k + 0.6);
    lateral_keys.emplace_back(tb + 0.95 * T, k + 1.0);
    height_keys.emplace_back(tb + 0.12 * T, 0.0);
    height_keys.emplace_back(tb + 0.5 * T, wide_drop);
    height_keys.emplace_back(tb + 0.88 * T, 0.0);
  }
  for (int side = 0; side < 2; ++side) {
    stances[side].back().t_off = std::numeric_limits<double>::infinity();
  }
  const KeyTrack lateral(lateral_keys), drop(height_keys);
  for (int i = 0; i < frames; ++i) {
    const double t = Time(i, context.fps);
    BodyFrame& f = plan[static_cast<size_t>(i)];
    for (int side = 0; side < 2; ++side) {
      f.feet[side] = EvaluateFoot(geometry, side, stances[side], nullptr, t);
    }
    const double x = lateral(t);
    f.pelvis = pelvis0 + step * x;
    f.pelvis.y() = height0 - drop(t);
    const double swing = std::sin(kPi * Clamp01(x - std::floor(x)));
    f.pelvis_rotation = turn * RotationZ(dir * 0.03 * swing);
    AddBreathing(style, t, start.heading, &f);
    TrunkPose trunk;
    trunk.flex = style.trunk_lean + Breath(t);
    trunk.bend = -dir * 0.03 * swing;
    SetTrunkAndHead(style, trunk, 0.0, 0.0, &f.upper);
    for (int side = 0; side < 2; ++side) {
      SetArm(
          geometry, side,
          SwingArm(side, 0.05, style.arm_abduction + 0.12 * swing, style.elbow_rest + 0.1 * swing),
          &f.upper);
    }
  }
  KeepFeetReachable(geometry, &plan);
  return plan;
}

}  // namespace kinema::model::synthesis
