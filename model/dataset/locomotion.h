// Phase-based gait: walking, jogging, running, side-stepping gaits, turning in place and
// spinning, all from one engine driven by a per-frame command.
//
// The engine integrates the command into a root path (position, heading) and a gait phase. Each
// foot is in stance while its phase is in [n, n + duty): it lands where the root path will be
// `place_fraction` of the way through that stance (plus half the step width to its side), stays
// exactly there (rolling heel -> flat -> toe, or pivoting on the ball for spins), and swings to
// the next placement along a C1 arc. The pelvis follows the path with the classic determinants of
// gait (vertical bob, lateral sway, pelvic rotation and list), the thorax counter-rotates and the
// arms swing against the legs. Steps that would move a foot by less than 1.5 cm and 2 deg are
// dropped, so a gait whose command comes to rest ends standing still.
#pragma once

#include <Eigen/Core>
#include <array>
#include <vector>

#include "model/dataset/body_plan.h"
#include "model/dataset/families.h"

namespace kinema::model::synthesis {

// Where a segment starts: both feet planted flat, the pelvis, the heading.
struct StartState {
  std::array<FootPlacement, 2> feet;
  Eigen::Vector3d pelvis = Eigen::Vector3d::Zero();  // world, m
  double heading = 0.0;                              // rad, + = left
};

// Standing at the origin facing +Z with the style's stance.
StartState StandingStart(const BodyGeometry& geometry, const BodyStyle& style);
// The pelvis height of a relaxed stance (knees at style.knee_rest) over the given feet, with the
// pelvis at `pelvis_xz` (x, z) turned to `heading`, m.
double StandingPelvisHeight(const BodyGeometry& geometry, const BodyStyle& style,
                            const std::array<FootPlacement, 2>& feet,
                            const Eigen::Vector2d& pelvis_xz, double heading);
// The state a plan ends in (its last frame; the feet should be planted flat).
StartState EndState(const BodyGeometry& geometry, const BodyPlan& plan);

// One frame of gait command. Linear blends of two commands are valid commands.
struct GaitCommand {
  Eigen::Vector2d velocity = Eigen::Vector2d::Zero();  // m/s, heading frame: x left, y forward
  double yaw_rate = 0.0;                               // rad/s, + = left
  double cadence = 1.8;                                // steps/s, > 0
  double duty = 0.62;                                  // stance fraction of a gait cycle, per foot
  double step_width = 0.12;                            // m, lateral distance between the feet lines
  double toe_out = 0.1;                                // rad, outward yaw of each foot
  double place_fraction = 0.4;  // where in its stance the pelvis passes over the foot
  double swing_height = 0.06;   // m, extra ankle lift at the peak of the swing
  double swing_peak = 0.45;     // [0.3, 0.7], where in the swing the lift peaks
  double land_pitch = -0.2;     // rad, foot pitch at touchdown (- heel first, + toe first)
  double lift_pitch = 0.6;      // rad, foot pitch at lift-off (+ on the toes, - on the heel)
  double stance_pitch = 0.0;    // rad, pitch held through stance (spins: on the balls)
  double heel_rise = 0.55;      // fraction of stance at which the roll toward lift-off begins
  double pivot = 0.0;           // [0, 1], how much a planted foot turns with the pelvis
  double swing_follow = 0.3;    // [0, 1], how much a swinging foot's orientation follows its shank
  double pelvis_drop = 0.02;    // m, mean pelvis lowering below standing
  double bounce = 0.04;         // m, peak-to-peak pelvis bob; > 0 highest at mid-stance, < 0 lowest
  double sway = 0.02;           // m, lateral pelvis shift toward the stance foot
  double pelvis_yaw = 0.06;     // rad, pelvic rotation amplitude (sign: travel direction)
  double pelvis_roll = 0.04;    // rad, pelvic list amplitude
  double lean = 0.03;           // rad, trunk lean forward (negative: backward)
  double arm_swing = 0.3;       // rad, shoulder flexion amplitude (sign: travel direction)
  double arm_bias = 0.0;        // rad, mean shoulder flexion
  double arm_abduction = 0.0;   // rad, added to the style's
  double elbow = 0.3;           // rad, mean elbow flexion
  double elbow_swing = 0.15;    // rad, extra elbow flexion when the arm is forward
  double activity = 1.0;        // [0, 1], scales every oscillation (0 = standing)
  double turn_lean = 0.0;       // rad, whole-body lean into a curve (+ = toward the left)
};
GaitCommand Lerp(const GaitCommand& a, const GaitCommand& b, double w);

// A standing command (activity 0, feet at the style's stance).
GaitCommand RestCommand(const BodyStyle& style);

// Commands for a locomotion segment of `frames` frames. `ramp_in`: start from standing; `stop`:
// end standing still (the last ~1.2 s decelerate and settle).
std::vector<GaitCommand> LocomotionCommands(const BodyGeometry& geometry, const BodyStyle& style,
                                            const LocomotionParams& params, int frames, double fps,
                                            bool ramp_in, bool stop);
// Commands for turning in place or spinning; the segment always ends standing.
std::vector<GaitCommand> TurnCommands(const BodyGeometry& geometry, const BodyStyle& style,
                                      const TurnParams& params, int frames, double fps);

// A foot's stance in a schedule (times in s from the segment start; +-infinity for open ends).
struct Stance {
  double t_on = 0.0, t_off = 0.0;
  FootPlacement placement;
  double land_pitch = 0.0, lift_pitch = 0.0, stance_pitch = 0.0;
  double heel_rise_time = 0.0;  // s, when the roll toward lift-off begins
  double pivot = 0.0;           // [0, 1]
  double ref_heading = 0.0;     // rad, body heading when the placement was chosen
  double swing_height = 0.06;   // m, for the swing that follows
  double swing_peak = 0.45;
  double swing_follow = 0.0;  // [0, 1], shank-following of the foot in that swing
};

// A heading sampled per frame (linear in between, constant outside), rad.
struct HeadingTrack {
  std::vector<double> values;
  double fps = 30.0;
  double At(double t) const;
};

// The plan of one foot at time t (s) from its stances (ordered, non-overlapping); swings between
// them are C1 Hermite arcs. A pivoting stance turns by pivot * (heading(t) - ref_heading);
// `heading` may be null when no stance pivots.
FootTarget EvaluateFoot(const BodyGeometry& geometry, int side, const std::vector<Stance>& stances,
                        const HeadingTrack* heading, double t);

// Runs the gait over the commands from `start`. `lead_side` lifts first. Writes one frame per
// command. Fills the upper body (trunk, head, arm swing) from the commands and the style.
BodyPlan RunGait(const BodyGeometry& geometry, const BodyStyle& style, const StartState& start,
                 const std::vector<GaitCommand>& commands, double fps, int lead_side);

}  // namespace kinema::model::synthesis
