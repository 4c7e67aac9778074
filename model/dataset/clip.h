// Procedural human motion: clips of one to three segments of the families in
// model/dataset/families.h, as SMPL poses on a rigid skeleton (positions by ForwardKinematics, so
// the 272-dim codec round trip is exact), with foot-contact labels. A segment may carry a layer:
// an arm action played on the arms while its family moves the legs.
//
// How a clip is made:
//   - every segment writes a per-frame body plan: pelvis position and rotation, a target pose of
//     each foot (planted feet stay exactly where they landed; swing feet follow smooth arcs with
//     heel strike and toe-off), and local rotations of the spine, head and arms;
//   - the legs are solved per frame by analytic two-bone IK on the SMPL skeleton (knee a hinge
//     about its own x axis, flexion in [0, 150] deg), the ankle set to the foot's target
//     orientation; the pelvis is lowered smoothly wherever a planted foot would be out of reach;
//   - a clip of several segments hands over at each switch frame: consecutive gait segments
//     (locomotion, turns) run as one gait whose commands (speed, direction, turn rate, cadence)
//     blend across the transition when both travel; any other pair meets standing still with the
//     feet where the first segment left them, and the upper body is cross-faded over
//     `transition_seconds` around the switch;
//   - a layered segment's arm chains (collars, shoulders, elbows, wrists) are then replaced by
//     those of its arm action, blended in and out (model/dataset/arm_layer.h); its legs, pelvis,
//     root, spine and head stay exactly what the segment alone gives.
//
// Frames: world Y up, the body faces +Z at frame 0 and stands at the x/z origin; the floor is
// y = 0 and a flat foot has its SMPL foot (toe) joint on it. Left is +X; rotations about Y are
// positive to the left (counter-clockwise seen from above).
//
// Everything is deterministic: the same ClipSpec gives bit-identical poses. Distinct calls may
// run on distinct threads (no shared state).
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "model/dataset/families.h"
#include "model/dataset/portable_random.h"
#include "model/motion/smpl_body.h"

namespace kinema::model {

// The frame rate the model trains on.
inline constexpr double kSynthesisFps = 30.0;

// How one person moves, constant over a clip.
struct BodyStyle {
  double body_scale = 1.0;      // uniform skeleton scale (0.95..1.05 when sampled)
  double stance_width = 0.16;   // m, lateral distance between the ankles when standing
  double toe_out = 0.1;         // rad, outward yaw of each foot
  double knee_rest = 0.1;       // rad, knee flexion when standing relaxed
  double arm_abduction = 0.12;  // rad, arms away from the sides at rest
  double elbow_rest = 0.25;     // rad, elbow flexion at rest
  double trunk_lean = 0.03;     // rad, forward lean of the trunk at rest
  double head_pitch = 0.05;     // rad, + = looking slightly down
  double energy = 1.0;          // scale of secondary motion (arm swing, sway), 0.7..1.3
  int lead_foot = 1;            // foot that steps first from standing: 0 left, 1 right
};

// A randomised style. Deterministic given the Rng state.
BodyStyle SampleBodyStyle(Rng& rng);

// The neutral SMPL skeleton scaled by `scale`.
Skeleton ScaledSkeleton(double scale);

// An arm action played over a segment: wave, raise_arms, punch, clap or reach_forward.
struct SegmentLayer {
  std::string family;  // registry name of the arm action
  MotionParams params;
};

struct SegmentSpec {
  std::string family;  // registry name (model/dataset/families.h); kept for captions and stats
  MotionParams params;
  std::optional<SegmentLayer> layer = std::nullopt;  // what the arms do meanwhile
};

struct ClipSpec {
  BodyStyle style;
  std::vector<SegmentSpec> segments;  // 1 to 3
  double transition_seconds = 0.4;    // cross-fade of the upper body around the switch, s
  // Seconds of motion generated before frame 0 and dropped, so a locomotion segment with
  // start_moving begins in steady state mid-stride.
  double pre_roll_seconds = 2.0;
};

// Which part of a foot is planted on the floor, per frame.
enum class FootContact : uint8_t {
  kNone = 0,  // swing or flight
  kHeel = 1,  // heel strike: rolling onto the foot about the heel (no SMPL joint is fixed)
  kFlat = 2,  // flat foot: the ankle and foot (toe) joints are fixed
  kToe = 3,   // on the ball: heel raised, the foot (toe) joint fixed
};
using FrameContacts = std::array<FootContact, 2>;  // [left, right]

struct SynthesizedSegment {
  std::string family;
  MotionParams params;
  std::optional<SegmentLayer> layer = std::nullopt;  // the arm action played over it, if any
  int begin_frame = 0;                               // first frame of the segment
  int end_frame = 0;                                 // one past its last frame
};

struct SynthesizedClip {
  double fps = kSynthesisFps;
  Skeleton skeleton;                    // the rest offsets the poses were built with
  std::vector<SmplPose> poses;          // [T]; positions == fk_positions == FK(skeleton, ...)
  std::vector<FrameContacts> contacts;  // [T]
  std::vector<SynthesizedSegment> segments;
  int switch_frame = -1;           // first frame of the second segment; -1 for one segment
  std::vector<int> switch_frames;  // first frame of every segment after the first
};

// Builds the clip. Throws std::invalid_argument for an empty or over-long (more than 3) segment
// list, a layer
// that is not an arm action, or parameters outside their physical ranges (the message names the
// field).
SynthesizedClip SynthesizeClip(const ClipSpec& spec, double fps = kSynthesisFps);

// Measured on a synthesized clip, for captions that state them. The horizontal distance between
// the root's (pelvis joint's) positions at the first and the last frame of segment `segment`, m.
double SegmentRootDistance(const SynthesizedClip& clip, size_t segment);
// The foot landings in segment `segment`: frames where a foot goes from the air
// (FootContact::kNone) to a contact, both feet counted (a walk's steps).
int SegmentFootLandings(const SynthesizedClip& clip, size_t segment);

// Randomised clips: how long, how many segments, which families.
struct ClipSamplerConfig {
  double min_seconds = 2.0;  // clip duration range, s
  double max_seconds = 10.0;
  double two_segment_fraction = 0.35;  // share of clips with two segments
  double transition_seconds = 0.4;     // s
  std::vector<std::string> families;   // registry names to draw from; empty = all
  // Registry name -> factor on that family's sampling weight (absent: 1), e.g. to draw turns,
  // whose angle the caption sets, more often. Empty: the registry's weights.
  std::map<std::string, double> family_weights;
  // Follow-ups: this share of the two-segment clips is a locomotion segment (walking, running,
  // any gait that travels) followed by one of follow_locomotion_families. Drawn uniformly,
  // such a pair is rare (~1 in 60 for a walk then a turn), yet it is what a stream does when a
  // prompt is appended to a walk. 0: no follow-ups, and no random draw for them.
  double follow_locomotion_share = 0.0;
  std::vector<std::string> follow_locomotion_families = {"turn_in_place"};
  // Of the follow-ups that are a turn (turn_in_place, spin), this share does not stop first: the
  // locomotion's commands cross-fade into the turn's, so the turn begins mid-stride, as when a
  // turn is asked for while walking. The others stop, then turn. 0: every follow-up stops first,
  // and no random draw decides it.
  double follow_moving_share = 0.0;
  // Layered clips: this share of the clips is one segment of a family that moves the legs
  // (walk_forward, walk_backward, walk_sideways, jog, run, walk_curve, walk_circle,
  // turn_in_place, spin, sidestep) with an arm action (wave, raise_arms, punch, clap,
  // reach_forward) layered over it for most of its length, at least 3 s. Bases come from
  // `families`; the actions from those named in `families`, or all five when it names none.
  // 0: no layered clips, and no random draw for them.
  double layered_share = 0.0;
  // This share of the clips (of those not layered) is three segments in sequence, drawn like
  // two-segment clips, together within max_seconds (>= 4.5; a last segment that does not fit is
  // dropped). 0: none, and no random draw for them.
  double three_segment_share = 0.0;
};

// One family weight as kinema_dataset --family-weight takes it, "NAME=FACTOR" with a finite
// FACTOR > 0. Throws std::invalid_argument saying what is wrong; whether NAME is a family of
// the registry is checked when clips are sampled.
std::pair<std::string, double> ParseFamilyWeight(const std::string& item);

// A clip specification drawn from `rng`: a body style, one to three segments of families drawn
// by weight and their parameters, or a layered segment. Throws std::invalid_argument for an
// unknown family name, a duration range outside [1.4, 10] s or a share outside [0, 1].
ClipSpec SampleClipSpec(Rng& rng, const ClipSamplerConfig& config);

}  // namespace kinema::model
