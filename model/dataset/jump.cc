// Two-footed jumps: countermovement (crouch, arms back), propulsion (legs extend, heels rise,
// arms swing up), a ballistic flight of the pelvis with the legs tucked, a toe-first landing
// absorbed by the knees, and recovery (or a rebound straight into the next jump).
#include "model/dataset/jump.h"

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include "model/dataset/curves.h"
#include "model/dataset/upper_body.h"
#include "model/motion/rotation.h"

namespace kinema::model::synthesis {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

constexpr double kTakeoffPitch = 0.75;  // rad, on the toes at take-off
constexpr double kLandingPitch = 0.45;  // rad, toes first at touchdown

// A piece of the pelvis path: a cubic Hermite between two states, or a ballistic arc.
struct Piece {
  double t0 = 0.0, t1 = 0.0;
  Vector3d p0 = Vector3d::Zero(), v0 = Vector3d::Zero();
  Vector3d p1 = Vector3d::Zero(), v1 = Vector3d::Zero();
  bool ballistic = false;
};

Vector3d Evaluate(const Piece& piece, double t) {
  if (piece.ballistic) {
    const double tau = t - piece.t0;
    return piece.p0 + piece.v0 * tau - Vector3d(0.0, 0.5 * kGravity * tau * tau, 0.0);
  }
  const double h = piece.t1 - piece.t0;
  const double s = Clamp01((t - piece.t0) / h);
  Vector3d p;
  for (int c = 0; c < 3; ++c) {
    p[c] = Hermite(piece.p0[c], piece.v0[c] * h, piece.p1[c], piece.v1[c] * h, s);
  }
  return p;
}

// What happens to the feet in one time span.
struct FootSpan {
  enum Kind { kPlanted, kPush, kFlight, kLanding } kind = kPlanted;
  double t0 = 0.0, t1 = 0.0;
  std::array<FootPlacement, 2> from, to;  // placements before / after (flight, landing)
  double heading_from = 0.0, heading_to = 0.0;
  int piece = -1;  // the flight's pelvis piece
};

std::array<FootPlacement, 2> MoveFeet(const std::array<FootPlacement, 2>& feet,
                                      const Vector3d& translation, double turn) {
  const Vector3d centre = 0.5 * (feet[0].toe + feet[1].toe);
  std::array<FootPlacement, 2> out;
  for (int side = 0; side < 2; ++side) {
    out[side].toe = centre + translation + RotationY(turn) * (feet[side].toe - centre);
    out[side].toe.y() = 0.0;
    out[side].yaw = feet[side].yaw + turn;
  }
  return out;
}

using Keys = std::vector<std::pair<double, double>>;

// The whole jump sequence before it is sampled: the pelvis path, what the feet do when, and the
// keyframes of the heading, the pelvis tilt, the trunk flexion, the shoulder flexion and the
// elbows (rad).
struct JumpSchedule {
  std::vector<Piece> pieces;
  std::vector<FootSpan> spans;
  Keys yaw, tilt, flex, arm, elbow;
};

// What every jump of a sequence shares.
struct JumpSetup {
  const BodyGeometry& geometry;
  const JumpParams& p;
  JumpTiming timing;
  bool rebound = false;        // each landing crouches straight into the next jump
  double stand_height = 0.0;   // pelvis standing, m
  double reach = 0.0;          // the shorter leg's reach, m
  double ankle_takeoff = 0.0;  // ankle height on the toes at take-off, m
  double ankle_landing = 0.0;  // ankle height at the toe-first touchdown, m
  double crouch_scale = 0.0;   // crouch depth relative to a typical 0.22 m
  double landing_scale = 0.0;  // landing depth relative to a typical 0.15 m
  double lean = 0.0;           // rad, the style's trunk lean
  double elbow_rest = 0.0;     // rad, the style's
};

JumpSetup MakeJumpSetup(const SegmentContext& context, const JumpParams& p,
                        const BodyFrame& standing) {
  const BodyGeometry& geometry = context.geometry;
  JumpSetup setup{geometry, p, TimeJump(p)};
  setup.rebound = p.rest <= 1e-3;
  setup.stand_height = standing.pelvis.y();
  setup.reach = std::min(geometry.leg_reach[0], geometry.leg_reach[1]);
  setup.ankle_takeoff =
      PlantedFoot(geometry, kLeftSide, FootPlacement{}, 0.0, kTakeoffPitch).ankle.y();
  setup.ankle_landing =
      PlantedFoot(geometry, kLeftSide, FootPlacement{}, 0.0, kLandingPitch).ankle.y();
  setup.crouch_scale = p.crouch_depth / 0.22;
  setup.landing_scale = p.landing_depth / 0.15;
  setup.lean = context.style.trunk_lean;
  setup.elbow_rest = context.style.elbow_rest;
  return setup;
}

// Where the sequence stands before a jump.
struct JumpCursor {
  std::array<FootPlacement, 2> feet;
  double heading = 0.0;                // rad
  Vector3d pelvis = Vector3d::Zero();  // m, world
  double t = 0.0;                      // s
};

// Where one jump goes.
struct JumpAim {
  Matrix3d turn;                         // the heading before the jump
  Vector3d direction;                    // unit, world, horizontal
  std::array<FootPlacement, 2> landing;  // where the feet land
  double speed = 0.0;                    // m/s, horizontal, from the push to the landing
  Vector3d feet_centre;                  // between the toes before the jump, m
  Vector3d offset;                       // pelvis from feet_centre, horizontal, m
  Vector3d stand_after;                  // the pelvis standing after the landing, m
};

JumpAim AimJump(const JumpSetup& setup, const JumpCursor& at) {
  const JumpParams& p = setup.p;
  const JumpTiming& timing = setup.timing;
  JumpAim aim;
  aim.turn = RotationY(at.heading);
  aim.direction = aim.turn * Vector3d(std::sin(p.direction), 0.0, std::cos(p.direction));
  aim.landing = MoveFeet(at.feet, aim.direction * p.distance, p.turn);
  aim.speed = p.distance / (0.5 * timing.push + timing.flight + 0.5 * timing.absorb);
  aim.feet_centre = 0.5 * (at.feet[0].toe + at.feet[1].toe);
  const Vector3d landing_centre = 0.5 * (aim.landing[0].toe + aim.landing[1].toe);
  aim.offset = at.pelvis - aim.feet_centre;  // pelvis over the feet, standing
  aim.offset.y() = 0.0;
  aim.stand_after =
      landing_centre + RotationY(p.turn) * aim.offset + Vector3d(0.0, setup.stand_height, 0.0);
  return aim;
}

// The horizontal distance from `at` to the middle of the ankles of both feet planted on `on`
// and rolled by `pitch`, m.
double GapToAnkles(const BodyGeometry& geometry, const Vector3d& at,
                   const std::array<FootPlacement, 2>& on, double pitch) {
  const Vector3d ankle = 0.5 * (PlantedFoot(geometry, 0, on[0], on[0].yaw, pitch).ankle +
                                PlantedFoot(geometry, 1, on[1], on[1].yaw, pitch).ankle);
  return std::hypot(at.x() - ankle.x(), at.z() - ankle.z());
}

// The pelvis height at which legs of `fraction` of the reach span `gap` (m, horizontal) down to
// ankles at height `ankle_y`, m.
double HeightForReach(const JumpSetup& setup, double ankle_y, double fraction, double gap) {
  const double leg = fraction * setup.reach;
  return ankle_y + std::sqrt(std::max(leg * leg - gap * gap, 0.1)) - setup.geometry.hip_height;
}

// The countermovement: down and back over the feet.
Piece Countermovement(const JumpSetup& setup, const JumpCursor& at, const JumpAim& aim,
                      double crouch_time) {
  Piece crouch;
  crouch.t0 = at.t;
  crouch.t1 = at.t + crouch_time;
  crouch.p0 = at.pelvis;
  crouch.p1 =
      aim.feet_centre + aim.offset + aim.turn * Vector3d(0.0, 0.0, -0.06 * setup.crouch_scale);
  crouch.p1.y() = setup.stand_height - setup.p.crouch_depth;
  return crouch;
}

// The propulsion: up to the take-off with the velocity that lands the flight where the legs reach
// the landing placements.
Piece Propulsion(const JumpSetup& setup, const JumpAim& aim, const Piece& crouch,
                 const std::array<FootPlacement, 2>& feet) {
  const JumpTiming& timing = setup.timing;
  Piece push;
  push.t0 = crouch.t1;
  push.t1 = push.t0 + timing.push;
  push.p0 = crouch.p1;
  push.p1 = aim.feet_centre + aim.offset + aim.direction * (0.5 * aim.speed * timing.push);
  // Heights where the legs reach the feet: straight on the toes at take-off, slightly bent
  // at the toe-first touchdown.
  const double takeoff_height = HeightForReach(
      setup, setup.ankle_takeoff, 0.985, GapToAnkles(setup.geometry, push.p1, feet, kTakeoffPitch));
  push.p1.y() = takeoff_height;
  const Vector3d touchdown = push.p1 + aim.direction * (aim.speed * timing.flight);
  const double landing_height =
      HeightForReach(setup, setup.ankle_landing, 0.95,
                     GapToAnkles(setup.geometry, touchdown, aim.landing, kLandingPitch));
  const double v_up =
      (landing_height - takeoff_height) / timing.flight + 0.5 * kGravity * timing.flight;
  push.v1 = aim.direction * aim.speed + Vector3d(0.0, v_up, 0.0);
  return push;
}

// The ballistic flight from the take-off.
Piece Flight(const JumpSetup& setup, const Piece& push) {
  Piece flight;
  flight.t0 = push.t1;
  flight.t1 = flight.t0 + setup.timing.flight;
  flight.p0 = push.p1;
  flight.v0 = push.v1;
  flight.ballistic = true;
  flight.p1 = Evaluate(flight, flight.t1);
  flight.v1 = flight.v0 - Vector3d(0.0, kGravity * setup.timing.flight, 0.0);
  return flight;
}

// The landing, from the touchdown down to the lowest point of the absorption.
Piece Absorption(const JumpSetup& setup, const JumpCursor& at, const JumpAim& aim,
                 const Piece& flight) {
  const JumpParams& p = setup.p;
  Piece absorb;
  absorb.t0 = flight.t1;
  absorb.t1 = absorb.t0 + setup.timing.absorb;
  absorb.p0 = flight.p1;
  absorb.v0 = flight.v1;
  absorb.p1 = aim.stand_after +
              RotationY(at.heading + p.turn) * Vector3d(0.0, 0.0, -0.05 * setup.landing_scale);
  absorb.p1.y() = setup.stand_height - p.landing_depth;
  return absorb;
}

// The four phases of one jump.
struct JumpPhases {
  Piece crouch, push, flight, absorb;
};

// Appends the pelvis pieces of the phases and what the feet do in each.
void AddPhases(const JumpSetup& setup, const JumpCursor& at, const JumpAim& aim,
               const JumpPhases& phases, JumpSchedule* out) {
  const double heading = at.heading, landed = at.heading + setup.p.turn;
  const auto& feet = at.feet;
  out->pieces.push_back(phases.crouch);
  out->spans.push_back(
      {FootSpan::kPlanted, phases.crouch.t0, phases.crouch.t1, feet, feet, heading, heading, -1});
  out->pieces.push_back(phases.push);
  out->spans.push_back(
      {FootSpan::kPush, phases.push.t0, phases.push.t1, feet, feet, heading, heading, -1});
  out->pieces.push_back(phases.flight);
  out->spans.push_back({FootSpan::kFlight, phases.flight.t0, phases.flight.t1, feet, aim.landing,
                        heading, landed, static_cast<int>(out->pieces.size()) - 1});
  out->pieces.push_back(phases.absorb);
  const double roll = std::min(0.12, 0.6 * setup.timing.absorb);
  out->spans.push_back({FootSpan::kLanding, phases.absorb.t0, phases.absorb.t0 + roll, aim.landing,
                        aim.landing, landed, landed, -1});
}

// Appends the heading, trunk and arm keyframes of one jump.
void AddPhaseKeys(const JumpSetup& setup, const JumpCursor& at, const JumpPhases& phases,
                  double crouch_time, JumpSchedule* out) {
  const JumpParams& p = setup.p;
  const double cd_scale = setup.crouch_scale, ld_scale = setup.landing_scale;
  const double lean = setup.lean;
  const double flight_time = setup.timing.flight;
  const Piece &crouch = phases.crouch, &push = phases.push, &flight = phases.flight,
              &absorb = phases.absorb;
  out->yaw.emplace_back(push.t0, at.heading);
  out->yaw.emplace_back(flight.t1, at.heading + p.turn);
  out->tilt.emplace_back(crouch.t1, 0.35 * cd_scale);
  out->tilt.emplace_back(push.t1, 0.0);
  out->tilt.emplace_back(absorb.t1, 0.3 * ld_scale);
  out->flex.emplace_back(crouch.t1, lean + 0.4 * cd_scale);
  out->flex.emplace_back(push.t1, lean - 0.05);
  out->flex.emplace_back(flight.t0 + 0.5 * flight_time, lean + 0.05);
  out->flex.emplace_back(absorb.t1, lean + 0.3 * ld_scale);
  // Arms: back during the countermovement, swinging forward and up through take-off (the
  // swing peaks in the flight), forward for the landing.
  out->arm.emplace_back(crouch.t1 - 0.1 * crouch_time, -0.7 * p.arm_swing);
  out->arm.emplace_back(push.t1, 1.1 * p.arm_swing);
  out->arm.emplace_back(flight.t0 + 0.35 * flight_time, 1.45 * p.arm_swing);
  out->arm.emplace_back(absorb.t0, 0.8 * p.arm_swing);
  out->arm.emplace_back(absorb.t1, 0.6 * p.arm_swing);
  out->elbow.emplace_back(crouch.t1, 0.25);
  out->elbow.emplace_back(push.t1, 0.2);
  out->elbow.emplace_back(absorb.t0, 0.45);
  out->elbow.emplace_back(absorb.t1, 0.5);
}

// Keyframes of standing relaxed at time t: pelvis level, the style's lean and rest arms.
void AddStandingKeys(const JumpSetup& setup, double t, JumpSchedule* out) {
  out->tilt.emplace_back(t, 0.0);
  out->flex.emplace_back(t, setup.lean);
  out->arm.emplace_back(t, 0.05);
  out->elbow.emplace_back(t, setup.elbow_rest);
}

// Back to standing after a landing, then the rest before the next jump (none after the last).
void AddRecovery(const JumpSetup& setup, const JumpAim& aim, bool last, JumpCursor* at,
                 JumpSchedule* out) {
  Piece recover;
  recover.t0 = at->t;
  recover.t1 = at->t + setup.timing.recover;
  recover.p0 = at->pelvis;
  recover.p1 = aim.stand_after;
  out->pieces.push_back(recover);
  at->t = recover.t1;
  at->pelvis = recover.p1;
  AddStandingKeys(setup, at->t, out);
  if (!last) at->t += setup.p.rest;
}

// Appends jump k of the sequence and moves the cursor to where it leaves the body.
void AddJump(const JumpSetup& setup, int k, JumpCursor* at, JumpSchedule* out) {
  const JumpParams& p = setup.p;
  const JumpAim aim = AimJump(setup, *at);
  const bool from_absorb = k > 0 && setup.rebound;
  const double crouch_time = from_absorb ? setup.timing.rebound_crouch : setup.timing.crouch;
  JumpPhases phases;
  phases.crouch = Countermovement(setup, *at, aim, crouch_time);
  phases.push = Propulsion(setup, aim, phases.crouch, at->feet);
  phases.flight = Flight(setup, phases.push);
  phases.absorb = Absorption(setup, *at, aim, phases.flight);
  AddPhases(setup, *at, aim, phases, out);
  AddPhaseKeys(setup, *at, phases, crouch_time, out);

  at->t = phases.absorb.t1;
  at->pelvis = phases.absorb.p1;
  at->feet = aim.landing;
  at->heading += p.turn;
  const bool last = k + 1 == p.count;
  if (last || !setup.rebound) AddRecovery(setup, aim, last, at, out);
}

JumpSchedule ScheduleJumps(const JumpSetup& setup, const StartState& start,
                           const Vector3d& standing_pelvis) {
  JumpSchedule schedule;
  JumpCursor at{start.feet, start.heading, standing_pelvis, setup.p.lead_in};
  schedule.yaw.emplace_back(0.0, at.heading);
  AddStandingKeys(setup, at.t, &schedule);
  for (int k = 0; k < setup.p.count; ++k) AddJump(setup, k, &at, &schedule);
  return schedule;
}

Vector3d PelvisAt(const std::vector<Piece>& pieces, double time) {
  if (time <= pieces.front().t0) return pieces.front().p0;
  for (const Piece& piece : pieces) {
    if (time <= piece.t1) return Evaluate(piece, std::max(time, piece.t0));
  }
  return pieces.back().p1;
}

// A foot planted on `placement`, rolled by `pitch`.
FootTarget PlantedTarget(const BodyGeometry& geometry, int side, const FootPlacement& placement,
                         double pitch) {
  FootTarget target;
  target.pose = PlantedFoot(geometry, side, placement, placement.yaw, pitch);
  target.contact = ContactForPitch(pitch);
  return target;
}

// A foot in the air at fraction `s` of the flight `span`: from the take-off pose to the landing
// pose relative to the pelvis and its heading, the legs slightly tucked.
FootTarget FlightTarget(const JumpSetup& setup, const std::vector<Piece>& pieces,
                        const FootSpan& span, int side, double time, double s) {
  const BodyGeometry& geometry = setup.geometry;
  const Piece& piece = pieces[static_cast<size_t>(span.piece)];
  const FootPose start =
      PlantedFoot(geometry, side, span.from[side], span.from[side].yaw, kTakeoffPitch);
  const FootPose end = PlantedFoot(geometry, side, span.to[side], span.to[side].yaw, kLandingPitch);
  const Matrix3d h0 = RotationY(span.heading_from), h1 = RotationY(span.heading_to);
  const Vector3d rel0 = h0.transpose() * (start.ankle - piece.p0);
  const Vector3d rel1 = h1.transpose() * (end.ankle - piece.p1);
  // The feet reach down and forward to meet the floor: at touchdown they move at 60 % of
  // the pelvis velocity.
  const Vector3d slope1 = -0.4 * (h1.transpose() * piece.v1) * (piece.t1 - piece.t0);
  // The legs stay nearly extended in the air (the feet rise about as much as the pelvis).
  const double tuck = 0.02 + 0.1 * setup.p.height;
  Vector3d rel;
  for (int c = 0; c < 3; ++c) rel[c] = Hermite(rel0[c], 0.0, rel1[c], slope1[c], s);
  rel.y() += tuck * Bump(s, 0.45);
  rel.z() -= 0.4 * tuck * Bump(s, 0.45);
  const double heading_now =
      span.heading_from + (span.heading_to - span.heading_from) * SmoothStep(0.0, 1.0, s);
  FootTarget target;
  target.pose.ankle = PelvisAt(pieces, time) + RotationY(heading_now) * rel;
  const double yaw0 = span.from[side].yaw, yaw1 = span.to[side].yaw;
  const double pitch = Hermite(kTakeoffPitch, 0.0, kLandingPitch, 0.0, s) - 0.25 * Bump(s);
  target.pose.yaw = yaw0 + (yaw1 - yaw0) * SmoothStep(0.0, 1.0, s);
  target.pose.rotation = RotationY(target.pose.yaw) * RotationX(pitch);
  KeepAboveFloor(geometry, side, &target.pose);
  target.contact = FootContact::kNone;
  return target;
}

// The foot `side` at `time`: in the span that holds it, or planted flat where the last span
// left it.
FootTarget JumpFootAt(const JumpSetup& setup, const StartState& start, const JumpSchedule& schedule,
                      double time, int side) {
  const BodyGeometry& geometry = setup.geometry;
  const FootSpan* span = nullptr;
  for (const FootSpan& s : schedule.spans) {
    if (time >= s.t0 && time < s.t1) span = &s;
  }
  if (span == nullptr) {
    std::array<FootPlacement, 2> placed = start.feet;
    for (const FootSpan& s : schedule.spans) {
      if (s.t1 <= time) placed = s.to;
    }
    return PlantedTarget(geometry, side, placed[side], 0.0);
  }
  const double s = Clamp01((time - span->t0) / (span->t1 - span->t0));
  switch (span->kind) {
    case FootSpan::kPlanted:
      return PlantedTarget(geometry, side, span->from[side], 0.0);
    case FootSpan::kPush:
      return PlantedTarget(geometry, side, span->from[side], kTakeoffPitch * s * s);
    case FootSpan::kLanding:
      return PlantedTarget(geometry, side, span->to[side], kLandingPitch * (1.0 - s) * (1.0 - s));
    case FootSpan::kFlight:
      return FlightTarget(setup, schedule.pieces, *span, side, time, s);
  }
  return {};
}

// The keyframe tracks of a schedule.
struct JumpTracks {
  explicit JumpTracks(const JumpSchedule& schedule)
      : yaw(schedule.yaw),
        tilt(schedule.tilt),
        flex(schedule.flex),
        arm(schedule.arm),
        elbow(schedule.elbow) {}
  KeyTrack yaw, tilt, flex, arm, elbow;
};

// One frame at `time`: the pelvis on its path, the feet, the trunk and head, the swinging arms.
void PoseJumpFrame(const SegmentContext& context, const JumpSetup& setup,
                   const JumpSchedule& schedule, const JumpTracks& tracks, double time,
                   BodyFrame* f) {
  const BodyStyle& style = context.style;
  f->pelvis = PelvisAt(schedule.pieces, time);
  const double pelvis_yaw = tracks.yaw(time);
  f->pelvis_rotation = RotationY(pelvis_yaw) * RotationX(tracks.tilt(time));
  for (int side = 0; side < 2; ++side) {
    f->feet[side] = JumpFootAt(setup, context.start, schedule, time, side);
    f->knee_yaw[side] = -0.6 * SideSign(side) * style.toe_out;
  }
  TrunkPose trunk;
  trunk.flex = tracks.flex(time);
  SetTrunk(trunk, &f->upper);
  HeadPose head;
  head.pitch = style.head_pitch - 0.85 * (trunk.flex + tracks.tilt(time));
  SetHead(head, &f->upper);
  for (int side = 0; side < 2; ++side) {
    SetArm(setup.geometry, side,
           SwingArm(side, tracks.arm(time), style.arm_abduction, tracks.elbow(time)), &f->upper);
  }
}

}  // namespace

JumpTiming TimeJump(const JumpParams& p) {
  JumpTiming timing;
  const double tempo = std::max(p.tempo, 0.3);
  timing.crouch = (0.32 + 0.7 * p.crouch_depth) / tempo;
  timing.rebound_crouch = 0.55 * timing.crouch;
  timing.push = 0.24;
  timing.flight = 2.0 * std::sqrt(2.0 * std::max(p.height, 0.01) / kGravity);
  timing.absorb = (0.16 + 0.5 * p.landing_depth) / tempo;
  timing.recover = 0.45 / tempo;
  const bool rebound = p.rest <= 1e-3;
  double total = p.lead_in;
  for (int k = 0; k < p.count; ++k) {
    total += (k > 0 && rebound ? timing.rebound_crouch : timing.crouch) + timing.push +
             timing.flight + timing.absorb;
    if (k + 1 < p.count && !rebound) total += timing.recover + p.rest;
  }
  timing.total = total + timing.recover + 0.2;
  return timing;
}

BodyPlan GenerateJump(const SegmentContext& context, const JumpParams& p, int frames) {
  BodyPlan plan = StandingPlan(context, frames);
  const JumpSetup setup = MakeJumpSetup(context, p, plan.front());
  const JumpSchedule schedule = ScheduleJumps(setup, context.start, plan.front().pelvis);
  const JumpTracks tracks(schedule);
  for (int i = 0; i < frames; ++i) {
    PoseJumpFrame(context, setup, schedule, tracks, i / context.fps, &plan[static_cast<size_t>(i)]);
  }
  KeepFeetReachable(context.geometry, &plan);
  return plan;
}

}  // namespace kinema::model::synthesis
