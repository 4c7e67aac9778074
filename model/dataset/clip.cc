// Clip assembly: body style, segments, the transition between two segments, IK and FK.
#include "model/dataset/clip.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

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

// One gait run over the commands of one or two gait segments (the second's commands blend in
// over the transition when both are locomotion; otherwise the first ends at rest).
BodyPlan GaitSegments(const BodyGeometry& geometry, const BodyStyle& style, const StartState& start,
                      const std::vector<const MotionParams*>& params,
                      const std::vector<int>& frames, int pre_roll, double transition, double fps) {
  std::vector<GaitCommand> commands;
  const MotionParams& first = *params[0];
  const bool two = params.size() == 2;
  // Locomotion blends into locomotion, and into a turn when it does not stop first (a
  // follow-up drawn moving); anything else meets standing still.
  const bool blend = two && IsLocomotion(first) &&
                     (IsLocomotion(*params[1]) ||
                      (IsTurn(*params[1]) && !std::get<LocomotionParams>(first).stop_at_end));
  // Half-width of the command cross-fade: the transition, longer for a large change of speed
  // (at most ~1.5 m/s^2), within the shorter segment.
  int overlap = 0;
  if (blend) {
    const auto* next_loco = std::get_if<LocomotionParams>(params[1]);
    const double dv =
        std::abs(std::get<LocomotionParams>(first).speed - (next_loco ? next_loco->speed : 0.0));
    const double half = std::max(0.5 * transition, 0.5 * dv / 1.5);
    overlap = static_cast<int>(std::lround(half * fps));
    overlap = std::max(1, std::min({overlap, frames[0] / 2, frames[1] / 2}));
  }
  bool stop_first = false;
  if (const auto* loco = std::get_if<LocomotionParams>(&first)) {
    stop_first = two ? !blend : loco->stop_at_end;
  }
  const bool ramp_first = pre_roll > 0 || !(std::holds_alternative<LocomotionParams>(first) &&
                                            std::get<LocomotionParams>(first).start_moving);
  commands = CommandsFor(geometry, style, first, pre_roll + frames[0] + overlap, fps, ramp_first,
                         stop_first);
  if (two) {
    const MotionParams& second = *params[1];
    bool stop_second = false;
    if (const auto* loco = std::get_if<LocomotionParams>(&second)) stop_second = loco->stop_at_end;
    std::vector<GaitCommand> next =
        CommandsFor(geometry, style, second, frames[1], fps, !blend, stop_second);
    const int s = pre_roll + frames[0];
    commands.resize(static_cast<size_t>(s + frames[1]), commands.back());
    for (int k = 0; k < frames[1]; ++k) {
      const int i = s + k;
      const GaitCommand& b = next[static_cast<size_t>(k)];
      if (blend && k < overlap) {
        // Cross-fade the commands over [s - overlap, s + overlap).
        const double w = synthesis::MinJerk((k + overlap + 0.5) / (2.0 * overlap));
        commands[static_cast<size_t>(i)] = synthesis::Lerp(commands[static_cast<size_t>(i)], b, w);
      } else {
        commands[static_cast<size_t>(i)] = b;
      }
    }
    for (int k = 1; k <= overlap && s - k >= 0; ++k) {
      const int i = s - k;
      const double w = synthesis::MinJerk((overlap - k + 0.5) / (2.0 * overlap));
      commands[static_cast<size_t>(i)] =
          synthesis::Lerp(commands[static_cast<size_t>(i)], next.front(), w);
    }
  }
  return synthesis::RunGait(geometry, style, start, commands, fps, LeadSide(first, style));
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
  if (spec.segments.empty() || spec.segments.size() > 2) {
    throw std::invalid_argument("SynthesizeClip: expected 1 or 2 segments, got " +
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

// The plan of a clip one segment after the other, each from the state the previous one left;
// the second blends out of the first over the transition.
BodyPlan PlanSegmentBySegment(const BodyGeometry& geometry, const ClipSpec& spec,
                              const StartState& start, const std::vector<int>& frames, int pre_roll,
                              double fps) {
  const BodyStyle& style = spec.style;
  const int transition = static_cast<int>(std::lround(spec.transition_seconds * fps));
  BodyPlan plan;
  StartState state = start;
  for (size_t k = 0; k < spec.segments.size(); ++k) {
    const MotionParams& params = spec.segments[k].params;
    BodyPlan part;
    if (IsGait(params)) {
      const int extra = k == 0 ? pre_roll : 0;
      part = GaitSegments(geometry, style, state, {&params}, {frames[k]}, extra,
                          spec.transition_seconds, fps);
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
  const bool all_gait = IsGait(spec.segments[0].params) &&
                        (spec.segments.size() == 1 || IsGait(spec.segments[1].params));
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
    segment.begin_frame = begin;
    segment.end_frame = begin + frames[k];
    begin = segment.end_frame;
    segments.push_back(segment);
  }
  return segments;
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

// Throws std::invalid_argument unless 1.4 <= min_seconds <= max_seconds <= 10.
void ValidateDurations(const ClipSamplerConfig& config) {
  if (!(config.min_seconds >= 1.4 && config.max_seconds <= 10.0 &&
        config.min_seconds <= config.max_seconds)) {
    std::ostringstream message;
    message << "clip durations: expected 1.4 <= min_seconds <= max_seconds <= 10 s, got "
            << "min_seconds " << config.min_seconds << " and max_seconds " << config.max_seconds;
    throw std::invalid_argument(message.str());
  }
}

// The error for a name that is not in the registry, listing the valid names.
std::invalid_argument UnknownFamily(const std::vector<MotionFamily>& all, const std::string& what,
                                    const std::string& name) {
  std::string valid;
  for (const MotionFamily& f : all) valid += (valid.empty() ? "" : ", ") + std::string(f.name);
  return std::invalid_argument(what + "unknown motion family '" + name + "'; valid: " + valid);
}

// The kind of parameters a family's sampler returns (always the same kind), drawn from a
// throw-away generator so that no caller's stream is touched.
MotionParams KindOf(const MotionFamily& family) {
  Rng probe(0);
  return family.sample(probe, {2.0, 4.0, false, false});
}

// The families a clip draws from, each with its sampling weight: the registry's times the
// config's factor, looked up once rather than per draw.
struct WeightedFamilies {
  std::vector<const MotionFamily*> pool;
  std::vector<double> weights;
  double total_weight = 0.0;

  // One family, with probability proportional to its weight (one Uniform draw).
  const MotionFamily* Draw(Rng& rng) const {
    double u = rng.Uniform() * total_weight;
    for (size_t i = 0; i < pool.size(); ++i) {
      u -= weights[i];
      if (u < 0.0) return pool[i];
    }
    return pool.back();
  }
};

// The config's families (all of the registry when it names none) and their weights. Throws
// std::invalid_argument for an unknown name or a factor that is not finite and > 0.
WeightedFamilies WeighFamilies(const std::vector<MotionFamily>& all,
                               const ClipSamplerConfig& config) {
  WeightedFamilies out;
  if (config.families.empty()) {
    for (const MotionFamily& family : all) out.pool.push_back(&family);
  } else {
    for (const std::string& name : config.families) {
      const MotionFamily* family = FindMotionFamily(all, name);
      if (family == nullptr) throw UnknownFamily(all, "", name);
      out.pool.push_back(family);
    }
  }
  for (const auto& [name, factor] : config.family_weights) {
    if (FindMotionFamily(all, name) == nullptr) throw UnknownFamily(all, "family weight: ", name);
    if (!(std::isfinite(factor) && factor > 0.0)) {
      std::ostringstream message;
      message << "family weight of '" << name << "': expected a factor > 0, got " << factor;
      throw std::invalid_argument(message.str());
    }
  }
  for (const MotionFamily* family : out.pool) {
    const auto factor = config.family_weights.find(std::string(family->name));
    out.weights.push_back(family->weight *
                          (factor == config.family_weights.end() ? 1.0 : factor->second));
    out.total_weight += out.weights.back();
  }
  return out;
}

// With probability follow_locomotion_share, replaces the pair (a, b) by a follow-up: a
// locomotion family of the pool, then one of follow_locomotion_families. Returns whether it did.
// Throws std::invalid_argument for an unknown follow-up name.
bool DrawFollowUp(Rng& rng, const ClipSamplerConfig& config, const std::vector<MotionFamily>& all,
                  const std::vector<const MotionFamily*>& pool, const MotionFamily** a,
                  const MotionFamily** b) {
  if (!(config.follow_locomotion_share > 0.0 && rng.Bernoulli(config.follow_locomotion_share))) {
    return false;
  }
  std::vector<const MotionFamily*> walks, follow;
  for (const MotionFamily* family : pool) {
    if (IsLocomotion(KindOf(*family))) walks.push_back(family);
  }
  for (const std::string& name : config.follow_locomotion_families) {
    const MotionFamily* family = FindMotionFamily(all, name);
    if (family == nullptr) {
      throw std::invalid_argument("follow_locomotion_families: unknown motion family '" + name +
                                  "'");
    }
    follow.push_back(family);
  }
  if (walks.empty() || follow.empty()) return false;
  *a = walks[static_cast<size_t>(rng.Uniform() * walks.size()) % walks.size()];
  *b = follow[static_cast<size_t>(rng.Uniform() * follow.size()) % follow.size()];
  return true;
}

// Appends a segment of family `a` and one of `b` to `spec`, together within the clip length; `a`
// alone when no draw of `b` fits after it. `followed`: the pair is a follow-up (DrawFollowUp).
void SampleSegmentPair(Rng& rng, const ClipSamplerConfig& config, const MotionFamily& a,
                       const MotionFamily& b, bool followed, ClipSpec* spec) {
  // Locomotion followed by locomotion keeps moving through the switch, and so does a follow-up
  // turn drawn moving; any other pair meets standing still, so the first segment must end at
  // rest.
  const bool a_moves = IsLocomotion(KindOf(a));
  const MotionParams b_kind = KindOf(b);
  const bool follow_moving = followed && config.follow_moving_share > 0.0 && IsTurn(b_kind) &&
                             rng.Bernoulli(config.follow_moving_share);
  const bool keep_moving = a_moves && (IsLocomotion(b_kind) || follow_moving);
  const SegmentBudget budget_a{1.5, config.max_seconds - 2.0, !keep_moving, true};
  MotionParams pa = a.sample(rng, budget_a);
  if (auto* loco = std::get_if<LocomotionParams>(&pa)) loco->stop_at_end = !keep_moving;
  const double used = MotionDuration(pa);
  const SegmentBudget budget_b{std::max(1.5, config.min_seconds - used),
                               std::max(1.5, config.max_seconds - used), false, false};
  MotionParams pb = b.sample(rng, budget_b);
  // Some motions cannot be shorter than a few seconds (a full crouch, three claps): redraw, and
  // fall back to the first segment alone rather than exceed the clip length.
  for (int attempt = 0; attempt < 4 && used + MotionDuration(pb) > config.max_seconds + 1e-9;
       ++attempt) {
    pb = b.sample(rng, budget_b);
  }
  if (used + MotionDuration(pb) > config.max_seconds + 1e-9) {
    if (auto* loco = std::get_if<LocomotionParams>(&pa)) loco->stop_at_end = false;
    spec->segments.push_back({std::string(a.name), pa});
    return;
  }
  if (auto* loco = std::get_if<LocomotionParams>(&pb)) loco->start_moving = false;
  spec->segments.push_back({std::string(a.name), pa});
  spec->segments.push_back({std::string(b.name), pb});
}
}  // namespace

BodyStyle SampleBodyStyle(Rng& rng) {
  BodyStyle s;
  s.body_scale = rng.Uniform(0.95, 1.05);
  s.stance_width = rng.Uniform(0.12, 0.22);
  s.toe_out = rng.Uniform(0.03, 0.18);
  s.knee_rest = rng.Uniform(0.04, 0.18);
  s.arm_abduction = rng.Uniform(0.06, 0.2);
  s.elbow_rest = rng.Uniform(0.12, 0.4);
  s.trunk_lean = rng.Uniform(0.0, 0.07);
  s.head_pitch = rng.Uniform(-0.05, 0.12);
  s.energy = rng.Uniform(0.75, 1.25);
  s.lead_foot = rng.UniformInt(2);
  return s;
}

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
  const BodyPlan plan = PlanClip(geometry, spec, frames, fps);
  clip.segments = SegmentsOf(spec, frames);
  clip.switch_frame = spec.segments.size() == 2 ? clip.segments[1].begin_frame : -1;
  SolvePlan(geometry, plan, &clip);
  return clip;
}

ClipSpec SampleClipSpec(Rng& rng, const ClipSamplerConfig& config) {
  ValidateDurations(config);
  const std::vector<MotionFamily> all = MotionFamilies();
  const WeightedFamilies families = WeighFamilies(all, config);
  ClipSpec spec;
  spec.style = SampleBodyStyle(rng);
  spec.transition_seconds = config.transition_seconds;
  const bool two = config.max_seconds >= 3.2 && rng.Bernoulli(config.two_segment_fraction);
  if (!two) {
    const MotionFamily* family = families.Draw(rng);
    SegmentBudget budget{config.min_seconds, config.max_seconds, false, true};
    spec.segments.push_back({std::string(family->name), family->sample(rng, budget)});
    return spec;
  }
  const MotionFamily* a = families.Draw(rng);
  const MotionFamily* b = families.Draw(rng);
  const bool followed = DrawFollowUp(rng, config, all, families.pool, &a, &b);
  SampleSegmentPair(rng, config, *a, *b, followed, &spec);
  return spec;
}

std::pair<std::string, double> ParseFamilyWeight(const std::string& item) {
  const size_t eq = item.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw std::invalid_argument("expected NAME=FACTOR, got '" + item + "'");
  }
  try {
    size_t used = 0;
    const double factor = std::stod(item.substr(eq + 1), &used);
    if (used == item.size() - eq - 1 && factor > 0.0 && std::isfinite(factor)) {
      return {item.substr(0, eq), factor};
    }
  } catch (const std::logic_error&) {  // std::stod: not a number, or out of range
  }
  throw std::invalid_argument("expected a factor > 0 after '=' in '" + item + "'");
}

}  // namespace kinema::model
