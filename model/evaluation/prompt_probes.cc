#include "model/evaluation/prompt_probes.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <map>
#include <string>

namespace kinema::model {
namespace {

double Number(const PromptPart& part, const char* key, double fallback) {
  const auto it = part.params.find(key);
  return it == part.params.end() ? fallback : std::atof(it->second.c_str());
}

bool Has(const PromptPart& part, const char* key) { return part.params.count(key) > 0; }

bool Is(const PromptPart& part, const char* key, const char* value) {
  const auto it = part.params.find(key);
  return it != part.params.end() && it->second == value;
}

bool Within(double value, double target, double relative) {
  return std::abs(value - target) <= relative * target;
}

// A count stated (within one), or at least `least` when none is.
bool CountMatches(const PromptPart& part, int measured, int least) {
  if (!Has(part, "count")) return measured >= least;
  return std::abs(measured - static_cast<int>(Number(part, "count", 0))) <= 1;
}

// A distance stated (distance_m, or steps of `step_m`) within 40 %, or at least `least` m.
bool DistanceMatches(const PromptPart& part, double travelled, double least, double step_m) {
  if (Has(part, "distance_m")) return Within(travelled, Number(part, "distance_m", 0), 0.4);
  if (Has(part, "steps")) return Within(travelled, Number(part, "steps", 0) * step_m, 0.4);
  return travelled >= least;
}

std::string Describe(const MotionMeasures& m) {
  char text[400];
  std::snprintf(text, sizeof(text),
                "advance %+.2f m, lateral %+.2f m, path %.2f m, speed %.2f m/s, heading %+.0f deg "
                "(extreme %.0f), pelvis +%.2f/-%.2f m, jumps %d, dips %d, claps %d, kicks L%d "
                "R%d, punches L%d R%d, raised L%.1f R%.1f s, swings L%d R%d, reach ahead L%.1f "
                "R%.1f up L%.1f R%.1f out L%.1f R%.1f s",
                m.advance, m.lateral, m.path_length, m.moving_speed, m.heading_change,
                m.heading_extreme, m.rise, m.drop, m.jumps, m.dips, m.claps, m.kicks[0], m.kicks[1],
                m.punches[0], m.punches[1], m.raised_s[0], m.raised_s[1], m.swings[0], m.swings[1],
                m.reach_forward_s[0], m.reach_forward_s[1], m.reach_up_s[0], m.reach_up_s[1],
                m.reach_out_s[0], m.reach_out_s[1]);
  return text;
}

struct Rule {
  const char* words;
  // Whether the measures satisfy the part; `value` receives the main measure.
  bool (*judge)(const PromptPart& part, const MotionMeasures& m, double* value);
};

bool InPlace(const MotionMeasures& m, double metres) { return m.displacement < metres; }
bool Steady(const MotionMeasures& m) { return m.heading_extreme < 45.0; }

bool Waves(const MotionMeasures& m, int side) {
  return m.waving[side] >= 0.3 && m.swings[side] >= 2;
}
bool Raised(const MotionMeasures& m, int side) { return m.raised_s[side] >= 0.5; }
bool Reaches(const MotionMeasures& m, int side, const std::string& direction) {
  constexpr double kHeld = 0.3;
  if (direction == "forward") return m.reach_forward_s[side] >= kHeld;
  if (direction == "up") return m.reach_up_s[side] >= kHeld;
  if (direction == "left" || direction == "right") return m.reach_out_s[side] >= kHeld;
  return m.reach_forward_s[side] >= kHeld || m.reach_up_s[side] >= kHeld;
}

// The rules of walking, jogging, running and side steps.
void AddLocomotionRules(std::map<std::string, Rule>* rules) {
  rules->insert({
      {"walk_forward",
       {"advances >= 1 m (a stated distance within 40 %, a step 0.6 m), at most 2.2 m/s, heading "
        "within 45 deg",
        [](const PromptPart& p, const MotionMeasures& m, double* v) {
          *v = m.advance;
          return DistanceMatches(p, m.advance, 1.0, 0.6) && m.moving_speed <= 2.2 && Steady(m);
        }}},
      {"walk_backward",
       {"goes back >= 0.7 m (a stated distance within 40 %, a step 0.45 m), heading within 45 deg",
        [](const PromptPart& p, const MotionMeasures& m, double* v) {
          *v = -m.advance;
          return DistanceMatches(p, -m.advance, 0.7, 0.45) && Steady(m);
        }}},
      {"sidestep_left",
       {"moves >= 0.4 m to the left, more sideways than forward or back, heading within 45 deg",
        [](const PromptPart& p, const MotionMeasures& m, double* v) {
          *v = m.lateral;
          return DistanceMatches(p, m.lateral, 0.4, 0.4) &&
                 std::abs(m.advance) < 0.5 * std::abs(m.lateral) + 0.2 && Steady(m);
        }}},
      {"sidestep_right",
       {"moves >= 0.4 m to the right, more sideways than forward or back, heading within 45 deg",
        [](const PromptPart& p, const MotionMeasures& m, double* v) {
          *v = -m.lateral;
          return DistanceMatches(p, -m.lateral, 0.4, 0.4) &&
                 std::abs(m.advance) < 0.5 * std::abs(m.lateral) + 0.2 && Steady(m);
        }}},
      {"jog",
       {"advances >= 2 m at 1.7-3.3 m/s (a stated distance within 40 %)",
        [](const PromptPart& p, const MotionMeasures& m, double* v) {
          *v = m.moving_speed;
          return DistanceMatches(p, m.advance, 2.0, 1.0) && m.moving_speed >= 1.7 &&
                 m.moving_speed <= 3.3;
        }}},
      {"run",
       {"advances >= 2 m at >= 2.7 m/s (a stated distance within 40 %)",
        [](const PromptPart& p, const MotionMeasures& m, double* v) {
          *v = m.moving_speed;
          return DistanceMatches(p, m.advance, 2.0, 1.2) && m.moving_speed >= 2.7 &&
                 m.moving_speed <= 10.0;
        }}},
      {"curve_left",
       {"walks >= 1.5 m and ends >= 1 m away, the heading turning left 30-330 deg",
        [](const PromptPart&, const MotionMeasures& m, double* v) {
          *v = m.heading_change;
          return m.path_length >= 1.5 && m.displacement >= 1.0 && *v >= 30.0 && *v <= 330.0;
        }}},
      {"curve_right",
       {"walks >= 1.5 m and ends >= 1 m away, the heading turning right 30-330 deg",
        [](const PromptPart&, const MotionMeasures& m, double* v) {
          *v = -m.heading_change;
          return m.path_length >= 1.5 && m.displacement >= 1.0 && *v >= 30.0 && *v <= 330.0;
        }}},
      {"circle",
       {"walks >= 3 m while the heading turns >= 240 deg either way",
        [](const PromptPart&, const MotionMeasures& m, double* v) {
          *v = std::abs(m.heading_change);
          return m.path_length >= 3.0 && *v >= 240.0;
        }}},
  });
}

// The rules of turns and spins.
void AddTurnRules(std::map<std::string, Rule>* rules) {
  rules->insert({
      {"turn_left",
       {"heading turns left 45-200 deg (a stated angle within 30 deg), in place (< 1 m)",
        [](const PromptPart& p, const MotionMeasures& m, double* v) {
          *v = m.heading_change;
          const bool angle = Has(p, "angle_deg")
                                 ? std::abs(m.heading_change - Number(p, "angle_deg", 0)) <= 30.0
                                 : m.heading_change >= 45.0 && m.heading_change <= 200.0;
          return angle && InPlace(m, 1.0);
        }}},
      {"turn_right",
       {"heading turns right 45-200 deg (a stated angle within 30 deg), in place (< 1 m)",
        [](const PromptPart& p, const MotionMeasures& m, double* v) {
          *v = -m.heading_change;
          const bool angle = Has(p, "angle_deg")
                                 ? std::abs(-m.heading_change - Number(p, "angle_deg", 0)) <= 30.0
                                 : -m.heading_change >= 45.0 && -m.heading_change <= 200.0;
          return angle && InPlace(m, 1.0);
        }}},
      {"turn_around",
       {"heading turns 150-210 deg either way, in place (< 1 m)",
        [](const PromptPart&, const MotionMeasures& m, double* v) {
          *v = std::abs(m.heading_change);
          return *v >= 150.0 && *v <= 210.0 && InPlace(m, 1.0);
        }}},
      {"spin_clockwise",
       {"heading turns right >= 300 deg (turns N: >= 360 N - 60), in place (< 1 m)",
        [](const PromptPart& p, const MotionMeasures& m, double* v) {
          *v = -m.heading_change;
          return *v >= 360.0 * Number(p, "turns", 1) - 60.0 && InPlace(m, 1.0);
        }}},
      {"spin_counterclockwise",
       {"heading turns left >= 300 deg (turns N: >= 360 N - 60), in place (< 1 m)",
        [](const PromptPart& p, const MotionMeasures& m, double* v) {
          *v = m.heading_change;
          return *v >= 360.0 * Number(p, "turns", 1) - 60.0 && InPlace(m, 1.0);
        }}},
  });
}

// The rules of jumps, squats, crouches, kicks and standing.
void AddBodyRules(std::map<std::string, Rule>* rules) {
  rules->insert({
      {"jump_in_place",
       {"the pelvis rises >= 6 cm (jumps counted within one), in place (< 0.4 m)",
        [](const PromptPart& p, const MotionMeasures& m, double* v) {
          *v = m.jumps;
          return m.rise >= 0.06 && m.rise <= 1.0 && CountMatches(p, m.jumps, 1) && InPlace(m, 0.4);
        }}},
      {"jump_forward",
       {"the pelvis rises >= 6 cm and lands >= 25 cm ahead (jumps counted within one)",
        [](const PromptPart& p, const MotionMeasures& m, double* v) {
          *v = m.advance;
          return m.rise >= 0.06 && m.rise <= 1.0 && m.advance >= 0.25 &&
                 CountMatches(p, m.jumps, 1);
        }}},
      {"jump_backward",
       {"the pelvis rises >= 6 cm and lands >= 15 cm back",
        [](const PromptPart&, const MotionMeasures& m, double* v) {
          *v = -m.advance;
          return m.rise >= 0.06 && m.rise <= 1.0 && -m.advance >= 0.15;
        }}},
      {"jump_sideways",
       {"the pelvis rises >= 6 cm and lands >= 15 cm to a side",
        [](const PromptPart&, const MotionMeasures& m, double* v) {
          *v = std::abs(m.lateral);
          return m.rise >= 0.06 && m.rise <= 1.0 && *v >= 0.15;
        }}},
      {"squat",
       {"the pelvis drops >= 18 cm and comes back up, at the bottom < 1.3 s, no jump (squats "
        "counted within one), in place",
        [](const PromptPart& p, const MotionMeasures& m, double* v) {
          *v = m.drop;
          return m.drop >= 0.18 && m.end_drop < 0.12 && m.bottom_hold_s < 1.3 && m.rise < 0.05 &&
                 CountMatches(p, m.dips, 1) && InPlace(m, 0.5);
        }}},
      {"crouch",
       {"the pelvis drops >= 25 cm and stays at the bottom >= 1.3 s, in place",
        [](const PromptPart&, const MotionMeasures& m, double* v) {
          *v = m.bottom_hold_s;
          return m.drop >= 0.25 && m.bottom_hold_s >= 1.3 && InPlace(m, 0.5);
        }}},
      {"kick_left",
       {"the left ankle 25 cm up and 25 cm ahead of the pelvis (kicks counted within one)",
        [](const PromptPart& p, const MotionMeasures& m, double* v) {
          *v = m.kicks[0];
          return CountMatches(p, m.kicks[0], 1) && m.kicks[0] >= 1 && InPlace(m, 0.6);
        }}},
      {"kick_right",
       {"the right ankle 25 cm up and 25 cm ahead of the pelvis (kicks counted within one)",
        [](const PromptPart& p, const MotionMeasures& m, double* v) {
          *v = m.kicks[1];
          return CountMatches(p, m.kicks[1], 1) && m.kicks[1] >= 1 && InPlace(m, 0.6);
        }}},
      {"idle",
       {"stays within 0.3 m, heading within 30 deg, pelvis within 10 cm, no arm raised",
        [](const PromptPart&, const MotionMeasures& m, double* v) {
          *v = m.displacement;
          return InPlace(m, 0.3) && m.heading_extreme < 30.0 && m.rise < 0.10 && m.drop < 0.10 &&
                 !Raised(m, 0) && !Raised(m, 1);
        }}},
  });
}

// The rules of the arms.
void AddArmRules(std::map<std::string, Rule>* rules) {
  rules->insert({
      {"wave_right",
       {"the right wrist above the shoulder >= 30 % of frames with >= 2 sideways reversals; the "
        "left hand does not wave",
        [](const PromptPart&, const MotionMeasures& m, double* v) {
          *v = m.swings[1];
          return Waves(m, 1) && !Waves(m, 0) && InPlace(m, 0.5);
        }}},
      {"wave_left",
       {"the left wrist above the shoulder >= 30 % of frames with >= 2 sideways reversals; the "
        "right hand does not wave",
        [](const PromptPart&, const MotionMeasures& m, double* v) {
          *v = m.swings[0];
          return Waves(m, 0) && !Waves(m, 1) && InPlace(m, 0.5);
        }}},
      {"wave_both",
       {"both wrists above the shoulders >= 30 % of frames, each with >= 2 sideways reversals",
        [](const PromptPart&, const MotionMeasures& m, double* v) {
          *v = std::min(m.swings[0], m.swings[1]);
          return Waves(m, 0) && Waves(m, 1) && InPlace(m, 0.5);
        }}},
      {"raise_one_arm",
       {"one wrist (the stated one) held at shoulder height or above >= 0.5 s, the other not",
        [](const PromptPart& p, const MotionMeasures& m, double* v) {
          const int side = Is(p, "side", "left") ? 0 : 1;
          if (!Has(p, "side")) {
            *v = std::max(m.raised_s[0], m.raised_s[1]);
            return Raised(m, 0) != Raised(m, 1) && InPlace(m, 0.5);
          }
          *v = m.raised_s[side];
          return Raised(m, side) && !Raised(m, 1 - side) && InPlace(m, 0.5);
        }}},
      {"raise_both_arms",
       {"both wrists held at shoulder height or above >= 0.5 s",
        [](const PromptPart&, const MotionMeasures& m, double* v) {
          *v = std::min(m.raised_s[0], m.raised_s[1]);
          return Raised(m, 0) && Raised(m, 1) && InPlace(m, 0.5);
        }}},
      {"reach",
       {"a wrist held >= 0.3 s 30 cm ahead of its shoulder (or 30 cm above it, or 35 cm out to "
        "the stated side)",
        [](const PromptPart& p, const MotionMeasures& m, double* v) {
          const auto it = p.params.find("direction");
          const std::string direction = it == p.params.end() ? "" : it->second;
          *v = std::max({m.reach_forward_s[0], m.reach_forward_s[1], m.reach_up_s[0],
                         m.reach_up_s[1], m.reach_out_s[0], m.reach_out_s[1]});
          if (direction == "left") return Reaches(m, 0, direction) && InPlace(m, 0.5);
          if (direction == "right") return Reaches(m, 1, direction) && InPlace(m, 0.5);
          return (Reaches(m, 0, direction) || Reaches(m, 1, direction)) && InPlace(m, 0.5);
        }}},
      {"punch",
       {"a wrist (the stated one) 40 cm ahead of its shoulder near shoulder height (punches "
        "counted within one)",
        [](const PromptPart& p, const MotionMeasures& m, double* v) {
          const int total = Has(p, "side") ? m.punches[Is(p, "side", "left") ? 0 : 1]
                                           : m.punches[0] + m.punches[1];
          *v = total;
          return total >= 1 && CountMatches(p, total, 1) && InPlace(m, 0.6);
        }}},
      {"clap",
       {"the wrists close to 15 cm and part again (>= 2 claps, a stated count within one)",
        [](const PromptPart& p, const MotionMeasures& m, double* v) {
          *v = m.claps;
          return m.claps >= 1 && CountMatches(p, m.claps, 2) && InPlace(m, 0.5);
        }}},
  });
}

const std::map<std::string, Rule>& Rules() {
  static const auto* rules = [] {
    auto* all = new std::map<std::string, Rule>;
    AddLocomotionRules(all);
    AddTurnRules(all);
    AddBodyRules(all);
    AddArmRules(all);
    return all;
  }();
  return *rules;
}

}  // namespace

ProbeResult ProbePromptPart(const PromptPart& part, const std::vector<SmplPose>& poses, double fps,
                            PartRole role) {
  const auto rule = Rules().find(part.family);
  if (rule == Rules().end()) return {false, 0.0, "no probe for " + part.family};
  if (poses.empty()) return {false, 0.0, "no frames"};
  MotionMeasures m = MeasureMotion(poses, fps);
  // What the role ignores is cleared: no rule of an arm action reads the travel but through the
  // displacement, and no lower-body rule reads the arms but through raised_s.
  if (role == PartRole::kUpperBody) m.displacement = 0.0;
  if (role == PartRole::kLowerBody) m.raised_s[0] = m.raised_s[1] = 0.0;
  ProbeResult result;
  result.success = rule->second.judge(part, m, &result.value);
  result.detail = Describe(m);
  return result;
}

namespace {

std::vector<SmplPose> Stretch(const std::vector<SmplPose>& poses, size_t begin, size_t end) {
  return std::vector<SmplPose>(poses.begin() + begin, poses.begin() + end);
}

std::string Seconds(size_t frame, double fps) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.1f s", frame / fps);
  return text;
}

// The first split into parts.size() stretches (>= 1 s, on a 0.5 s grid) where each part passes.
ProbeResult ProbeSequence(const std::vector<PromptPart>& parts, const std::vector<SmplPose>& poses,
                          double fps) {
  const size_t step = std::max<size_t>(1, static_cast<size_t>(std::lround(0.5 * fps)));
  const size_t least = static_cast<size_t>(std::lround(fps));
  std::vector<size_t> bounds = {0};
  // Depth-first over the split points; parts.size() is 2 or 3, the grid a few dozen points.
  std::function<bool(size_t)> split = [&](size_t part) -> bool {
    const size_t begin = bounds.back();
    if (part + 1 == parts.size()) {
      if (poses.size() < begin + least) return false;
      return ProbePromptPart(parts[part], Stretch(poses, begin, poses.size()), fps).success;
    }
    for (size_t end = begin + least; end + least <= poses.size(); end += step) {
      if (!ProbePromptPart(parts[part], Stretch(poses, begin, end), fps).success) continue;
      bounds.push_back(end);
      if (split(part + 1)) return true;
      bounds.pop_back();
    }
    return false;
  };
  if (!split(0)) return {false, 0.0, "no split of the motion where every part passes in order"};
  std::string detail = "parts in order, from";
  for (size_t b : bounds) detail += " " + Seconds(b, fps);
  return {true, static_cast<double>(parts.size()), detail};
}

// A window (>= 2 s, on a 0.5 s grid) where both parts pass.
ProbeResult ProbeSimultaneous(const std::vector<PromptPart>& parts,
                              const std::vector<SmplPose>& poses, double fps) {
  const size_t step = std::max<size_t>(1, static_cast<size_t>(std::lround(0.5 * fps)));
  const size_t least = static_cast<size_t>(std::lround(2.0 * fps));
  // Longest windows first: the whole motion is the likeliest.
  for (size_t length = poses.size(); length >= least && length <= poses.size();
       length = length > step ? length - step : 0) {
    for (size_t begin = 0; begin + length <= poses.size(); begin += step) {
      const std::vector<SmplPose> window = Stretch(poses, begin, begin + length);
      if (ProbePromptPart(parts[0], window, fps, PartRole::kLowerBody).success &&
          ProbePromptPart(parts[1], window, fps, PartRole::kUpperBody).success) {
        return {true, length / fps,
                "both parts from " + Seconds(begin, fps) + " to " + Seconds(begin + length, fps)};
      }
    }
  }
  return {false, 0.0, "no window of 2 s or more where both parts pass"};
}

}  // namespace

ProbeResult ProbePrompt(const HeldOutPrompt& prompt, const std::vector<SmplPose>& poses,
                        double fps) {
  if (prompt.family == "sequence") return ProbeSequence(prompt.parts, poses, fps);
  if (prompt.family == "simultaneous") return ProbeSimultaneous(prompt.parts, poses, fps);
  return ProbePromptPart({prompt.family, prompt.params}, poses, fps);
}

std::string PromptProbeRule(const std::string& family) {
  const auto rule = Rules().find(family);
  return rule == Rules().end() ? "" : rule->second.words;
}

}  // namespace kinema::model
