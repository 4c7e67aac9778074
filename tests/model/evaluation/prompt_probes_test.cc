// The held-out prompts' probes on the procedural data set's own clips: a clip of each family,
// labelled with what it does (its angle, count, side), passes its family's probe; the clip of
// the opposite direction or side fails it.
#include "model/evaluation/prompt_probes.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <map>
#include <string>

#include "model/dataset/clip.h"
#include "model/dataset/families.h"

namespace kinema::model {
namespace {

constexpr double kPi = 3.14159265358979323846;

// A data-set clip with its prompt label.
struct Labelled {
  std::string data_family;
  MotionParams params;
  PromptPart label;
};

std::vector<SmplPose> Synthesize(const Labelled& clip) {
  ClipSpec spec;
  spec.segments.push_back({clip.data_family, clip.params});
  return SynthesizeClip(spec).poses;
}

std::string Count(int n) { return std::to_string(n); }

// Draws of `data_family` until `label` says what the draw is (nullopt: not this prompt family).
using Labeller = std::function<std::optional<PromptPart>(MotionParams&)>;

std::vector<Labelled> Draw(const std::string& data_family, int count, const Labeller& label) {
  const std::vector<MotionFamily> families = MotionFamilies();
  const MotionFamily* family = FindMotionFamily(families, data_family);
  EXPECT_NE(family, nullptr) << data_family;
  std::vector<Labelled> clips;
  for (uint64_t i = 0; family && clips.size() < static_cast<size_t>(count) && i < 400; ++i) {
    Rng rng = Rng::ForStream(3, i);
    MotionParams params = family->sample(rng, SegmentBudget{});
    if (std::optional<PromptPart> part = label(params)) {
      clips.push_back({data_family, params, *part});
    }
  }
  EXPECT_EQ(clips.size(), static_cast<size_t>(count)) << data_family;
  return clips;
}

PromptPart Part(std::string family, std::map<std::string, std::string> params = {}) {
  return {std::move(family), std::move(params)};
}

// Draws of a family whose parameters say how many times (`count`), labelled with it.
template <typename Params>
Labeller Counted(const char* name) {
  return [=](MotionParams& p) -> std::optional<PromptPart> {
    const Params* params = std::get_if<Params>(&p);
    if (!params) return {};
    return Part(name, {{"count", Count(params->count)}});
  };
}

// Every prompt family with the data family that makes it and the labeller.
std::vector<std::pair<std::string, std::vector<Labelled>>> Clips() {
  const int n = 10;
  std::vector<std::pair<std::string, std::vector<Labelled>>> all;
  const auto add = [&](const std::string& name, const std::string& data, const Labeller& f) {
    all.emplace_back(name, Draw(data, n, f));
  };
  const auto locomotion = [](Gait gait, TravelDirection direction, PathShape path,
                             const char* name) {
    return [=](MotionParams& p) -> std::optional<PromptPart> {
      const auto* l = std::get_if<LocomotionParams>(&p);
      if (!l || l->gait != gait || l->direction != direction || l->path != path) return {};
      return Part(name);
    };
  };
  add("walk_forward", "walk_forward",
      locomotion(Gait::kWalk, TravelDirection::kForward, PathShape::kStraight, "walk_forward"));
  add("walk_backward", "walk_backward",
      locomotion(Gait::kWalk, TravelDirection::kBackward, PathShape::kStraight, "walk_backward"));
  add("jog", "jog", locomotion(Gait::kJog, TravelDirection::kForward, PathShape::kStraight, "jog"));
  add("run", "run", locomotion(Gait::kRun, TravelDirection::kForward, PathShape::kStraight, "run"));
  for (const char* side : {"left", "right"}) {
    const TravelDirection direction =
        side[0] == 'l' ? TravelDirection::kLeft : TravelDirection::kRight;
    add(std::string("sidestep_") + side, "sidestep",
        [=](MotionParams& p) -> std::optional<PromptPart> {
          const auto* s = std::get_if<SidestepParams>(&p);
          if (!s || s->direction != direction) return {};
          return Part(std::string("sidestep_") + side);
        });
    add(std::string("curve_") + side, "walk_curve",
        [=](MotionParams& p) -> std::optional<PromptPart> {
          const auto* l = std::get_if<LocomotionParams>(&p);
          if (!l || (l->turn_rate > 0) != (side[0] == 'l')) return {};
          return Part(std::string("curve_") + side);
        });
    add(std::string("turn_") + side, "turn_in_place",
        [=](MotionParams& p) -> std::optional<PromptPart> {
          const auto* t = std::get_if<TurnParams>(&p);
          if (!t || (t->angle > 0) != (side[0] == 'l')) return {};
          const int degrees = static_cast<int>(std::lround(std::abs(t->angle) * 180.0 / kPi));
          return Part(std::string("turn_") + side, {{"angle_deg", Count(degrees)}});
        });
  }
  add("turn_around", "turn_in_place", [](MotionParams& p) -> std::optional<PromptPart> {
    auto* t = std::get_if<TurnParams>(&p);
    if (!t) return {};
    t->angle = t->angle > 0 ? kPi : -kPi;
    return Part("turn_around", {{"angle_deg", "180"}});
  });
  for (const char* way : {"clockwise", "counterclockwise"}) {
    add(std::string("spin_") + way, "spin", [=](MotionParams& p) -> std::optional<PromptPart> {
      auto* t = std::get_if<TurnParams>(&p);
      if (!t || (t->angle < 0) != (std::string(way) == "clockwise")) return {};
      const int turns = std::max(1, static_cast<int>(std::floor(std::abs(t->angle) / (2 * kPi))));
      t->angle = (t->angle < 0 ? -2 : 2) * kPi * turns;
      return Part(std::string("spin_") + way, {{"turns", Count(turns)}});
    });
  }
  add("circle", "walk_circle",
      [](MotionParams&) -> std::optional<PromptPart> { return Part("circle"); });
  add("jump_in_place", "jump_in_place", Counted<JumpParams>("jump_in_place"));
  add("jump_forward", "jump_forward", Counted<JumpParams>("jump_forward"));
  add("jump_backward", "jump_backward",
      [](MotionParams&) -> std::optional<PromptPart> { return Part("jump_backward"); });
  add("jump_sideways", "jump_sideways",
      [](MotionParams&) -> std::optional<PromptPart> { return Part("jump_sideways"); });
  add("squat", "squat", Counted<SquatParams>("squat"));
  add("crouch", "crouch",
      [](MotionParams&) -> std::optional<PromptPart> { return Part("crouch"); });
  for (const auto& [name, hand] : std::vector<std::pair<std::string, Side>>{
           {"wave_left", Side::kLeft}, {"wave_right", Side::kRight}, {"wave_both", Side::kBoth}}) {
    const std::string family = name;
    const Side wanted = hand;
    add(family, "wave", [=](MotionParams& p) -> std::optional<PromptPart> {
      const auto* w = std::get_if<WaveParams>(&p);
      if (!w || w->hand != wanted) return {};
      return Part(family);
    });
  }
  for (const auto& [name, arms] : std::vector<std::pair<std::string, Side>>{
           {"left", Side::kLeft}, {"right", Side::kRight}, {"both", Side::kBoth}}) {
    const std::string side = name;
    const Side wanted = arms;
    add(side == "both" ? "raise_both_arms" : "raise_one_arm", "raise_arms",
        [=](MotionParams& p) -> std::optional<PromptPart> {
          const auto* r = std::get_if<RaiseArmsParams>(&p);
          if (!r || r->arms != wanted) return {};
          if (side == "both") return Part("raise_both_arms");
          return Part("raise_one_arm", {{"side", side}});
        });
  }
  add("reach", "reach_forward",
      [](MotionParams&) -> std::optional<PromptPart> { return Part("reach"); });
  for (const char* side : {"left", "right"}) {
    const Side leg = side[0] == 'l' ? Side::kLeft : Side::kRight;
    add(std::string("kick_") + side, "kick", [=](MotionParams& p) -> std::optional<PromptPart> {
      const auto* k = std::get_if<KickParams>(&p);
      if (!k || k->leg != leg) return {};
      return Part(std::string("kick_") + side, {{"count", Count(k->count)}});
    });
  }
  add("punch", "punch", [](MotionParams& p) -> std::optional<PromptPart> {
    const auto* k = std::get_if<PunchParams>(&p);
    if (!k) return {};
    std::map<std::string, std::string> params = {{"count", Count(k->count)}};
    if (k->hand != Side::kBoth) params["side"] = k->hand == Side::kLeft ? "left" : "right";
    return Part("punch", params);
  });
  add("clap", "clap", Counted<ClapParams>("clap"));
  add("idle", "stand_idle",
      [](MotionParams&) -> std::optional<PromptPart> { return Part("idle"); });
  return all;
}

TEST(PromptProbesTest, EveryFamilysClipsPassItsProbeWithTheirAmounts) {
  const auto clips = Clips();
  for (const auto& [family, _] : PromptFamilies()) {
    bool covered = false;
    for (const auto& [name, c] : clips) covered = covered || name == family;
    EXPECT_TRUE(covered) << family << " has no clips";
  }
  for (const auto& [name, labelled] : clips) {
    int passed = 0;
    for (const Labelled& clip : labelled) {
      const ProbeResult r = ProbePromptPart(clip.label, Synthesize(clip), 30.0);
      passed += r.success ? 1 : 0;
      if (!r.success) {
        std::string params;
        for (const auto& [k, v] : clip.label.params) params += " " + k + "=" + v;
        ADD_FAILURE() << name << params << ": " << r.detail;
      }
    }
    EXPECT_EQ(passed, static_cast<int>(labelled.size())) << name;
  }
}

TEST(PromptProbesTest, TheOppositeDirectionOrSideFails) {
  const auto clips = Clips();
  const std::map<std::string, std::vector<std::string>> opposites = {
      {"walk_forward", {"walk_backward", "idle", "run"}},
      {"walk_backward", {"walk_forward"}},
      {"sidestep_left", {"sidestep_right", "walk_forward"}},
      {"sidestep_right", {"sidestep_left"}},
      {"turn_left", {"turn_right", "spin_counterclockwise"}},
      {"turn_right", {"turn_left"}},
      {"spin_clockwise", {"spin_counterclockwise", "turn_right"}},
      {"spin_counterclockwise", {"spin_clockwise"}},
      {"curve_left", {"curve_right", "walk_forward"}},
      {"curve_right", {"curve_left"}},
      {"jump_in_place", {"jump_forward", "squat", "idle"}},
      {"jump_forward", {"jump_backward", "jump_in_place"}},
      {"squat", {"crouch", "jump_in_place", "idle"}},
      {"wave_right", {"wave_left", "wave_both", "raise_one_arm"}},
      {"wave_left", {"wave_right", "wave_both"}},
      {"kick_left", {"kick_right", "walk_forward"}},
      {"kick_right", {"kick_left"}},
      {"clap", {"idle", "wave_both"}},
      {"idle", {"walk_forward", "wave_right", "squat", "turn_left"}},
  };
  std::map<std::string, const std::vector<Labelled>*> by_name;
  for (const auto& [name, c] : clips) {
    if (by_name.count(name) == 0) by_name[name] = &c;
  }
  for (const auto& [probe, others] : opposites) {
    for (const std::string& other : others) {
      int passed = 0;
      for (const Labelled& clip : *by_name.at(other)) {
        PromptPart part = Part(probe);
        passed += ProbePromptPart(part, Synthesize(clip), 30.0).success ? 1 : 0;
      }
      EXPECT_LE(passed, 1) << "the " << probe << " probe passed " << passed << " " << other
                           << " clips";
    }
  }
}

TEST(PromptProbesTest, StatedAmountsAreChecked) {
  TurnParams quarter;
  quarter.angle = kPi / 2;
  const std::vector<SmplPose> turn = Synthesize({"turn_in_place", quarter, Part("turn_left")});
  EXPECT_TRUE(ProbePromptPart(Part("turn_left", {{"angle_deg", "90"}}), turn, 30).success);
  EXPECT_TRUE(ProbePromptPart(Part("turn_left", {{"angle_deg", "110"}}), turn, 30).success);
  EXPECT_FALSE(ProbePromptPart(Part("turn_left", {{"angle_deg", "180"}}), turn, 30).success);
  EXPECT_FALSE(ProbePromptPart(Part("turn_left", {{"angle_deg", "45"}}), turn, 30).success);
  JumpParams three;
  three.count = 3;
  const std::vector<SmplPose> jumps = Synthesize({"jump_in_place", three, Part("jump_in_place")});
  EXPECT_TRUE(ProbePromptPart(Part("jump_in_place", {{"count", "3"}}), jumps, 30).success);
  EXPECT_TRUE(ProbePromptPart(Part("jump_in_place", {{"count", "2"}}), jumps, 30).success);
  EXPECT_FALSE(ProbePromptPart(Part("jump_in_place", {{"count", "5"}}), jumps, 30).success);
  EXPECT_FALSE(ProbePromptPart(Part("jump_in_place", {{"count", "1"}}), jumps, 30).success);
  LocomotionParams walk;
  walk.speed = 1.2;
  walk.duration = 5.0;
  const std::vector<SmplPose> walked = Synthesize({"walk_forward", walk, Part("walk_forward")});
  const double metres = MeasureMotion(walked, 30).advance;
  char near[32], far[32];
  std::snprintf(near, sizeof(near), "%.1f", metres * 1.2);
  std::snprintf(far, sizeof(far), "%.1f", metres * 2.0);
  EXPECT_TRUE(ProbePromptPart(Part("walk_forward", {{"distance_m", near}}), walked, 30).success);
  EXPECT_FALSE(ProbePromptPart(Part("walk_forward", {{"distance_m", far}}), walked, 30).success);
  EXPECT_FALSE(ProbePromptPart(Part("walk_forward"), {}, 30).success);
  EXPECT_FALSE(ProbePromptPart(Part("moonwalk"), walked, 30).success);
}

std::vector<SmplPose> Synthesize(const std::vector<SegmentSpec>& segments) {
  ClipSpec spec;
  spec.segments = segments;
  return SynthesizeClip(spec).poses;
}

HeldOutPrompt Composition(const std::string& kind, std::vector<PromptPart> parts) {
  HeldOutPrompt prompt;
  prompt.family = kind;
  prompt.parts = std::move(parts);
  return prompt;
}

TEST(PromptProbesTest, ASequencePassesWhenItsPartsComeInOrder) {
  LocomotionParams walk;
  walk.duration = 4.0;
  walk.stop_at_end = true;
  TurnParams left;
  left.angle = kPi / 2;
  const std::vector<SmplPose> poses = Synthesize({{"walk_forward", walk}, {"turn_in_place", left}});
  const ProbeResult in_order = ProbePrompt(
      Composition("sequence", {Part("walk_forward"), Part("turn_left", {{"angle_deg", "90"}})}),
      poses, 30);
  EXPECT_TRUE(in_order.success) << in_order.detail;
  EXPECT_FALSE(
      ProbePrompt(Composition("sequence", {Part("turn_left"), Part("walk_forward")}), poses, 30)
          .success);
  EXPECT_FALSE(
      ProbePrompt(Composition("sequence", {Part("walk_forward"), Part("turn_right")}), poses, 30)
          .success);
  EXPECT_FALSE(ProbePrompt(Composition("sequence", {Part("walk_forward"), Part("turn_left"),
                                                    Part("jump_in_place")}),
                           poses, 30)
                   .success);
  // A single family through ProbePrompt is its part's probe.
  HeldOutPrompt single;
  single.family = "turn_left";
  EXPECT_FALSE(ProbePrompt(single, poses, 30).success) << "it walked over a metre first";
}

// `base` with the arms (shoulder to wrist) of `arms`, turned with the body: a layered motion.
std::vector<SmplPose> WithArmsOf(std::vector<SmplPose> base, const std::vector<SmplPose>& arms) {
  const std::vector<double> base_yaw = UnwrappedYaw(base), arms_yaw = UnwrappedYaw(arms);
  for (size_t i = 0; i < base.size() && i < arms.size(); ++i) {
    const Eigen::Matrix3d turn =
        Eigen::AngleAxisd(base_yaw[i] - arms_yaw[i], Eigen::Vector3d::UnitY()).toRotationMatrix();
    for (const auto& [shoulder, joints] :
         std::vector<std::pair<int, std::vector<int>>>{{16, {18, 20}}, {17, {19, 21}}}) {
      for (int j : joints) {
        base[i].positions[j] = base[i].positions[shoulder] +
                               turn * (arms[i].positions[j] - arms[i].positions[shoulder]);
      }
    }
  }
  return base;
}

TEST(PromptProbesTest, ASimultaneousCompositionNeedsBothPartsAtOnce) {
  LocomotionParams walk;
  walk.duration = 6.0;
  WaveParams wave;
  wave.hand = Side::kRight;
  wave.waves = 8;
  const std::vector<SmplPose> walking = Synthesize({{"walk_forward", walk}});
  const std::vector<SmplPose> waving = Synthesize({{"wave", wave}});
  const std::vector<SmplPose> both = WithArmsOf(walking, waving);
  const HeldOutPrompt walk_and_wave =
      Composition("simultaneous", {Part("walk_forward"), Part("wave_right")});
  const ProbeResult layered = ProbePrompt(walk_and_wave, both, 30);
  EXPECT_TRUE(layered.success) << layered.detail;
  EXPECT_FALSE(ProbePrompt(walk_and_wave, walking, 30).success) << "no wave";
  EXPECT_FALSE(ProbePrompt(walk_and_wave, waving, 30).success) << "no walk";
  EXPECT_FALSE(
      ProbePrompt(Composition("simultaneous", {Part("walk_forward"), Part("wave_left")}), both, 30)
          .success);
  // Standing while waving: the idle part ignores the arms.
  EXPECT_TRUE(
      ProbePrompt(Composition("simultaneous", {Part("idle"), Part("wave_right")}), waving, 30)
          .success);
  EXPECT_FALSE(ProbePromptPart(Part("idle"), waving, 30).success) << "alone, idle sees the wave";
}

}  // namespace
}  // namespace kinema::model
