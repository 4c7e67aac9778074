// Clip assembly: segments, the transitions between them, arm layers, IK and FK.
#include "model/dataset/clip.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "model/dataset/arm_layer.h"
#include "model/dataset/curves.h"
#include "model/dataset/jump.h"
#include "model/dataset/locomotion.h"
#include "model/dataset/segments.h"
#include "model/motion/rotation.h"

namespace kinema::model {
namespace {

using synthesis::BodyFrame;
using synthesis::BodyGeometry;
using synthesis::BodyPlan;
using synthesis::GaitCommand;
using synthesis::StartState;

bool IsLocomotion(const MotionParams& p) { return std::holds_alternative<LocomotionParams>(p); }
bool IsTurn(const MotionParams& p) { return std::holds_alternative<TurnParams>(p); }
bool IsGait(const MotionParams& p) { return IsLocomotion(p) || IsTurn(p); }

int FramesOf(const MotionParams& p, double fps) {
  return std::max(2, static_cast<int>(std::lround(MotionDuration(p) * fps)));
}

// The foot that steps first in a gait segment that starts from standing.
int LeadSide(const MotionParams& p, const BodyStyle& style) {
  if (const auto* turn = std::get_if<TurnParams>(&p)) {
    return turn->angle > 0.0 ? synthesis::kLeftSide : synthesis::kRightSide;
  }
  if (const auto* loco = std::get_if<LocomotionParams>(&p)) {
    if (loco->direction == TravelDirection::kLeft) return synthesis::kLeftSide;
    if (loco->direction == TravelDirection::kRight) return synthesis::kRightSide;
    if (loco->turn_rate > 0.05) return synthesis::kLeftSide;
    if (loco->turn_rate < -0.05) return synthesis::kRightSide;
  }
  return style.lead_foot == 0 ? synthesis::kLeftSide : synthesis::kRightSide;
}

std::vector<GaitCommand> CommandsFor(const BodyGeometry& geometry, const BodyStyle& style,
                                     const MotionParams& p, int frames, double fps, bool ramp_in,
                                     bool stop) {
  if (const auto* turn = std::get_if<TurnParams>(&p)) {
    return synthesis::TurnCommands(geometry, style, *turn, frames, fps);
  }
  return synthesis::LocomotionCommands(geometry, style, std::get<LocomotionParams>(p), frames, fps,
                                       ramp_in, stop);
}

BodyPlan GenerateNonGait(const synthesis::SegmentContext& context, const MotionParams& params,
                         int frames) {
  struct Visitor {
    const synthesis::SegmentContext& c;
    int n;
    BodyPlan operator()(const IdleParams& p) const { return synthesis::GenerateIdle(c, p, n); }
    BodyPlan operator()(const LocomotionParams&) const { return {}; }
    BodyPlan operator()(const TurnParams&) const { return {}; }
    BodyPlan operator()(const JumpParams& p) const { return synthesis::GenerateJump(c, p, n); }
    BodyPlan operator()(const SquatParams& p) const { return synthesis::GenerateSquat(c, p, n); }
    BodyPlan operator()(const CrouchParams& p) const { return synthesis::GenerateCrouch(c, p, n); }
    BodyPlan operator()(const WaveParams& p) const { return synthesis::GenerateWave(c, p, n); }
    BodyPlan operator()(const RaiseArmsParams& p) const {
      return synthesis::GenerateRaiseArms(c, p, n);
    }
    BodyPlan operator()(const ReachParams& p) const { return synthesis::GenerateReach(c, p, n); }
    BodyPlan operator()(const KickParams& p) const { return synthesis::GenerateKick(c, p, n); }
    BodyPlan operator()(const PunchParams& p) const { return synthesis::GeneratePunch(c, p, n); }
    BodyPlan operator()(const ClapParams& p) const { return synthesis::GenerateClap(c, p, n); }
    BodyPlan operator()(const SidestepParams& p) const {
      return synthesis::GenerateSidestep(c, p, n);
    }
  };
  return std::visit(Visitor{context, frames}, params);
}

// Whether gait segment `a` hands over to gait segment `b` moving: locomotion blends into
// locomotion, and into a turn when it does not stop first (a follow-up drawn moving); anything
// else meets standing still.
bool BlendsInto(const MotionParams& a, const MotionParams& b) {
  return IsLocomotion(a) &&
         (IsLocomotion(b) || (IsTurn(b) && !std::get<LocomotionParams>(a).stop_at_end));
}

// Half-width of the command cross-fade from `a` into `b`, frames: the transition, longer for a
// large change of speed (at most ~1.5 m/s^2), within the shorter segment.
int BlendOverlap(const MotionParams& a, const MotionParams& b, int frames_a, int frames_b,
                 double transition, double fps) {
  const auto* next_loco = std::get_if<LocomotionParams>(&b);
  const double dv =
      std::abs(std::get<LocomotionParams>(a).speed - (next_loco ? next_loco->speed : 0.0));
  const double half = std::max(0.5 * transition, 0.5 * dv / 1.5);
  const int overlap = static_cast<int>(std::lround(half * fps));
  return std::max(1, std::min({overlap, frames_a / 2, frames_b / 2}));
}

// One gait run over the commands of consecutive gait segments: at each switch the next
// segment's commands blend in over the transition when BlendsInto holds; otherwise the segment
// before ends at rest.
BodyPlan GaitSegments(const BodyGeometry& geometry, const BodyStyle& style, const StartState& start,
                      const std::vector<const MotionParams*>& params,
                      const std::vector<int>& frames, int pre_roll, double transition, double fps) {
  const size_t n = params.size();
  // blend[k], overlap[k]: at the switch after segment k.
  std::vector<bool> blend(n, false);
  std::vector<int> overlap(n, 0);
  for (size_t k = 0; k + 1 < n; ++k) {
    blend[k] = BlendsInto(*params[k], *params[k + 1]);
    if (blend[k]) {
      overlap[k] =
          BlendOverlap(*params[k], *params[k + 1], frames[k], frames[k + 1], transition, fps);
    }
  }
  std::vector<GaitCommand> commands;
  int s = 0;  // first command of segment k
  for (size_t k = 0; k < n; ++k) {
    const MotionParams& p = *params[k];
    const auto* loco = std::get_if<LocomotionParams>(&p);
    const bool stop = loco != nullptr && (k + 1 == n ? loco->stop_at_end : !blend[k]);
    if (k == 0) {
      const bool ramp = pre_roll > 0 || !(loco != nullptr && loco->start_moving);
      commands =
          CommandsFor(geometry, style, p, pre_roll + frames[0] + overlap[0], fps, ramp, stop);
      s = pre_roll + frames[0];
      continue;
    }
    const std::vector<GaitCommand> next =
        CommandsFor(geometry, style, p, frames[k] + overlap[k], fps, !blend[k - 1], stop);
    const int in = overlap[k - 1];
    commands.resize(static_cast<size_t>(s) + next.size(), commands.back());
    for (size_t j = 0; j < next.size(); ++j) {
      const size_t i = static_cast<size_t>(s) + j;
      if (blend[k - 1] && static_cast<int>(j) < in) {
        // Cross-fade the commands over [s - in, s + in).
        const double w = synthesis::MinJerk((static_cast<int>(j) + in + 0.5) / (2.0 * in));
        commands[i] = synthesis::Lerp(commands[i], next[j], w);
      } else {
        commands[i] = next[j];
      }
    }
    for (int j = 1; j <= in && s - j >= 0; ++j) {
      const size_t i = static_cast<size_t>(s - j);
      const double w = synthesis::MinJerk((in - j + 0.5) / (2.0 * in));
      commands[i] = synthesis::Lerp(commands[i], next.front(), w);
    }
    s += frames[k];
  }
  return synthesis::RunGait(geometry, style, start, commands, fps, LeadSide(*params[0], style));
}

// Makes `next` continue `previous` without a jump: the pelvis and upper-body offset between the
// last frame of one and the first of the other decays to zero over `frames` frames.
void BlendContinuation(const BodyFrame& previous, int frames, BodyPlan* next) {
  if (next->empty()) return;
  const BodyFrame first = next->front();
  const Eigen::Vector3d delta = previous.pelvis - first.pelvis;
  const Eigen::Quaterniond rotation_delta =
      QuaternionFromMatrix(previous.pelvis_rotation * first.pelvis_rotation.transpose());
  JointQuaternions upper_delta;
  for (int j = 0; j < kJointCount; ++j)
    upper_delta[j] = previous.upper[j] * first.upper[j].inverse();
  const int n = std::min<int>(frames, static_cast<int>(next->size()));
  for (int k = 0; k < n; ++k) {
    const double w = 1.0 - synthesis::MinJerk(static_cast<double>(k) / std::max(frames, 1));
    BodyFrame& f = (*next)[static_cast<size_t>(k)];
    f.pelvis += delta * w;
    f.pelvis_rotation =
        Slerp(Eigen::Quaterniond::Identity(), rotation_delta, w).toRotationMatrix() *
        f.pelvis_rotation;
    for (int j = 0; j < kJointCount; ++j) {
      f.upper[j] =
          (Slerp(Eigen::Quaterniond::Identity(), upper_delta[j], w) * f.upper[j]).normalized();
    }
  }
}

// Moves and turns a plan so that frame 0's pelvis is over the origin and faces +Z.
void Reorigin(BodyPlan* plan) {
  const BodyFrame& first = plan->front();
  const double yaw = -HeadingAngle(first.pelvis_rotation);
  const Eigen::Matrix3d r = RotationY(-yaw);
  const Eigen::Vector3d origin(first.pelvis.x(), 0.0, first.pelvis.z());
  for (BodyFrame& f : *plan) {
    f.pelvis = r * (f.pelvis - origin);
    f.pelvis_rotation = r * f.pelvis_rotation;
    for (int side = 0; side < 2; ++side) {
      f.feet[side].pose.ankle = r * (f.feet[side].pose.ankle - origin);
      f.feet[side].pose.rotation = r * f.feet[side].pose.rotation;
      f.feet[side].pose.yaw -= yaw;
    }
  }
}

// Throws std::invalid_argument naming the field of `spec` (or the frame rate) out of range.
void ValidateClipSpec(const ClipSpec& spec, double fps) {
  if (spec.segments.empty() || spec.segments.size() > 3) {
    throw std::invalid_argument("SynthesizeClip: expected 1 to 3 segments, got " +
                                std::to_string(spec.segments.size()));
  }
  if (!(fps >= 10.0 && fps <= 240.0)) {
    throw std::invalid_argument("SynthesizeClip: fps must be in [10, 240], got " +
                                std::to_string(fps));
  }
  if (!(spec.style.body_scale >= 0.8 && spec.style.body_scale <= 1.2)) {
    throw std::invalid_argument("SynthesizeClip: style.body_scale must be in [0.8, 1.2], got " +
                                std::to_string(spec.style.body_scale));
  }
  for (const SegmentSpec& segment : spec.segments) {
    const double d = MotionDuration(segment.params);
    if (!(d > 0.0 && d <= 30.0)) {
      throw std::invalid_argument("SynthesizeClip: segment '" + segment.family + "' lasts " +
                                  std::to_string(d) + " s; expected (0, 30]");
    }
    if (segment.layer && !synthesis::IsArmAction(segment.layer->params)) {
      throw std::invalid_argument("SynthesizeClip: segment '" + segment.family +
                                  "' has the layer '" + segment.layer->family +
                                  "', which is not an arm action (wave, raise_arms, punch, clap, "
                                  "reach_forward)");
    }
  }
}

// The frames generated before frame 0: the pre-roll of a first segment that starts moving.
int PreRollFrames(const ClipSpec& spec, double fps) {
  const auto* first_loco = std::get_if<LocomotionParams>(&spec.segments[0].params);
  return (first_loco != nullptr && first_loco->start_moving)
             ? static_cast<int>(std::lround(spec.pre_roll_seconds * fps))
             : 0;
}

// The plan of a clip whose segments are all gait: one gait run, the pre-roll dropped.
BodyPlan PlanGaitClip(const BodyGeometry& geometry, const ClipSpec& spec, const StartState& start,
                      const std::vector<int>& frames, int pre_roll, double fps) {
  std::vector<const MotionParams*> params;
  for (const SegmentSpec& segment : spec.segments) params.push_back(&segment.params);
  BodyPlan plan = GaitSegments(geometry, spec.style, start, params, frames, pre_roll,
                               spec.transition_seconds, fps);
  plan.erase(plan.begin(), plan.begin() + pre_roll);
  return plan;
}

// The plan of a clip one segment after the other, each from the state the previous one left
// (consecutive gait segments as one gait run); each blends out of the one before over the
// transition.
BodyPlan PlanSegmentBySegment(const BodyGeometry& geometry, const ClipSpec& spec,
                              const StartState& start, const std::vector<int>& frames, int pre_roll,
                              double fps) {
  const BodyStyle& style = spec.style;
  const int transition = static_cast<int>(std::lround(spec.transition_seconds * fps));
  BodyPlan plan;
  StartState state = start;
  for (size_t k = 0, end = 1; k < spec.segments.size(); k = end) {
    const MotionParams& params = spec.segments[k].params;
    BodyPlan part;
    end = k + 1;
    if (IsGait(params)) {
      std::vector<const MotionParams*> run = {&params};
      std::vector<int> run_frames = {frames[k]};
      for (; end < spec.segments.size() && IsGait(spec.segments[end].params); ++end) {
        run.push_back(&spec.segments[end].params);
        run_frames.push_back(frames[end]);
      }
      const int extra = k == 0 ? pre_roll : 0;
      part = GaitSegments(geometry, style, state, run, run_frames, extra, spec.transition_seconds,
                          fps);
      part.erase(part.begin(), part.begin() + extra);
    } else {
      const synthesis::SegmentContext context{geometry, style, state, fps};
      part = GenerateNonGait(context, params, frames[k]);
    }
    if (k > 0) BlendContinuation(plan.back(), transition, &part);
    plan.insert(plan.end(), part.begin(), part.end());
    state = synthesis::EndState(geometry, plan);
  }
  return plan;
}

// The plan of the whole clip from standing, frame 0 first, moved to the origin facing +Z.
BodyPlan PlanClip(const BodyGeometry& geometry, const ClipSpec& spec,
                  const std::vector<int>& frames, double fps) {
  const StartState start = synthesis::StandingStart(geometry, spec.style);
  const int pre_roll = PreRollFrames(spec, fps);
  const bool all_gait = std::all_of(spec.segments.begin(), spec.segments.end(),
                                    [](const SegmentSpec& s) { return IsGait(s.params); });
  BodyPlan plan = all_gait ? PlanGaitClip(geometry, spec, start, frames, pre_roll, fps)
                           : PlanSegmentBySegment(geometry, spec, start, frames, pre_roll, fps);
  Reorigin(&plan);
  return plan;
}

// The segments of the clip, back to back from frame 0.
std::vector<SynthesizedSegment> SegmentsOf(const ClipSpec& spec, const std::vector<int>& frames) {
  std::vector<SynthesizedSegment> segments;
  int begin = 0;
  for (size_t k = 0; k < spec.segments.size(); ++k) {
    SynthesizedSegment segment;
    segment.family = spec.segments[k].family;
    segment.params = spec.segments[k].params;
    segment.layer = spec.segments[k].layer;
    segment.begin_frame = begin;
    segment.end_frame = begin + frames[k];
    begin = segment.end_frame;
    segments.push_back(segment);
  }
  return segments;
}

// Plays each segment's layer, if any, on the arms of its frames.
void LayerArms(const BodyGeometry& geometry, const ClipSpec& spec,
               const std::vector<SynthesizedSegment>& segments, double fps, BodyPlan* plan) {
  for (size_t k = 0; k < segments.size(); ++k) {
    if (!segments[k].layer) continue;
    const int frames = segments[k].end_frame - segments[k].begin_frame;
    synthesis::LayerArmAction(geometry, spec.style, segments[k].layer->params, fps, frames,
                              plan->data() + segments[k].begin_frame);
  }
}

// Solves every frame of the plan into the clip's poses and contact labels.
void SolvePlan(const BodyGeometry& geometry, const BodyPlan& plan, SynthesizedClip* clip) {
  clip->poses.resize(plan.size());
  clip->contacts.resize(plan.size());
  for (size_t i = 0; i < plan.size(); ++i) {
    synthesis::SolveBody(geometry, plan[i], &clip->poses[i]);
    clip->contacts[i] = {plan[i].feet[0].contact, plan[i].feet[1].contact};
  }
}

}  // namespace

Skeleton ScaledSkeleton(double scale) {
  Skeleton skeleton = NeutralSkeleton();
  for (auto& offset : skeleton.offsets) offset *= scale;
  return skeleton;
}

SynthesizedClip SynthesizeClip(const ClipSpec& spec, double fps) {
  ValidateClipSpec(spec, fps);
  SynthesizedClip clip;
  clip.fps = fps;
  clip.skeleton = ScaledSkeleton(spec.style.body_scale);
  const BodyGeometry geometry(clip.skeleton);
  std::vector<int> frames;
  for (const SegmentSpec& segment : spec.segments) frames.push_back(FramesOf(segment.params, fps));
  BodyPlan plan = PlanClip(geometry, spec, frames, fps);
  clip.segments = SegmentsOf(spec, frames);
  clip.switch_frame = spec.segments.size() >= 2 ? clip.segments[1].begin_frame : -1;
  for (size_t k = 1; k < clip.segments.size(); ++k) {
    clip.switch_frames.push_back(clip.segments[k].begin_frame);
  }
  LayerArms(geometry, spec, clip.segments, fps, &plan);
  SolvePlan(geometry, plan, &clip);
  return clip;
}

double SegmentRootDistance(const SynthesizedClip& clip, size_t segment) {
  const SynthesizedSegment& s = clip.segments.at(segment);
  const Eigen::Vector3d d = clip.poses.at(static_cast<size_t>(s.end_frame - 1)).positions[0] -
                            clip.poses.at(static_cast<size_t>(s.begin_frame)).positions[0];
  return std::hypot(d.x(), d.z());
}

int SegmentFootLandings(const SynthesizedClip& clip, size_t segment) {
  const SynthesizedSegment& s = clip.segments.at(segment);
  int landings = 0;
  for (int f = std::max(1, s.begin_frame); f < s.end_frame; ++f) {
    for (int side = 0; side < 2; ++side) {
      landings += clip.contacts.at(static_cast<size_t>(f))[side] != FootContact::kNone &&
                  clip.contacts.at(static_cast<size_t>(f - 1))[side] == FootContact::kNone;
    }
  }
  return landings;
}

}  // namespace kinema::model
