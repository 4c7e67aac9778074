#include "model/dataset/locomotion.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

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
  target.pose.rotation = RotationY(yaw) * RotationX(pitch);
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

enum class GaitKind { kWalk, kBackward, kSideways };

// The direction of travel in the heading frame (x left, y forward) and the walk it takes.
struct Travel {
  Vector2d direction = Vector2d(0.0, 1.0);
  GaitKind kind = GaitKind::kWalk;
};

Travel TravelFor(TravelDirection direction) {
  switch (direction) {
    case TravelDirection::kForward:
      return {Vector2d(0.0, 1.0), GaitKind::kWalk};
    case TravelDirection::kBackward:
      return {Vector2d(0.0, -1.0), GaitKind::kBackward};
    case TravelDirection::kLeft:
      return {Vector2d(1.0, 0.0), GaitKind::kSideways};
    case TravelDirection::kRight:
      return {Vector2d(-1.0, 0.0), GaitKind::kSideways};
  }
  return {};
}

// Walking forward at `speed`: writes the gait's shape into `w` and returns its cadence, steps/min.
double ShapeForwardWalk(const BodyGeometry& geometry, const LocomotionParams& p, double speed,
                        double energy, GaitCommand* w) {
  // Walk ratio (step length / cadence) ~ 0.0065 m per step/min (Sekiya & Nagasaki 1998),
  // scaled with leg length: v = ratio * c^2 / 60.
  const double scale = geometry.leg_length / 0.83;
  const double ratio = 0.0065 * scale * p.stride_scale;
  const double cadence_spm = std::sqrt(60.0 * std::max(speed, 0.0) / ratio);
  w->duty = std::clamp(0.62 - 0.04 * (speed - 1.3), 0.57, 0.66);
  w->land_pitch = -0.22 - 0.05 * speed;
  w->lift_pitch = std::min(1.2, 0.55 + 0.35 * speed);
  w->heel_rise = 0.5;
  w->place_fraction = 0.4;
  w->swing_height = 0.035 + 0.02 * speed;
  w->swing_peak = 0.4;
  w->lean = 0.02 + 0.015 * speed;
  w->arm_swing = (0.18 + 0.12 * speed) * energy;
  w->elbow = 0.25 + 0.12 * speed;
  w->elbow_swing = 0.12 + 0.05 * speed;
  w->pelvis_yaw = 0.03 + 0.025 * speed;
  w->pelvis_roll = 0.04 + 0.01 * speed;
  w->sway = std::max(0.008, 0.03 - 0.008 * speed) * energy;
  return cadence_spm;
}

// Walking backward: toes first, leaving on the heel. Returns the cadence, steps/min.
double ShapeBackwardWalk(double speed, double energy, GaitCommand* w) {
  w->duty = 0.64;
  w->land_pitch = 0.25;   // toes first
  w->lift_pitch = -0.15;  // leaves on the heel
  w->heel_rise = 0.6;
  w->place_fraction = 0.55;
  w->swing_height = 0.05;
  w->lean = -0.02;
  w->arm_swing = -(0.12 + 0.1 * speed) * energy;
  w->elbow = 0.3;
  w->pelvis_yaw = -(0.02 + 0.02 * speed);
  w->pelvis_roll = 0.035;
  w->sway = 0.02 * energy;
  return 70.0 + 45.0 * speed;
}

// Walking sideways: flat-footed steps, the feet less turned out. Returns the cadence, steps/min.
double ShapeSidewaysWalk(const BodyStyle& style, double speed, double energy, GaitCommand* w) {
  w->duty = 0.66;
  w->land_pitch = 0.0;
  w->lift_pitch = 0.3;
  w->heel_rise = 0.6;
  w->place_fraction = 0.5;
  w->swing_height = 0.05;
  w->lean = 0.01;
  w->arm_swing = 0.04 * energy;
  w->arm_abduction = 0.06;
  w->elbow = 0.3;
  w->pelvis_yaw = 0.0;
  w->pelvis_roll = 0.03;
  w->sway = 0.012;
  w->toe_out = 0.6 * style.toe_out;
  return 80.0 + 50.0 * speed;
}

// `base` shaped as the walk of `kind` at `speed`, its cadence at least 84 steps/min.
GaitCommand WalkCommand(const GaitCommand& base, GaitKind kind, const BodyGeometry& geometry,
                        const BodyStyle& style, const LocomotionParams& p, double speed) {
  GaitCommand w = base;
  double cadence_spm = 0.0;
  switch (kind) {
    case GaitKind::kWalk:
      cadence_spm = ShapeForwardWalk(geometry, p, speed, style.energy, &w);
      break;
    case GaitKind::kBackward:
      cadence_spm = ShapeBackwardWalk(speed, style.energy, &w);
      break;
    case GaitKind::kSideways:
      cadence_spm = ShapeSidewaysWalk(style, speed, style.energy, &w);
      break;
  }
  w.cadence = std::max(cadence_spm, 84.0) / 60.0;
  return w;
}

// The running shape (jog and run) on top of the walk: cadence ~ 140 + 9 v steps/min.
GaitCommand RunCommand(const GaitCommand& walk, const LocomotionParams& p, double speed,
                       double energy) {
  GaitCommand r = walk;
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
  return r;
}

// Sets the pelvis bob and mean drop of `c` (`run` in [0, 1] of the running shape) from the leg
// geometry: at touchdown the front leg must reach its foot.
void SetPelvisHeights(const BodyGeometry& geometry, const BodyStyle& style,
                      const LocomotionParams& p, GaitKind kind, double speed, double run,
                      GaitCommand* c) {
  const double cycle = 2.0 / c->cadence;
  const double stance_time = c->duty * cycle;
  const double front = c->place_fraction * speed * stance_time;
  const double reach = 0.99 * std::min(geometry.leg_reach[0], geometry.leg_reach[1]);
  const FootPose land = PlantedFoot(geometry, kLeftSide, FootPlacement{}, 0.0, c->land_pitch);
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
  c->bounce = (1.0 - run) * walk_bounce + run * run_bounce;
  c->pelvis_drop = stand - ((1.0 - run) * walk_mean + run * run_mean);
  if (kind == GaitKind::kSideways) {
    c->bounce = 0.3 * walk_bounce;
    c->pelvis_drop = 0.02;
  }
}

// The gait command of a locomotion segment at the current speed (before ramps).
GaitCommand GaitFor(const BodyGeometry& geometry, const BodyStyle& style, const LocomotionParams& p,
                    double speed) {
  const Travel travel = TravelFor(p.direction);
  // Running shape blends in between 1.7 and 2.3 m/s (the walk-run transition is near 2 m/s).
  const double run =
      (p.gait == Gait::kWalk || travel.kind != GaitKind::kWalk) ? 0.0 : SmoothStep(1.7, 2.3, speed);
  GaitCommand base;
  base.velocity = travel.direction * speed;
  base.turn_lean = 0.0;
  base.toe_out = style.toe_out;
  base.step_width = p.step_width;
  const GaitCommand walk = WalkCommand(base, travel.kind, geometry, style, p, speed);
  GaitCommand c = Lerp(walk, RunCommand(walk, p, speed, style.energy), run);
  c.velocity = travel.direction * speed;
  if (p.cadence > 0.0) c.cadence = p.cadence / 60.0;
  c.lean += p.lean;
  c.arm_swing *= p.arm_swing;
  SetPelvisHeights(geometry, style, p, travel.kind, speed, run, &c);
  return c;
}

// Where a flat foot lands with its ankle at `ankle` (m, world) turned to `yaw` (rad).
FootPlacement PlacementUnder(const BodyGeometry& geometry, int side, const Vector3d& ankle,
                             double yaw) {
  FootPlacement placement;
  placement.yaw = yaw;
  placement.toe = ankle + RotationY(yaw) * geometry.foot[side];
  placement.toe.y() = 0.0;
  return placement;
}

// The root path of a gait run integrated from its commands, per frame, with 3 s of look-ahead
// past the last command for foot placement.
struct GaitPath {
  GaitPath(const StartState& start, const std::vector<GaitCommand>& commands_in, double fps_in);

  // The command of frame i; the last one past the end.
  const GaitCommand& Command(int i) const {
    return commands[static_cast<size_t>(std::min(i, n - 1))];
  }
  // The frame of time t (s), clamped to the path.
  int FrameOf(double t) const { return static_cast<int>(std::clamp(t * fps, 0.0, m - 1.0)); }
  // The command in force at time t, s.
  const GaitCommand& CommandAt(double t) const { return Command(FrameOf(t)); }
  // The end of the path, s.
  double Horizon() const { return (m - 1) * dt; }

  const std::vector<GaitCommand>& commands;
  int n = 0;                   // frames commanded
  int m = 0;                   // frames integrated
  double fps = 30.0;           // frames/s
  double dt = 0.0;             // s per frame
  HeadingTrack heading;        // rad, + = left
  std::vector<Vector2d> path;  // pelvis over the floor, world (x, z), m
  // Gait cycles (monotone): a foot's stance begins where it crosses an integer plus the foot's
  // offset (0 for the lead foot, 0.5 for the other).
  std::vector<double> phase;
  std::vector<double> arc;  // path length travelled, m
};

GaitPath::GaitPath(const StartState& start, const std::vector<GaitCommand>& commands_in,
                   double fps_in)
    : commands(commands_in),
      n(static_cast<int>(commands_in.size())),
      m(n + static_cast<int>(3.0 * fps_in)),
      fps(fps_in),
      dt(1.0 / fps_in),
      heading{std::vector<double>(static_cast<size_t>(m)), fps_in},
      path(static_cast<size_t>(m)),
      phase(static_cast<size_t>(m)),
      arc(static_cast<size_t>(m), 0.0) {
  heading.values[0] = start.heading;
  path[0] = Vector2d(start.pelvis.x(), start.pelvis.z());
  phase[0] = Command(0).duty - 0.03;
  for (int i = 0; i + 1 < m; ++i) {
    const GaitCommand& c = Command(i);
    const double mid = heading.values[i] + 0.5 * c.yaw_rate * dt;
    const double cs = std::cos(mid), sn = std::sin(mid);
    const Vector2d world(cs * c.velocity.x() + sn * c.velocity.y(),
                         -sn * c.velocity.x() + cs * c.velocity.y());
    path[i + 1] = path[i] + world * dt;
    arc[i + 1] = arc[i] + world.norm() * dt;
    heading.values[i + 1] = heading.values[i] + c.yaw_rate * dt;
    phase[i + 1] = phase[i] + 0.5 * std::max(c.cadence, 0.5) * dt;
  }
}

// Copies what a stance's lift-off and the swing after it need (the lift pitch and the swing's
// height, peak and shank-following) from a gait command or from a later stance.
template <typename Source>
void SetLiftOff(const Source& source, Stance* stance) {
  stance->lift_pitch = source.lift_pitch;
  stance->swing_height = source.swing_height;
  stance->swing_peak = source.swing_peak;
  stance->swing_follow = source.swing_follow;
}

// The gait cycle whose stance a foot with phase offset `offset` is in at t = 0: the first whose
// lift-off comes after it.
int CurrentCycle(const GaitPath& g, double offset) {
  for (int cycle = static_cast<int>(std::floor(g.phase[0] - offset)) - 1;; ++cycle) {
    const double on = cycle + offset;
    const double duty = g.CommandAt(TimeOfPhase(g.phase, g.fps, on)).duty;
    if (on + duty > g.phase[0]) return cycle;
  }
}

// The stance a foot starts in: planted where the start state has it, lifting off at the end of
// its gait cycle `cycle`.
Stance FirstStance(const StartState& start, const GaitPath& g, int side, double offset, int cycle) {
  Stance first;
  first.t_on = -kInf;
  first.placement = start.feet[side];
  first.ref_heading = start.heading;
  const double on = cycle + offset;
  const double duty = g.CommandAt(TimeOfPhase(g.phase, g.fps, on)).duty;
  const double lift = TimeOfPhase(g.phase, g.fps, on + duty);
  const double stance_time = TimeOfPhase(g.phase, g.fps, on + duty) -
                             TimeOfPhase(g.phase, g.fps, std::max(on, g.phase[0]));
  first.t_off = lift;
  first.heel_rise_time = lift - (1.0 - g.Command(0).heel_rise) * std::max(stance_time, 0.3);
  SetLiftOff(g.CommandAt(first.t_off), &first);
  return first;
}

// When a foot is placed under the path: where the path is `fraction` of the way through the
// stance [t_on, t_off] in distance (so that accelerating and curving gaits keep both legs within
// reach), or in time when the path barely moves.
double PlacementTime(const GaitPath& g, double fraction, double t_on, double t_off) {
  double t_ref = t_on + fraction * (t_off - t_on);
  const double arc_on = SampleAt(g.arc, g.fps, t_on), arc_off = SampleAt(g.arc, g.fps, t_off);
  if (arc_off - arc_on > 0.01) {
    t_ref =
        std::clamp(TimeOfPhase(g.arc, g.fps, arc_on + fraction * (arc_off - arc_on)), t_on, t_off);
  }
  return t_ref;
}

// The stance of foot `side` that begins at phase `on_phase`, placed half the step width to its
// side of the path; none when it would begin within 0.5 s of the path's end.
std::optional<Stance> PlanStance(const BodyGeometry& geometry, const GaitPath& g, int side,
                                 double on_phase) {
  const double t_on = TimeOfPhase(g.phase, g.fps, on_phase);
  if (!std::isfinite(t_on) || t_on >= g.Horizon() - 0.5) return std::nullopt;
  const GaitCommand& at_on = g.CommandAt(t_on);
  const double t_off = TimeOfPhase(g.phase, g.fps, on_phase + at_on.duty);
  if (!std::isfinite(t_off)) return std::nullopt;
  const double t_ref = PlacementTime(g, at_on.place_fraction, t_on, t_off);
  const GaitCommand& at_ref = g.CommandAt(t_ref);
  const GaitCommand& at_off = g.CommandAt(t_off);
  const double s = SideSign(side);
  const double yaw_ref = g.heading.At(t_ref);
  const Vector2d centre = SampleAt(g.path, g.fps, t_ref);
  const Matrix3d turn = RotationY(yaw_ref);
  const Vector3d ankle = Vector3d(centre.x(), geometry.ankle_height, centre.y()) +
                         turn * Vector3d(s * 0.5 * at_ref.step_width, 0.0, 0.0);
  Stance stance;
  stance.t_on = t_on;
  stance.t_off = t_off;
  stance.placement = PlacementUnder(geometry, side, ankle, yaw_ref + s * at_ref.toe_out);
  stance.ref_heading = yaw_ref;
  stance.land_pitch = at_on.land_pitch;
  stance.stance_pitch = at_ref.stance_pitch;
  stance.pivot = at_ref.pivot;
  SetLiftOff(at_off, &stance);
  const double land_end = t_on + LandingDuration(stance);
  stance.heel_rise_time = std::max(land_end, t_on + at_on.heel_rise * (t_off - t_on));
  return stance;
}

// A step that would move the foot by less than 1.5 cm and turn it by less than 2 deg, neither
// stance on the balls of the foot, is not taken.
bool TooSmallAStep(const Stance& previous, const Stance& next) {
  const double moved = (next.placement.toe - previous.placement.toe).norm();
  const double turned = std::abs(WrapAngle(next.placement.yaw - previous.placement.yaw));
  return moved < 0.015 && turned < 0.035 && next.stance_pitch < 1e-3 &&
         previous.stance_pitch < 1e-3;
}

// Keeps `previous` planted through `next` too: it lifts off when `next` would have.
void ExtendStance(const Stance& next, Stance* previous) {
  previous->t_off = next.t_off;
  SetLiftOff(next, previous);
  previous->heel_rise_time = std::max(previous->heel_rise_time, next.heel_rise_time);
  if (std::isfinite(previous->t_on)) {
    previous->heel_rise_time =
        std::max(previous->heel_rise_time, previous->t_on + LandingDuration(*previous));
  }
}

// The stances of foot `side` (phase offset `offset`) along the path; the last never lifts off.
std::vector<Stance> ScheduleStances(const BodyGeometry& geometry, const StartState& start,
                                    const GaitPath& g, int side, double offset) {
  const int current = CurrentCycle(g, offset);
  std::vector<Stance> stances = {FirstStance(start, g, side, offset, current)};
  for (int cycle = current + 1;; ++cycle) {
    const std::optional<Stance> next = PlanStance(geometry, g, side, cycle + offset);
    if (!next) break;
    if (TooSmallAStep(stances.back(), *next)) {
      ExtendStance(*next, &stances.back());
    } else {
      stances.push_back(*next);
    }
  }
  stances.back().t_off = kInf;
  return stances;
}

// The determinants of gait in one frame, scaled by the command's activity.
struct GaitSwing {
  double activity = 0.0;  // [0, 1]
  double cycle = 0.0;     // rad, the left foot's gait cycle (0 at its touchdown)
  double sway = 0.0;      // m, lateral shift toward the stance foot
  double bob = 0.0;       // m, vertical
  double yaw = 0.0;       // rad, pelvic rotation
  double roll = 0.0;      // rad, pelvic list
  double tilt = 0.0;      // rad, pelvis pitched forward
};

GaitSwing SwingOf(const GaitCommand& c, double phase, double left_offset) {
  GaitSwing swing;
  const double a = c.activity;
  swing.activity = a;
  swing.cycle = 2.0 * kPi * (phase - left_offset);
  const double mid_phase = swing.cycle - 2.0 * kPi * c.place_fraction * c.duty;
  swing.sway = a * c.sway * std::cos(mid_phase);
  swing.bob = a * 0.5 * c.bounce * std::cos(2.0 * mid_phase);
  swing.yaw = -a * c.pelvis_yaw * std::cos(swing.cycle);
  swing.roll = a * c.pelvis_roll * std::sin(swing.cycle);
  swing.tilt = 0.4 * a * c.lean;
  return swing;
}

// The pelvis over `floor` (world x, z) at `heading`, standing `stand_height` high before the
// gait's drop and bob.
void PoseGaitPelvis(const GaitCommand& c, const GaitSwing& swing, const Vector2d& floor,
                    double heading, double stand_height, BodyFrame* frame) {
  const double a = swing.activity;
  frame->pelvis = Vector3d(floor.x(), stand_height - a * c.pelvis_drop + swing.bob, floor.y()) +
                  RotationY(heading) * Vector3d(swing.sway, 0.0, 0.0);
  frame->pelvis_rotation =
      RotationY(heading + swing.yaw) * RotationX(swing.tilt) * RotationZ(swing.roll - c.turn_lean);
}

// Upper body: counter-rotating thorax, level gaze, arms swinging against the legs.
void PoseGaitUpperBody(const BodyGeometry& geometry, const BodyStyle& style, const GaitCommand& c,
                       const GaitSwing& swing, const JointQuaternions& rest, BodyFrame* frame) {
  const double a = swing.activity;
  frame->upper = rest;
  TrunkPose trunk;
  trunk.flex = style.trunk_lean + 0.6 * a * c.lean;
  trunk.bend = swing.roll;
  trunk.twist = -1.5 * swing.yaw;
  SetTrunk(trunk, &frame->upper);
  HeadPose head;
  head.pitch = style.head_pitch - 0.8 * (trunk.flex + swing.tilt);
  head.yaw = 0.5 * swing.yaw;
  SetHead(head, &frame->upper);
  const double arm_phase = std::cos(swing.cycle - 0.3);
  for (int side = 0; side < 2; ++side) {
    const double forward = side == kLeftSide ? -arm_phase : arm_phase;
    const double flexion = 0.05 + a * (c.arm_bias + c.arm_swing * forward - 0.05);
    const double elbow =
        style.elbow_rest + a * (c.elbow + c.elbow_swing * 0.5 * (1.0 + forward) - style.elbow_rest);
    SetArm(geometry, side,
           SwingArm(side, flexion, style.arm_abduction + a * c.arm_abduction, elbow),
           &frame->upper);
  }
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
    const Vector3d ankle(s * 0.5 * style.stance_width, geometry.ankle_height, 0.0);
    start.feet[side] = PlacementUnder(geometry, side, ankle, s * style.toe_out);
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
  // HeadingAngle is the yaw that turns the heading away; the heading (+ = left) is its negative.
  state.heading = -HeadingAngle(last.pelvis_rotation);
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
  const GaitPath g(start, commands, fps);
  std::array<double, 2> offset{};
  offset[lead_side] = 0.0;
  offset[1 - lead_side] = 0.5;
  std::array<std::vector<Stance>, 2> stances;
  for (int side = 0; side < 2; ++side) {
    stances[side] = ScheduleStances(geometry, start, g, side, offset[side]);
  }

  BodyPlan plan(static_cast<size_t>(g.n));
  JointQuaternions rest;
  rest.fill(Eigen::Quaterniond::Identity());
  SetRestUpperBody(geometry, style, &rest);
  for (int i = 0; i < g.n; ++i) {
    const size_t k = static_cast<size_t>(i);
    const GaitCommand& c = g.Command(i);
    BodyFrame& frame = plan[k];
    for (int side = 0; side < 2; ++side) {
      frame.feet[side] = EvaluateFoot(geometry, side, stances[side], &g.heading, i * g.dt);
      frame.knee_yaw[side] = -SideSign(side) * 0.6 * c.toe_out;
    }
    const GaitSwing swing = SwingOf(c, g.phase[k], offset[kLeftSide]);
    PoseGaitPelvis(c, swing, g.path[k], g.heading.values[k], start.pelvis.y(), &frame);
    PoseGaitUpperBody(geometry, style, c, swing, rest, &frame);
  }
  KeepFeetReachable(geometry, &plan);
  return plan;
}

}  // namespace kinema::model::synthesis
