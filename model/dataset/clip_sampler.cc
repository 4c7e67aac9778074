// Clip sampling: the body style, how many segments and which families, within the clip length.
#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>

#include "model/dataset/arm_layer.h"
#include "model/dataset/clip.h"

namespace kinema::model {
namespace {

// The families a layered clip's segment may be: they move the legs, the layer takes the arms.
constexpr std::string_view kLayerBases[] = {
    "walk_forward", "walk_backward", "walk_sideways", "jog",  "run",
    "walk_curve",   "walk_circle",   "turn_in_place", "spin", "sidestep"};
// A layered segment lasts at least this long, s: time to raise the arms, act, and lower them.
constexpr double kLayeredMinSeconds = 3.0;
// Every segment of a sequence lasts at least this long, s.
constexpr double kMinSegmentSeconds = 1.5;
// Three segments need this long a clip at least, s.
constexpr double kThreeSegmentMinSeconds = 3 * kMinSegmentSeconds;
// What a sequence leaves of the clip length, s: each segment's length is rounded to whole frames
// (at 30 fps, up to half a frame more each).
constexpr double kRoundingMargin = 0.05;

bool IsLocomotion(const MotionParams& p) { return std::holds_alternative<LocomotionParams>(p); }
bool IsTurn(const MotionParams& p) { return std::holds_alternative<TurnParams>(p); }

// Throws std::invalid_argument unless 1.4 <= min_seconds <= max_seconds <= 10 and the shares of
// layered and three-segment clips are in [0, 1].
void ValidateConfig(const ClipSamplerConfig& config) {
  if (!(config.min_seconds >= 1.4 && config.max_seconds <= 10.0 &&
        config.min_seconds <= config.max_seconds)) {
    std::ostringstream message;
    message << "clip durations: expected 1.4 <= min_seconds <= max_seconds <= 10 s, got "
            << "min_seconds " << config.min_seconds << " and max_seconds " << config.max_seconds;
    throw std::invalid_argument(message.str());
  }
  for (const auto& [name, share] :
       {std::pair<const char*, double>{"layered_share", config.layered_share},
        {"three_segment_share", config.three_segment_share}}) {
    if (!(share >= 0.0 && share <= 1.0)) {
      std::ostringstream message;
      message << name << ": expected a share in [0, 1], got " << share;
      throw std::invalid_argument(message.str());
    }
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

  // The families of the pool for which `keep` holds, with their weights.
  template <typename Keep>
  WeightedFamilies Where(Keep keep) const {
    WeightedFamilies out;
    for (size_t i = 0; i < pool.size(); ++i) {
      if (!keep(*pool[i])) continue;
      out.pool.push_back(pool[i]);
      out.weights.push_back(weights[i]);
      out.total_weight += weights[i];
    }
    return out;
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

// Appends one segment of each of `families` to `spec`, in order and together within the clip
// length: each gets an even share of the time left (at least kMinSegmentSeconds, leaving that
// much for each one after it); locomotion followed by locomotion keeps moving through the switch,
// any other pair meets standing still. A segment after the first that does not fit after four
// draws is dropped with those after it.
void SampleSegmentChain(Rng& rng, const ClipSamplerConfig& config,
                        const std::vector<const MotionFamily*>& families, ClipSpec* spec) {
  const size_t n = families.size();
  const double limit = config.max_seconds - kRoundingMargin;
  double used = 0.0;
  for (size_t k = 0; k < n; ++k) {
    const bool last = k + 1 == n;
    const bool keep_moving =
        !last && IsLocomotion(KindOf(*families[k])) && IsLocomotion(KindOf(*families[k + 1]));
    const double left = limit - used;
    const double room = left - kMinSegmentSeconds * static_cast<double>(n - 1 - k);
    SegmentBudget budget;
    budget.min_seconds =
        last ? std::max(kMinSegmentSeconds, config.min_seconds - used) : kMinSegmentSeconds;
    budget.max_seconds = std::max(
        kMinSegmentSeconds, last ? room : std::min(room, 1.3 * left / static_cast<double>(n - k)));
    budget.min_seconds = std::min(budget.min_seconds, budget.max_seconds);
    budget.end_at_rest = !last && !keep_moving;
    budget.allow_mid_motion = k == 0;
    MotionParams params = families[k]->sample(rng, budget);
    for (int attempt = 0; attempt < 4 && used + MotionDuration(params) > limit; ++attempt) {
      params = families[k]->sample(rng, budget);
    }
    if (k > 0 && used + MotionDuration(params) > limit) return;
    if (auto* loco = std::get_if<LocomotionParams>(&params)) {
      if (!last) loco->stop_at_end = !keep_moving;
      if (k > 0) loco->start_moving = false;
    }
    used += MotionDuration(params);
    spec->segments.push_back({std::string(families[k]->name), params});
  }
}

bool IsLayerBase(const MotionFamily& family) {
  return std::find(std::begin(kLayerBases), std::end(kLayerBases), family.name) !=
         std::end(kLayerBases);
}

bool IsArmActionFamily(const MotionFamily& family) {
  return synthesis::IsArmAction(KindOf(family));
}

// One segment of a base family drawn from `bases`, at least kLayeredMinSeconds long and not
// stopping at its end, with an arm action drawn from `actions` fitted over it.
void SampleLayeredSegment(Rng& rng, const ClipSamplerConfig& config, const WeightedFamilies& bases,
                          const WeightedFamilies& actions, ClipSpec* spec) {
  const MotionFamily* base = bases.Draw(rng);
  const MotionFamily* action = actions.Draw(rng);
  const SegmentBudget budget{std::max(config.min_seconds, kLayeredMinSeconds), config.max_seconds,
                             false, true};
  MotionParams params = base->sample(rng, budget);
  // A walk that stops would have the caption say so between the walk and the arms.
  if (auto* loco = std::get_if<LocomotionParams>(&params)) loco->stop_at_end = false;
  const double seconds = MotionDuration(params);
  const MotionParams arms = action->sample(rng, {1.5, seconds, false, false});
  spec->segments.push_back(
      {std::string(base->name), params,
       SegmentLayer{std::string(action->name), synthesis::FitArmAction(arms, seconds)}});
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

ClipSpec SampleClipSpec(Rng& rng, const ClipSamplerConfig& config) {
  ValidateConfig(config);
  const std::vector<MotionFamily> all = MotionFamilies();
  const WeightedFamilies families = WeighFamilies(all, config);
  ClipSpec spec;
  spec.style = SampleBodyStyle(rng);
  spec.transition_seconds = config.transition_seconds;
  if (config.layered_share > 0.0 && config.max_seconds >= kLayeredMinSeconds) {
    const WeightedFamilies bases = families.Where(IsLayerBase);
    WeightedFamilies actions = families.Where(IsArmActionFamily);
    if (actions.pool.empty()) {  // `families` names none: all of them
      ClipSamplerConfig every = config;
      every.families.clear();
      actions = WeighFamilies(all, every).Where(IsArmActionFamily);
    }
    if (!bases.pool.empty() && rng.Bernoulli(config.layered_share)) {
      SampleLayeredSegment(rng, config, bases, actions, &spec);
      return spec;
    }
  }
  if (config.three_segment_share > 0.0 && config.max_seconds >= kThreeSegmentMinSeconds &&
      rng.Bernoulli(config.three_segment_share)) {
    const MotionFamily* a = families.Draw(rng);
    const MotionFamily* b = families.Draw(rng);
    const MotionFamily* c = families.Draw(rng);
    SampleSegmentChain(rng, config, {a, b, c}, &spec);
    return spec;
  }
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
