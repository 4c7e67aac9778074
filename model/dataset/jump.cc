// Two-footed jumps: countermovement (crouch, arms back), propulsion (legs extend, heels rise,
// arms swing up), a ballistic flight of the pelvis with the legs tucked, a toe-first landing
// absorbed by the knees, and recovery (or a rebound straight into the next jump).
#include "model/dataset/jump.h"

#include <algorithm>
#include <cmath>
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
  const BodyGeometry& geometry = context.geometry;
  const BodyStyle& style = context.style;
  const JumpTiming timing = TimeJump(p);
  const bool rebound = p.rest <= 1e-3;
  const double stand_height = plan.front().pelvis.y();
  const double reach = std::min(geometry.leg_reach[0], geometry.leg_reach[1]);
  const double ankle_takeoff =
      PlantedFoot(geometry, kLeftSide, FootPlacement{}, 0.0, kTakeoffPitch).ankle.y();
  const double ankle_landing =
      PlantedFoot(geometry, kLeftSide, FootPlacement{}, 0.0, kLandingPitch).ankle.y();

  std::vector<Piece> pieces;
  std::vector<FootSpan> spans;
  std::vector<std::pair<double, double>> yaw_keys, tilt_keys, flex_keys, arm_keys, elbow_keys;
  std::array<FootPlacement, 2> feet = context.start.feet;
  double heading = context.start.heading;
  Vector3d pelvis = plan.front().pelvis;  // standing
  double t = p.lead_in;
  const double cd_scale = p.crouch_depth / 0.22, ld_scale = p.landing_depth / 0.15;
  const double lean = style.trunk_lean;
  yaw_keys.emplace_back(0.0, heading);
  tilt_keys.emplace_back(t, 0.0);
  flex_keys.emplace_back(t, lean);
  arm_keys.emplace_back(t, 0.05);
  elbow_keys.emplace_back(t, style.elbow_rest);
  for (int k = 0; k < p.count; ++k) {
    const Matrix3d turn = RotationY(heading);
    const Vector3d direction = turn * Vector3d(std::sin(p.direction), 0.0, std::cos(p.direction));
    const std::array<FootPlacement, 2> landing = MoveFeet(feet, direction * p.distance, p.turn);
    const double speed = p.distance / (0.5 * timing.push + timing.flight + 0.5 * timing.absorb);
    const Vector3d feet_centre = 0.5 * (feet[0].toe + feet[1].toe);
    const Vector3d landing_centre = 0.5 * (landing[0].toe + landing[1].toe);
    Vector3d offset = pelvis - feet_centre;  // pelvis over the feet, standing
    offset.y() = 0.0;
    const Vector3d stand_after =
        landing_centre + RotationY(p.turn) * offset + Vector3d(0.0, stand_height, 0.0);

    const bool from_absorb = k > 0 && rebound;
    const double crouch_time = from_absorb ? timing.rebound_crouch : timing.crouch;
    // Countermovement.
    Piece crouch;
    crouch.t0 = t;
    crouch.t1 = t + crouch_time;
    crouch.p0 = pelvis;
    crouch.p1 = feet_centre + offset + turn * Vector3d(0.0, 0.0, -0.06 * cd_scale);
    crouch.p1.y() = stand_height - p.crouch_depth;
    pieces.push_back(crouch);
    spans.push_back({FootSpan::kPlanted, t, crouch.t1, feet, feet, heading, heading, -1});
    // Propulsion.
    Piece push;
    push.t0 = crouch.t1;
    push.t1 = push.t0 + timing.push;
    push.p0 = crouch.p1;
    push.p1 = feet_centre + offset + direction * (0.5 * speed * timing.push);
    // Heights where the legs reach the feet: straight on the toes at take-off, slightly bent
    // at the toe-first touchdown.
    const auto horizontal_gap = [&](const Vector3d& at, const std::array<FootPlacement, 2>& on,
                                    double pitch) {
      const Vector3d ankle = 0.5 * (PlantedFoot(geometry, 0, on[0], on[0].yaw, pitch).ankle +
                                    PlantedFoot(geometry, 1, on[1], on[1].yaw, pitch).ankle);
      return std::hypot(at.x() - ankle.x(), at.z() - ankle.z());
    };
    const auto height_for = [&](double ankle_y, double fraction, double gap) {
      const double leg = fraction * reach;
      return ankle_y + std::sqrt(std::max(leg * leg - gap * gap, 0.1)) - geometry.hip_height;
    };
    const double takeoff_height =
        height_for(ankle_takeoff, 0.985, horizontal_gap(push.p1, feet, kTakeoffPitch));
    push.p1.y() = takeoff_height;
    const Vector3d touchdown = push.p1 + direction * (speed * timing.flight);
    const double landing_height =
        height_for(ankle_landing, 0.95, horizontal_gap(touchdown, landing, kLandingPitch));
    const double v_up =
        (landing_height - takeoff_height) / timing.flight + 0.5 * kGravity * timing.flight;
    push.v1 = direction * speed + Vector3d(0.0, v_up, 0.0);
    pieces.push_back(push);
    spans.push_back({FootSpan::kPush, push.t0, push.t1, feet, feet, heading, heading, -1});
    // Flight.
    Piece flight;
    flight.t0 = push.t1;
    flight.t1 = flight.t0 + timing.flight;
    flight.p0 = push.p1;
    flight.v0 = push.v1;
    flight.ballistic = true;
    flight.p1 = Evaluate(flight, flight.t1);
    flight.v1 = flight.v0 - Vector3d(0.0, kGravity * timing.flight, 0.0);
    pieces.push_back(flight);
    spans.push_back({FootSpan::kFlight, flight.t0, flight.t1, feet, landing, heading,
                     heading + p.turn, static_cast<int>(pieces.size()) - 1});
    // Landing.
    Piece absorb;
    absorb.t0 = flight.t1;
    absorb.t1 = absorb.t0 + timing.absorb;
    absorb.p0 = flight.p1;
    absorb.v0 = flight.v1;
    absorb.p1 = stand_after + RotationY(heading + p.turn) * Vector3d(0.0, 0.0, -0.05 * ld_scale);
    absorb.p1.y() = stand_height - p.landing_depth;
    pieces.push_back(absorb);
    const double roll = std::min(0.12, 0.6 * timing.absorb);
    spans.push_back({FootSpan::kLanding, absorb.t0, absorb.t0 + roll, landing, landing,
                     heading + p.turn, heading + p.turn, -1});

    // Heading, trunk and arms.
    yaw_keys.emplace_back(push.t0, heading);
    yaw_keys.emplace_back(flight.t1, heading + p.turn);
    tilt_keys.emplace_back(crouch.t1, 0.35 * cd_scale);
    tilt_keys.emplace_back(push.t1, 0.0);
    tilt_keys.emplace_back(absorb.t1, 0.3 * ld_scale);
    flex_keys.emplace_back(crouch.t1, lean + 0.4 * cd_scale);
    flex_keys.emplace_back(push.t1, lean - 0.05);
    flex_keys.emplace_back(flight.t0 + 0.5 * timing.flight, lean + 0.05);
    flex_keys.emplace_back(absorb.t1, lean + 0.3 * ld_scale);
    // Arms: back during the countermovement, swinging forward and up through take-off (the
    // swing peaks in the flight), forward for the landing.
    arm_keys.emplace_back(crouch.t1 - 0.1 * crouch_time, -0.7 * p.arm_swing);
    arm_keys.emplace_back(push.t1, 1.1 * p.arm_swing);
    arm_keys.emplace_back(flight.t0 + 0.35 * timing.flight, 1.45 * p.arm_swing);
    arm_keys.emplace_back(absorb.t0, 0.8 * p.arm_swing);
    arm_keys.emplace_back(absorb.t1, 0.6 * p.arm_swing);
    elbow_keys.emplace_back(crouch.t1, 0.25);
    elbow_keys.emplace_back(push.t1, 0.2);
    elbow_keys.emplace_back(absorb.t0, 0.45);
    elbow_keys.emplace_back(absorb.t1, 0.5);

    t = absorb.t1;
    pelvis = absorb.p1;
    feet = landing;
    heading += p.turn;
    const bool last = k + 1 == p.count;
    if (last || !rebound) {
      Piece recover;
      recover.t0 = t;
      recover.t1 = t + timing.recover;
      recover.p0 = pelvis;
      recover.p1 = stand_after;
      pieces.push_back(recover);
      t = recover.t1;
      pelvis = recover.p1;
      tilt_keys.emplace_back(t, 0.0);
      flex_keys.emplace_back(t, lean);
      arm_keys.emplace_back(t, 0.05);
      elbow_keys.emplace_back(t, style.elbow_rest);
      if (!last) t += p.rest;
    }
  }
  const KeyTrack yaw(yaw_keys), tilt(tilt_keys), flex(flex_keys), arm(arm_keys), elbow(elbow_keys);

  const auto pelvis_at = [&](double time) -> Vector3d {
    if (time <= pieces.front().t0) return pieces.front().p0;
    for (const Piece& piece : pieces) {
      if (time <= piece.t1) return Evaluate(piece, std::max(time, piece.t0));
    }
    return pieces.back().p1;
  };
  const auto feet_at = [&](double time, int side) -> FootTarget {
    FootTarget target;
    const FootSpan* span = nullptr;
    for (const FootSpan& s : spans) {
      if (time >= s.t0 && time < s.t1) span = &s;
    }
    if (span == nullptr) {
      // Planted flat where the last span left the foot.
      std::array<FootPlacement, 2> placed = context.start.feet;
      for (const FootSpan& s : spans) {
        if (s.t1 <= time) placed = s.to;
      }
      target.pose = PlantedFoot(geometry, side, placed[side], placed[side].yaw, 0.0);
      target.contact = FootContact::kFlat;
      return target;
    }
    const double s = Clamp01((time - span->t0) / (span->t1 - span->t0));
    switch (span->kind) {
      case FootSpan::kPlanted:
        target.pose = PlantedFoot(geometry, side, span->from[side], span->from[side].yaw, 0.0);
        target.contact = FootContact::kFlat;
        break;
      case FootSpan::kPush: {
        const double pitch = kTakeoffPitch * s * s;
        target.pose = PlantedFoot(geometry, side, span->from[side], span->from[side].yaw, pitch);
        target.contact = ContactForPitch(pitch);
        break;
      }
      case FootSpan::kLanding: {
        const double pitch = kLandingPitch * (1.0 - s) * (1.0 - s);
        target.pose = PlantedFoot(geometry, side, span->to[side], span->to[side].yaw, pitch);
        target.contact = ContactForPitch(pitch);
        break;
      }
      case FootSpan::kFlight: {
        const Piece& piece = pieces[static_cast<size_t>(span->piece)];
        const FootPose start =
            PlantedFoot(geometry, side, span->from[side], span->from[side].yaw, kTakeoffPitch);
        const FootPose end =
            PlantedFoot(geometry, side, span->to[side], span->to[side].yaw, kLandingPitch);
        const Matrix3d h0 = RotationY(span->heading_from), h1 = RotationY(span->heading_to);
        const Vector3d rel0 = h0.transpose() * (start.ankle - piece.p0);
        const Vector3d rel1 = h1.transpose() * (end.ankle - piece.p1);
        // The feet reach down and forward to meet the floor: at touchdown they move at 60 % of
        // the pelvis velocity.
        const Vector3d slope1 = -0.4 * (h1.transpose() * piece.v1) * (piece.t1 - piece.t0);
        // The legs stay nearly extended in the air (the feet rise about as much as the pelvis).
        const double tuck = 0.02 + 0.1 * p.height;
        Vector3d rel;
        for (int c = 0; c < 3; ++c) rel[c] = Hermite(rel0[c], 0.0, rel1[c], slope1[c], s);
        rel.y() += tuck * Bump(s, 0.45);
        rel.z() -= 0.4 * tuck * Bump(s, 0.45);
        const double heading_now =
            span->heading_from + (span->heading_to - span->heading_from) * SmoothStep(0.0, 1.0, s);
        target.pose.ankle = pelvis_at(time) + RotationY(heading_now) * rel;
        const double yaw0 = span->from[side].yaw, yaw1 = span->to[side].yaw;
        const double pitch = Hermite(kTakeoffPitch, 0.0, kLandingPitch, 0.0, s) - 0.25 * Bump(s);
        target.pose.yaw = yaw0 + (yaw1 - yaw0) * SmoothStep(0.0, 1.0, s);
        target.pose.rotation = RotationY(target.pose.yaw) * RotX(pitch);
        KeepAboveFloor(geometry, side, &target.pose);
        target.contact = FootContact::kNone;
        break;
      }
    }
    return target;
  };

  for (int i = 0; i < frames; ++i) {
    const double time = i / context.fps;
    BodyFrame& f = plan[static_cast<size_t>(i)];
    f.pelvis = pelvis_at(time);
    const double pelvis_yaw = yaw(time);
    f.pelvis_rotation = RotationY(pelvis_yaw) * RotX(tilt(time));
    for (int side = 0; side < 2; ++side) {
      f.feet[side] = feet_at(time, side);
      f.knee_yaw[side] = -0.6 * SideSign(side) * style.toe_out;
    }
    TrunkPose trunk;
    trunk.flex = flex(time);
    SetTrunk(trunk, &f.upper);
    HeadPose head;
    head.pitch = style.head_pitch - 0.85 * (trunk.flex + tilt(time));
    SetHead(head, &f.upper);
    for (int side = 0; side < 2; ++side) {
      SetArm(geometry, side, SwingArm(side, arm(time), style.arm_abduction, elbow(time)), &f.upper);
    }
  }
  KeepFeetReachable(geometry, &plan);
  return plan;
}

}  // namespace kinema::model::synthesis
