#include "model/dataset/locomotion.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "model/dataset/curves.h"
#include "model/dataset/upper_body.h"
#include "model/motion/rotation.h"

namespace kinema::model::synthesis {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector2d;
using Eigen::Vector3d;

constexpr double kInf = std::numeric_limits<double>::infinity();

double LandingDuration(const Stance& s) {
  if (!std::isfinite(s.t_off)) return 0.1;
  return std::min(0.1, 0.3 * (s.t_off - s.t_on));
}

struct StanceSample {
  FootPose pose;
  double pitch = 0.0;
  double yaw = 0.0;
};

StanceSample SampleStance(const BodyGeometry& geometry, int side, const Stance& s,
                          const HeadingTrack* heading, double t) {
  StanceSample out;
  double pitch = s.stance_pitch;
  if (std::isfinite(s.t_on)) {
    const double tau = LandingDuration(s);
    if (t < s.t_on + tau) {
      const double u = Clamp01((t - s.t_on) / tau);
      pitch = s.stance_pitch + (s.land_pitch - s.stance_pitch) * (1.0 - u) * (1.0 - u);
    }
  }
  if (std::isfinite(s.t_off) && t > s.heel_rise_time) {
    const double u = Clamp01((t - s.heel_rise_time) / (s.t_off - s.heel_rise_time));
    pitch = s.stance_pitch + (s.lift_pitch - s.stance_pitch) * u * u;
  }
  double yaw = s.placement.yaw;
  if (heading != nullptr && s.pivot > 0.0) yaw += s.pivot * (heading->At(t) - s.ref_heading);
  out.pitch = pitch;
  out.yaw = yaw;
  out.pose = PlantedFoot(geometry, side, s.placement, yaw, pitch);
  return out;
}

FootTarget SwingBetween(const BodyGeometry& geometry, int side, const Stance& a, const Stance& b,
                        const HeadingTrack* heading, double t) {
  constexpr double kH = 1e-4;  // s, finite-difference step for the end velocities
  const double duration = b.t_on - a.t_off;
  const double s = Clamp01((t - a.t_off) / duration);
  const StanceSample a1 = SampleStance(geometry, side, a, heading, a.t_off);
  const StanceSample a0 = SampleStance(geometry, side, a, heading, a.t_off - kH);
  const StanceSample b0 = SampleStance(geometry, side, b, heading, b.t_on);
  const StanceSample b1 = SampleStance(geometry, side, b, heading, b.t_on + kH);
  const double scale = duration / kH;
  FootTarget target;
  target.contact = FootContact::kNone;
  for (int k = 0; k < 3; ++k) {
    target.pose.ankle[k] =
        Hermite(a1.pose.ankle[k], (a1.pose.ankle[k] - a0.pose.ankle[k]) * scale, b0.pose.ankle[k],
                (b1.pose.ankle[k] - b0.pose.ankle[k]) * scale, s);
  }
  target.pose.ankle.y() += a.swing_height * Bump(s, a.swing_peak);
  // Pitch rates are matched up to 1.5 rad per swing, which keeps a fast toe-off from carrying
  // the foot past vertical.
  const auto slope = [](double rate) { return std::clamp(rate, -1.5, 1.5); };
  const double pitch = Hermite(a1.pitch, slope((a1.pitch - a0.pitch) * scale), b0.pitch,
                               slope((b1.pitch - b0.pitch) * scale), s);
  const double yaw_b0 = a1.yaw + WrapAngle(b0.yaw - a1.yaw);
  const double yaw =
      Hermite(a1.yaw, (a1.yaw - a0.yaw) * scale, yaw_b0, (b1.yaw - b0.yaw) * scale, s);
  target.pose.rotation = RotationY(yaw) * RotX(pitch);
  target.pose.yaw = yaw;
  // Mid-swing the foot follows the shank (toes relaxed, slightly pointed) instead of keeping a
  // world orientation, which would bend the ankle far when the heel kicks up behind.
  target.shank_weight = a.swing_follow * Bump(s, 0.45);
  target.ankle_flexion = 0.25;
  KeepAboveFloor(geometry, side, &target.pose);
  return target;
}

// Linear interpolation of frame-sampled values at time t (clamped).
template <typename T>
T SampleAt(const std::vector<T>& values, double fps, double t) {
  const double x = std::clamp(t * fps, 0.0, static_cast<double>(values.size() - 1));
  const size_t i = std::min(static_cast<size_t>(x), values.size() - 1);
  const size_t j = std::min(i + 1, values.size() - 1);
  const double w = x - static_cast<double>(i);
  return values[i] + (values[j] - values[i]) * w;
}

// First time (s) the monotone phase reaches `target`; +inf if it never does.
double TimeOfPhase(const std::vector<double>& phase, double fps, double target) {
  if (target <= phase.front()) return 0.0;
  const auto it = std::lower_bound(phase.begin(), phase.end(), target);
  if (it == phase.end()) return kInf;
  const size_t i = static_cast<size_t>(it - phase.begin());
  const double w = (target - phase[i - 1]) / (phase[i] - phase[i - 1]);
  return (static_cast<double>(i - 1) + w) / fps;
}

enum class GaitKind { kWalk, kBackward, kSideways, kRun };

// The gait command of a locomotion segment at the current speed (before ramps).
GaitCommand GaitFor(const BodyGeometry& geometry, const BodyStyle& style, const LocomotionParams& p,
                    double speed) {
  GaitCommand c;
  Vector2d dir(0.0, 1.0);
  GaitKind kind = GaitKind::kWalk;
  switch (p.direction) {
    case TravelDirection::kForward:
      break;
    case TravelDirection::kBackward:
      dir = Vector2d(0.0, -1.0);
      kind = GaitKind::kBackward;
      break;
    case TravelDirection::kLeft:
      dir = Vector2d(1.0, 0.0);
      kind = GaitKind::kSideways;
      break;
    case TravelDirection::kRight:
      dir = Vector2d(-1.0, 0.0);
      kind = GaitKind::kSideways;
      break;
  }
  // Running shape blends in between 1.7 and 2.3 m/s (the walk-run transition is near 2 m/s).
  const double run =
      (p.gait == Gait::kWalk || kind != GaitKind::kWalk) ? 0.0 : SmoothStep(1.7, 2.3, speed);
  const double scale = geometry.leg_length / 0.83;
  c.velocity = dir * speed;
  c.turn_lean = 0.0;
  c.toe_out = style.toe_out;
  c.step_width = p.step_width;
  const double energy = style.energy;

  // Walking, by direction.
  GaitCommand w = c;
  double cadence_spm = 0.0;
  switch (kind) {
    case GaitKind::kWalk: {
      // Walk ratio (step length / cadence) ~ 0.0065 m per step/min (Sekiya & Nagasaki 1998),
      // scaled with leg length: v = ratio * c^2 / 60.
      const double ratio = 0.0065 * scale * p.stride_scale;
      cadence_spm = std::sqrt(60.0 * std::max(speed, 0.0) / ratio);
      w.duty = std::clamp(0.62 - 0.04 * (speed - 1.3), 0.57, 0.66);
      w.land_pitch = -0.22 - 0.05 * speed;
      w.lift_pitch = std::min(1.2, 0.55 + 0.35 * speed);
      w.heel_rise = 0.5;
      w.place_fraction = 0.4;
      w.swing_height = 0.035 + 0.02 * speed;
      w.swing_peak = 0.4;
      w.lean = 0.02 + 0.015 * speed;
      w.arm_swing = (0.18 + 0.12 * speed) * energy;
      w.elbow = 0.25 + 0.12 * speed;
      w.elbow_swing = 0.12 + 0.05 * speed;
      w.pelvis_yaw = 0.03 + 0.025 * speed;
      w.pelvis_roll = 0.04 + 0.01 * speed;
      w.sway = std::max(0.008, 0.03 - 0.008 * speed) * energy;
      break;
    }
    case GaitKind::kBackward:
      cadence_spm = 70.0 + 45.0 * speed;
      w.duty = 0.64;
      w.land_pitch = 0.25;   // toes first
      w.lift_pitch = -0.15;  // leaves on the heel
      w.heel_rise = 0.6;
      w.place_fraction = 0.55;
      w.swing_height = 0.05;
      w.lean = -0.02;
      w.arm_swing = -(0.12 + 0.1 * speed) * energy;
      w.elbow = 0.3;
      w.pelvis_yaw = -(0.02 + 0.02 * speed);
      w.pelvis_roll = 0.035;
      w.sway = 0.02 * energy;
      break;
    case GaitKind::kSideways:
      cadence_spm = 80.0 + 50.0 * speed;
      w.duty = 0.66;
      w.land_pitch = 0.0;
      w.lift_pitch = 0.3;
      w.heel_rise = 0.6;
      w.place_fraction = 0.5;
      w.swing_height = 0.05;
      w.lean = 0.01;
      w.arm_swing = 0.04 * energy;
      w.arm_abduction = 0.06;
      w.elbow = 0.3;
      w.pelvis_yaw = 0.0;
      w.pelvis_roll = 0.03;
      w.sway = 0.012;
      w.toe_out = 0.6 * style.toe_out;
      break;
    case GaitKind::kRun:
      break;
  }
  w.cadence = std::max(cadence_spm, 84.0) / 60.0;

  // Running (jog and run): cadence ~ 140 + 9 v steps/min.
  GaitCommand r = w;
  r.cadence = (140.0 + 9.0 * speed) / 60.0 / std::sqrt(p.stride_scale);
  r.duty = std::clamp(0.47 - 0.045 * speed, 0.27, 0.4);
  r.land_pitch = -0.08;
  r.lift_pitch = 0.7;
  r.swing_follow = 1.0;
  r.heel_rise = 0.15;
  r.place_fraction = 0.38;
  r.swing_height = 0.06 + 0.05 * speed;
  r.swing_peak = 0.38;
  r.lean = 0.05 + 0.02 * speed;
  r.arm_swing = (0.35 + 0.06 * speed) * energy;
  r.arm_bias = 0.1;
  r.arm_abduction = -0.04;
  r.elbow = 1.35;
  r.elbow_swing = 0.25;
  r.pelvis_yaw = 0.06 + 0.01 * speed;
  r.pelvis_roll = 0.035;
  r.sway = 0.008;
  c = Lerp(w, r, run);
  c.velocity = dir * speed;
  if (p.cadence > 0.0) c.cadence = p.cadence / 60.0;
  c.lean += p.lean;
  c.arm_swing *= p.arm_swing;

  // Pelvis heights from the leg geometry: at touchdown the front leg must reach its foot.
  const double cycle = 2.0 / c.cadence;
  const double stance_time = c.duty * cycle;
  const double front = c.place_fraction * speed * stance_time;
  const double reach = 0.99 * std::min(geometry.leg_reach[0], geometry.leg_reach[1]);
  const FootPose land = PlantedFoot(geometry, kLeftSide, FootPlacement{}, 0.0, c.land_pitch);
  const FootPose flat = PlantedFoot(geometry, kLeftSide, FootPlacement{}, 0.0, 0.0);
  const double land_offset = land.ankle.z() - flat.ankle.z();
  const double front_reach = std::max(0.0, front + land_offset);
  const double touchdown = land.ankle.y() +
                           std::sqrt(std::max(reach * reach - front_reach * front_reach, 0.01)) -
                           geometry.hip_height;
  const double stand =
      geometry.ankle_height + geometry.LegLength(kLeftSide, style.knee_rest) - geometry.hip_height;
  const double mid_walk =
      geometry.ankle_height + geometry.LegLength(kLeftSide, 0.32) - geometry.hip_height;
  const double mid_run =
      geometry.ankle_height + geometry.LegLength(kLeftSide, 1.05) - geometry.hip_height;
  // Walking: lowest at double support (touchdown), highest at mid-stance.
  const double walk_low = std::min(touchdown, mid_walk - 0.005);
  const double walk_bounce = (mid_walk - walk_low) * p.bounce;
  // Running: lowest at mid-stance, highest in the flight; the touchdown comes ~40 % of the way
  // up from the lowest point, so that is where the front leg must still reach.
  const double run_bounce_size = (0.055 + 0.004 * speed) * p.bounce;
  const double run_low = std::max(touchdown - 0.4 * run_bounce_size, mid_run);
  const double run_bounce = -run_bounce_size;
  const double walk_mean = walk_low + 0.5 * walk_bounce;
  const double run_mean = run_low - 0.5 * run_bounce;
  c.bounce = (1.0 - run) * walk_bounce + run * run_bounce;
  c.pelvis_drop = stand - ((1.0 - run) * walk_mean + run * run_mean);
  if (kind == GaitKind::kSideways) {
    c.bounce = 0.3 * walk_bounce;
    c.pelvis_drop = 0.02;
  }
  return c;
}

}  // namespace

double HeadingTrack::At(double t) const {
  if (values.empty()) return 0.0;
  return SampleAt(values, fps, t);
}

GaitCommand Lerp(const GaitCommand& a, const GaitCommand& b, double w) {
  GaitCommand c;
  const auto mix = [w](double x, double y) { return x + (y - x) * w; };
  c.velocity = a.velocity + (b.velocity - a.velocity) * w;
  c.yaw_rate = mix(a.yaw_rate, b.yaw_rate);
  c.cadence = mix(a.cadence, b.cadence);
  c.duty = mix(a.duty, b.duty);
  c.step_width = mix(a.step_width, b.step_width);
  c.toe_out = mix(a.toe_out, b.toe_out);
  c.place_fraction = mix(a.place_fraction, b.place_fraction);
  c.swing_height = mix(a.swing_height, b.swing_height);
  c.swing_peak = mix(a.swing_peak, b.swing_peak);
  c.land_pitch = mix(a.land_pitch, b.land_pitch);
  c.lift_pitch = mix(a.lift_pitch, b.lift_pitch);
  c.stance_pitch = mix(a.stance_pitch, b.stance_pitch);
  c.heel_rise = mix(a.heel_rise, b.heel_rise);
  c.pivot = mix(a.pivot, b.pivot);
  c.swing_follow = mix(a.swing_follow, b.swing_follow);
  c.pelvis_drop = mix(a.pelvis_drop, b.pelvis_drop);
  c.bounce = mix(a.bounce, b.bounce);
  c.sway = mix(a.sway, b.sway);
  c.pelvis_yaw = mix(a.pelvis_yaw, b.pelvis_yaw);
  c.pelvis_roll = mix(a.pelvis_roll, b.pelvis_roll);
  c.lean = mix(a.lean, b.lean);
  c.arm_swing = mix(a.arm_swing, b.arm_swing);
  c.arm_bias = mix(a.arm_bias, b.arm_bias);
  c.arm_abduction = mix(a.arm_abduction, b.arm_abduction);
  c.elbow = mix(a.elbow, b.elbow);
  c.elbow_swing = mix(a.elbow_swing, b.elbow_swing);
  c.activity = mix(a.activity, b.activity);
  c.turn_lean = mix(a.turn_lean, b.turn_lean);
  return c;
}

GaitCommand RestCommand(const BodyStyle& style) {
  GaitCommand c;
  c.cadence = 1.6;
  c.duty = 0.64;
  c.step_width = style.stance_width;
  c.toe_out = style.toe_out;
  c.place_fraction = 0.5;
  c.swing_height = 0.03;
  c.land_pitch = 0.0;
  c.lift_pitch = 0.2;
  c.pelvis_drop = 0.0;
  c.bounce = 0.0;
  c.sway = 0.0;
  c.pelvis_yaw = 0.0;
  c.pelvis_roll = 0.0;
  c.lean = 0.0;
  c.arm_swing = 0.0;
  c.elbow = style.elbow_rest;
  c.elbow_swing = 0.0;
  c.activity = 0.0;
  return c;
}

StartState StandingStart(const BodyGeometry& geometry, const BodyStyle& style) {
  StartState start;
  for (int side = 0; side < 2; ++side) {
    const double s = SideSign(side);
    FootPlacement& placement = start.feet[side];
    placement.yaw = s * style.toe_out;
    const Vector3d ankle(s * 0.5 * style.stance_width, geometry.ankle_height, 0.0);
    placement.toe = ankle + RotationY(placement.yaw) * geometry.foot[side];
    placement.toe.y() = 0.0;
  }
  start.heading = 0.0;
  start.pelvis = Vector3d(0.0, 0.0, 0.0);
  start.pelvis.y() = StandingPelvisHeight(geometry, style, start.feet, Vector2d::Zero(), 0.0);
  return start;
}

double StandingPelvisHeight(const BodyGeometry& geometry, const BodyStyle& style,
                            const std::array<FootPlacement, 2>& feet, const Vector2d& pelvis_xz,
                            double heading) {
  const Matrix3d r = RotationY(heading);
  double height = kInf;
  for (int side = 0; side < 2; ++side) {
    const FootPose foot = PlantedFoot(geometry, side, feet[side], feet[side].yaw, 0.0);
    const Vector3d hip = r * geometry.hip[side];
    const double dx = pelvis_xz.x() + hip.x() - foot.ankle.x();
    const double dz = pelvis_xz.y() + hip.z() - foot.ankle.z();
    const double leg = geometry.LegLength(side, style.knee_rest);
    const double vertical = std::sqrt(std::max(leg * leg - dx * dx - dz * dz, 0.04));
    height = std::min(height, foot.ankle.y() + vertical - hip.y());
  }
  return height;
}

StartState EndState(const BodyGeometry& geometry, const BodyPlan& plan) {
  const BodyFrame& last = plan.back();
  StartState state;
  for (int side = 0; side < 2; ++side) {
    state.feet[side] = PlacementOf(geometry, side, last.feet[side].pose);
    state.feet[side].toe.y() = 0.0;
  }
  state.pelvis = last.pelvis;
  state.heading = YawOf(last.pelvis_rotation);
  return state;
}

std::vector<GaitCommand> LocomotionCommands(const BodyGeometry& geometry, const BodyStyle& style,
                                            const LocomotionParams& params, int frames, double fps,
                                            bool ramp_in, bool stop) {
  std::vector<GaitCommand> commands(static_cast<size_t>(frames));
  const GaitCommand rest = RestCommand(style);
  const double end = (frames - 1) / fps;
  const double ramp_time =
      params.gait == Gait::kWalk ? 0.5 + 0.35 * params.speed : 0.6 + 0.45 * params.speed;
  const double stop_time = 0.5 + 0.3 * params.speed;
  // After the speed reaches zero each foot needs at most one more step to close the stance:
  // `settle` covers a full gait cycle at no less than 1.9 steps/s.
  const double settle = 1.3;
  for (int i = 0; i < frames; ++i) {
    const double t = i / fps;
    double speed_factor = 1.0, activity = 1.0;
    if (ramp_in) {
      speed_factor = std::min(speed_factor, MinJerk(t / ramp_time));
      activity = std::min(activity, MinJerk(t / 0.45));
    }
    if (stop) {
      speed_factor = std::min(speed_factor, MinJerk((end - settle - t) / stop_time));
      activity = std::min(activity, MinJerk((end - 0.15 - t) / (settle - 0.15)));
    }
    const double speed = params.speed * speed_factor;
    GaitCommand c = GaitFor(geometry, style, params, speed);
    c.yaw_rate = params.turn_rate * speed_factor;
    c.turn_lean = 0.8 * std::atan(speed * c.yaw_rate / kGravity);
    GaitCommand blended = Lerp(rest, c, activity);
    blended.velocity = c.velocity;
    blended.yaw_rate = c.yaw_rate;
    blended.activity = activity;
    if (stop && t > end - settle - stop_time) blended.cadence = std::max(blended.cadence, 1.9);
    // The stance width and toe-out follow the speed, not the activity, so that the feet's final
    // placements are fixed as soon as the body stops moving.
    blended.step_width = rest.step_width + (c.step_width - rest.step_width) * speed_factor;
    blended.toe_out = rest.toe_out + (c.toe_out - rest.toe_out) * speed_factor;
    commands[static_cast<size_t>(i)] = blended;
  }
  return commands;
}

std::vector<GaitCommand> TurnCommands(const BodyGeometry& geometry, const BodyStyle& style,
                                      const TurnParams& params, int frames, double fps) {
  (void)geometry;
  std::vector<GaitCommand> commands(static_cast<size_t>(frames));
  const GaitCommand rest = RestCommand(style);
  const double begin = params.lead_in, duration = params.duration;
  const double peak_rate = 1.875 * std::abs(params.angle) / duration;
  GaitCommand turn = rest;
  turn.step_width = style.stance_width * (params.spin ? 0.8 : 1.0);
  turn.place_fraction = 0.5;
  turn.sway = params.spin ? 0.005 : 0.02;
  turn.bounce = params.spin ? 0.0 : 0.012;
  turn.pelvis_drop = params.spin ? 0.0 : 0.015;
  turn.pelvis_roll = params.spin ? 0.0 : 0.02;
  turn.arm_swing = 0.0;
  turn.swing_height = params.spin ? 0.03 : 0.045;
  if (params.spin) {
    turn.cadence = std::clamp(peak_rate / 1.2, 2.2, 3.2);
    turn.duty = 0.72;
    turn.stance_pitch = 0.22;
    turn.land_pitch = 0.22;
    turn.lift_pitch = 0.4;
    turn.heel_rise = 0.5;
    turn.pivot = 0.85;
    turn.arm_bias = 0.35;
    turn.arm_abduction = -0.05;
    turn.elbow = 1.5;
  } else {
    turn.cadence = std::clamp(peak_rate / 0.6, 1.6, 2.6);
    turn.duty = 0.66;
    turn.land_pitch = 0.0;
    turn.lift_pitch = 0.3;
    turn.heel_rise = 0.55;
    turn.elbow = style.elbow_rest + 0.1;
  }
  for (int i = 0; i < frames; ++i) {
    const double t = i / fps;
    const double u = (t - begin) / duration;
    const double rate =
        (u > 0.0 && u < 1.0) ? params.angle * 30.0 * u * u * (1.0 - u) * (1.0 - u) / duration : 0.0;
    const double activity = Envelope(t, begin - 0.25, 0.35, begin + duration + 0.6, 0.5);
    GaitCommand c = Lerp(rest, turn, activity);
    c.yaw_rate = rate;
    c.activity = activity;
    commands[static_cast<size_t>(i)] = c;
  }
  return commands;
}

FootTarget EvaluateFoot(const BodyGeometry& geometry, int side, const std::vector<Stance>& stances,
                        const HeadingTrack* heading, double t) {
  // The stance containing t, or the swing after stance k.
  size_t k = 0;
  while (k + 1 < stances.size() && stances[k + 1].t_on <= t) ++k;
  const Stance& s = stances[k];
  if (t <= s.t_off || k + 1 == stances.size()) {
    const StanceSample sample = SampleStance(geometry, side, s, heading, std::min(t, s.t_off));
    FootTarget target;
    target.pose = sample.pose;
    target.contact = ContactForPitch(sample.pitch);
    return target;
  }
  return SwingBetween(geometry, side, s, stances[k + 1], heading, t);
}

BodyPlan RunGait(const BodyGeometry& geometry, const BodyStyle& style, const StartState& start,
                 const std::vector<GaitCommand>& commands, double fps, int lead_side) {
  const int n = static_cast<int>(commands.size());
  const int m = n + static_cast<int>(3.0 * fps);
  const double dt = 1.0 / fps;
  const auto command = [&](int i) -> const GaitCommand& {
    return commands[static_cast<size_t>(std::min(i, n - 1))];
  };

  // Root path, heading and phase, with 3 s of look-ahead for foot placement.
  HeadingTrack heading{std::vector<double>(static_cast<size_t>(m)), fps};
  std::vector<Vector2d> path(static_cast<size_t>(m));
  std::vector<double> phase(static_cast<size_t>(m));
  std::vector<double> arc(static_cast<size_t>(m), 0.0);  // path length travelled, m
  heading.values[0] = start.heading;
  path[0] = Vector2d(start.pelvis.x(), start.pelvis.z());
  std::array<double, 2> offset{};
  offset[lead_side] = 0.0;
  offset[1 - lead_side] = 0.5;
  phase[0] = command(0).duty - 0.03;
  for (int i = 0; i + 1 < m; ++i) {
    const GaitCommand& c = command(i);
    const double mid = heading.values[i] + 0.5 * c.yaw_rate * dt;
    const double cs = std::cos(mid), sn = std::sin(mid);
    const Vector2d world(cs * c.velocity.x() + sn * c.velocity.y(),
                         -sn * c.velocity.x() + cs * c.velocity.y());
    path[i + 1] = path[i] + world * dt;
    arc[i + 1] = arc[i] + world.norm() * dt;
    heading.values[i + 1] = heading.values[i] + c.yaw_rate * dt;
    phase[i + 1] = phase[i] + 0.5 * std::max(c.cadence, 0.5) * dt;
  }
  const double horizon = (m - 1) * dt;
  const auto frame_of = [&](double t) {
    return static_cast<int>(std::clamp(t * fps, 0.0, m - 1.0));
  };

  // Stances of each foot.
  std::array<std::vector<Stance>, 2> stances;
  for (int side = 0; side < 2; ++side) {
    const double s = SideSign(side);
    std::vector<Stance>& list = stances[side];
    Stance first;
    first.t_on = -kInf;
    first.placement = start.feet[side];
    first.ref_heading = start.heading;
    // The first lift-off after t = 0.
    int cycle = static_cast<int>(std::floor(phase[0] - offset[side])) - 1;
    double lift = 0.0;
    for (;; ++cycle) {
      const double on = cycle + offset[side];
      const double duty = command(frame_of(TimeOfPhase(phase, fps, on))).duty;
      if (on + duty > phase[0]) {
        lift = TimeOfPhase(phase, fps, on + duty);
        const double stance_time =
            TimeOfPhase(phase, fps, on + duty) - TimeOfPhase(phase, fps, std::max(on, phase[0]));
        first.t_off = lift;
        first.heel_rise_time = lift - (1.0 - command(0).heel_rise) * std::max(stance_time, 0.3);
        break;
      }
    }
    {
      const GaitCommand& c = command(frame_of(first.t_off));
      first.lift_pitch = c.lift_pitch;
      first.swing_height = c.swing_height;
      first.swing_peak = c.swing_peak;
      first.swing_follow = c.swing_follow;
    }
    list.push_back(first);
    for (++cycle;; ++cycle) {
      const double on_phase = cycle + offset[side];
      const double t_on = TimeOfPhase(phase, fps, on_phase);
      if (!std::isfinite(t_on) || t_on >= horizon - 0.5) break;
      const GaitCommand& at_on = command(frame_of(t_on));
      const double t_off = TimeOfPhase(phase, fps, on_phase + at_on.duty);
      if (!std::isfinite(t_off)) break;
      // The foot goes where the path will be `place_fraction` of the way (in distance, so that
      // accelerating and curving gaits keep both legs within reach) through the stance.
      double t_ref = t_on + at_on.place_fraction * (t_off - t_on);
      const double arc_on = SampleAt(arc, fps, t_on), arc_off = SampleAt(arc, fps, t_off);
      if (arc_off - arc_on > 0.01) {
        t_ref = std::clamp(
            TimeOfPhase(arc, fps, arc_on + at_on.place_fraction * (arc_off - arc_on)), t_on, t_off);
      }
      const GaitCommand& at_ref = command(frame_of(t_ref));
      const GaitCommand& at_off = command(frame_of(t_off));
      const double yaw_ref = heading.At(t_ref);
      const Vector2d centre = SampleAt(path, fps, t_ref);
      const Matrix3d turn = RotationY(yaw_ref);
      const Vector3d ankle = Vector3d(centre.x(), geometry.ankle_height, centre.y()) +
                             turn * Vector3d(s * 0.5 * at_ref.step_width, 0.0, 0.0);
      Stance stance;
      stance.t_on = t_on;
      stance.t_off = t_off;
      stance.placement.yaw = yaw_ref + s * at_ref.toe_out;
      stance.placement.toe = ankle + RotationY(stance.placement.yaw) * geometry.foot[side];
      stance.placement.toe.y() = 0.0;
      stance.ref_heading = yaw_ref;
      stance.land_pitch = at_on.land_pitch;
      stance.stance_pitch = at_ref.stance_pitch;
      stance.lift_pitch = at_off.lift_pitch;
      stance.pivot = at_ref.pivot;
      stance.swing_height = at_off.swing_height;
      stance.swing_peak = at_off.swing_peak;
      stance.swing_follow = at_off.swing_follow;
      const double land_end = t_on + LandingDuration(stance);
      stance.heel_rise_time = std::max(land_end, t_on + at_on.heel_rise * (t_off - t_on));
      Stance& previous = list.back();
      const double moved = (stance.placement.toe - previous.placement.toe).norm();
      const double turned = std::abs(WrapAngle(stance.placement.yaw - previous.placement.yaw));
      if (moved < 0.015 && turned < 0.035 && stance.stance_pitch < 1e-3 &&
          previous.stance_pitch < 1e-3) {
        // Too small a step to take: the foot stays planted through this stance too.
        previous.t_off = t_off;
        previous.lift_pitch = stance.lift_pitch;
        previous.swing_height = stance.swing_height;
        previous.swing_peak = stance.swing_peak;
        previous.swing_follow = stance.swing_follow;
        previous.heel_rise_time = std::max(previous.heel_rise_time, stance.heel_rise_time);
        if (std::isfinite(previous.t_on)) {
          previous.heel_rise_time =
              std::max(previous.heel_rise_time, previous.t_on + LandingDuration(previous));
        }
        continue;
      }
      list.push_back(stance);
    }
    list.back().t_off = kInf;
  }

  // Frames: feet, pelvis, upper body.
  BodyPlan plan(static_cast<size_t>(n));
  const double stand_height = start.pelvis.y();
  JointQuaternions rest;
  rest.fill(Eigen::Quaterniond::Identity());
  SetRestUpperBody(geometry, style, &rest);
  const double mid_left = offset[kLeftSide];
  for (int i = 0; i < n; ++i) {
    const double t = i * dt;
    const GaitCommand& c = command(i);
    BodyFrame& frame = plan[static_cast<size_t>(i)];
    for (int side = 0; side < 2; ++side) {
      frame.feet[side] = EvaluateFoot(geometry, side, stances[side], &heading, t);
      frame.knee_yaw[side] = -SideSign(side) * 0.6 * c.toe_out;
    }
    const double a = c.activity;
    const double cyc = 2.0 * kPi * (phase[static_cast<size_t>(i)] - mid_left);
    const double mid_phase = cyc - 2.0 * kPi * c.place_fraction * c.duty;
    const double sway = a * c.sway * std::cos(mid_phase);
    const double bob = a * 0.5 * c.bounce * std::cos(2.0 * mid_phase);
    const double yaw_osc = -a * c.pelvis_yaw * std::cos(cyc);
    const double roll = a * c.pelvis_roll * std::sin(cyc);
    const double tilt = 0.4 * a * c.lean;
    const double yaw = heading.values[static_cast<size_t>(i)];
    const Vector2d& p = path[static_cast<size_t>(i)];
    frame.pelvis = Vector3d(p.x(), stand_height - a * c.pelvis_drop + bob, p.y()) +
                   RotationY(yaw) * Vector3d(sway, 0.0, 0.0);
    frame.pelvis_rotation = RotationY(yaw + yaw_osc) * RotX(tilt) * RotZ(roll - c.turn_lean);

    // Upper body: counter-rotating thorax, level gaze, arms swinging against the legs.
    frame.upper = rest;
    TrunkPose trunk;
    trunk.flex = style.trunk_lean + 0.6 * a * c.lean;
    trunk.bend = roll;
    trunk.twist = -1.5 * yaw_osc;
    SetTrunk(trunk, &frame.upper);
    HeadPose head;
    head.pitch = style.head_pitch - 0.8 * (trunk.flex + tilt);
    head.yaw = 0.5 * yaw_osc;
    SetHead(head, &frame.upper);
    const double arm_phase = std::cos(cyc - 0.3);
    for (int side = 0; side < 2; ++side) {
      const double forward = side == kLeftSide ? -arm_phase : arm_phase;
      const double flexion = 0.05 + a * (c.arm_bias + c.arm_swing * forward - 0.05);
      const double elbow = style.elbow_rest +
                           a * (c.elbow + c.elbow_swing * 0.5 * (1.0 + forward) - style.elbow_rest);
      SetArm(geometry, side,
             SwingArm(side, flexion, style.arm_abduction + a * c.arm_abduction, elbow),
             &frame.upper);
    }
  }
  KeepFeetReachable(geometry, &plan);
  return plan;
}

}  // namespace kinema::model::synthesis
