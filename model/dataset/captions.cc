#include "model/dataset/captions.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "model/dataset/curves.h"
#include "model/reading/canonical_caption.h"

namespace kinema::model {
namespace {

using synthesis::kPi;

using Phrases = std::vector<std::string>;

std::string Side(bool left) { return left ? "left" : "right"; }

std::string SideOf(kinema::model::Side side) {
  return side == kinema::model::Side::kLeft ? "left" : "right";
}

// "once", "twice", "three times", ... (train may also say "two times"); with `digits` "once",
// "2 times", "3 times".
std::string Times(int n, Rng& rng, bool digits) {
  if (n == 1) return "once";
  if (digits) return std::to_string(n) + " times";
  if (n == 2) return rng.Bernoulli(0.7) ? "twice" : "two times";
  return CaptionNumber(n) + " times";
}

// "three", or "3" with `digits`.
std::string Number(int n, bool digits) { return digits ? std::to_string(n) : CaptionNumber(n); }

// " once" is usually left out for a single action.
std::string CountSuffix(int n, Rng& rng, bool digits) {
  if (n == 1) return rng.Bernoulli(0.3) ? " once" : "";
  return " " + Times(n, rng, digits);
}

// The angle to the nearest 45 degrees: "ninety degrees", or "90 degrees" with `digits`.
std::string AngleWords(double radians, bool digits) {
  const double deg = std::abs(radians) * 180.0 / kPi;
  const int rounded = static_cast<int>(std::lround(deg / 45.0)) * 45;
  return digits ? std::to_string(rounded) + " degrees" : CaptionAngle(rounded);
}

// A spin to the nearest half turn: "half a turn", "one full turn", ...; with `digits` the degrees
// of that many half turns ("180 degrees", "360 degrees", "540 degrees", "720 degrees").
std::string SpinWords(double radians, Rng& rng, bool digits) {
  const double turns = std::abs(radians) / (2.0 * kPi);
  if (digits) {
    const long half_turns = std::clamp(std::lround(2.0 * turns), 1L, 4L);
    return std::to_string(180 * half_turns) + " degrees";
  }
  if (turns < 0.75) return rng.Bernoulli(0.5) ? "half a turn" : "halfway around";
  if (turns < 1.25) return rng.Bernoulli(0.5) ? "one full turn" : "a full circle";
  if (turns < 1.75) return "one and a half turns";
  return rng.Bernoulli(0.5) ? "two full turns" : "twice around";
}

Phrases Idle(const IdleParams& p, bool train) {
  if (train) {
    Phrases out = {"stands still", "stands in place", "stands and shifts their weight",
                   "stands idle",  "stands relaxed",  "is standing still"};
    if (p.look_amplitude > 0.2) out.push_back("stands and looks around");
    return out;
  }
  return {"remains stationary", "waits on the spot", "idles without moving away"};
}

std::string PaceAdverb(double speed, Rng& rng, bool train) {
  if (speed < 1.0) {
    if (!train) return rng.Bernoulli(0.5) ? " at a leisurely pace" : " unhurriedly";
    const char* kSlow[] = {" slowly", " at a slow pace", " slowly"};
    return kSlow[rng.UniformInt(3)];
  }
  if (speed < 1.55) {
    if (!train) return rng.Bernoulli(0.5) ? "" : " at an ordinary pace";
    const char* kNormal[] = {"", " at a normal pace", " at a steady pace"};
    return kNormal[rng.UniformInt(3)];
  }
  if (!train) return rng.Bernoulli(0.5) ? " briskly" : " hurriedly";
  const char* kFast[] = {" quickly", " fast", " at a fast pace"};
  return kFast[rng.UniformInt(3)];
}

Phrases Locomotion(const LocomotionParams& p, Rng& rng, bool train) {
  Phrases out;
  const std::string stop =
      p.stop_at_end
          ? (train ? (rng.Bernoulli(0.5) ? " and stops" : " and then stops") : " before halting")
          : "";
  const bool left_turn = p.turn_rate > 0.0;
  switch (p.path) {
    case PathShape::kCurve: {
      const std::string s = Side(left_turn);
      if (train) {
        out = {"walks forward and curves to the " + s, "walks in a curve to the " + s,
               "walks forward while turning " + s, "walks along a curve to the " + s,
               "walks and gradually turns to the " + s};
      } else {
        out = {"veers " + s + " while walking", "walks in an arc toward the " + s};
      }
      for (auto& phrase : out) phrase += stop;
      return out;
    }
    case PathShape::kCircle: {
      const std::string s = Side(left_turn);
      const std::string wise = left_turn ? "counter-clockwise" : "clockwise";
      if (train) {
        out = {"walks in a circle", "walks in a circle to the " + s, "walks around in a circle",
               "walks in a " + wise + " circle", "walks in a circle " + wise};
      } else {
        out = {"circles around on foot", "walks a full loop " + wise};
      }
      for (auto& phrase : out) phrase += stop;
      return out;
    }
    case PathShape::kStraight:
      break;
  }
  if (p.gait == Gait::kJog) {
    out = train ? Phrases{"jogs forward", "jogs", "is jogging forward", "runs slowly forward",
                          "jogs straight ahead"}
                : Phrases{"trots forward", "goes for a light jog"};
  } else if (p.gait == Gait::kRun) {
    out = train ? Phrases{"runs forward", "runs", "runs fast", "is running forward",
                          "runs straight ahead"}
                : Phrases{"dashes forward", "races ahead"};
  } else {
    const std::string adv = PaceAdverb(p.speed, rng, train);
    switch (p.direction) {
      case TravelDirection::kForward:
        out = train ? Phrases{"walks forward" + adv, "walks straight ahead" + adv,
                              "is walking forward" + adv, "walks ahead" + adv,
                              "walks straight forward" + adv}
                    : Phrases{"strolls forward" + adv, "advances on foot" + adv,
                              "paces forward" + adv};
        break;
      case TravelDirection::kBackward:
        out = train ? Phrases{"walks backward" + adv, "walks backwards" + adv,
                              "moves backward" + adv, "is walking backwards" + adv}
                    : Phrases{"retreats backward" + adv, "backs up" + adv};
        break;
      case TravelDirection::kLeft:
      case TravelDirection::kRight: {
        const std::string s = Side(p.direction == TravelDirection::kLeft);
        out = train ? Phrases{"walks sideways to the " + s, "walks to the " + s + " sideways",
                              "moves sideways to the " + s, "walks sideways toward the " + s}
                    : Phrases{"shuffles sideways to the " + s, "travels laterally to the " + s};
        break;
      }
    }
  }
  for (auto& phrase : out) phrase += stop;
  return out;
}

Phrases Turn(const TurnParams& p, Rng& rng, bool train, bool digits) {
  const std::string s = Side(p.angle > 0.0);
  const double deg = std::abs(p.angle) * 180.0 / kPi;
  if (p.spin) {
    const std::string wise = p.angle > 0.0 ? "counter-clockwise" : "clockwise";
    const std::string amount = SpinWords(p.angle, rng, digits);
    if (train) {
      Phrases out = {"spins around " + amount, "spins " + wise, "spins " + amount + " to the " + s,
                     "spins around " + wise + " " + amount, "does a spin to the " + s};
      if (digits) out.push_back("spins " + amount);
      return out;
    }
    return {"twirls around " + amount, "pirouettes " + wise};
  }
  const std::string angle = AngleWords(p.angle, digits);
  if (train) {
    Phrases out = {"turns to the " + s, "turns to the " + s + " " + angle,
                   "turns " + s + " " + angle, "turns " + angle + " to the " + s};
    if (deg > 160.0) {
      out.push_back("turns around");
      out.push_back("turns around to the " + s);
      if (digits) out.push_back("turns " + angle);
    } else if (deg > 70.0 && deg < 110.0) {
      out.push_back("makes a quarter turn to the " + s);
    }
    return out;
  }
  return {"rotates " + angle + " to the " + s, "pivots to the " + s, "swivels " + s + " " + angle,
          "pivots " + s + " " + angle, "rotates to the " + s};
}

Phrases Jump(const JumpParams& p, Rng& rng, bool train, bool digits) {
  const std::string n = CountSuffix(p.count, rng, digits);
  const std::string high = p.height > 0.22 && rng.Bernoulli(0.5) ? " high" : "";
  if (p.distance < 0.1) {
    return train ? Phrases{"jumps" + high + n, "jumps up and down" + n, "jumps in place" + n,
                           "hops in place" + n, "jumps on the spot" + n}
                 : Phrases{"leaps in place" + n, "bounces up and down" + n};
  }
  const double dir = synthesis::WrapAngle(p.direction);
  if (std::abs(dir) < 0.6) {
    return train ? Phrases{"jumps forward" + n, "hops forward" + n, "jumps ahead" + n,
                           "jumps forward with both feet" + n}
                 : Phrases{"leaps forward" + n, "bounds forward" + n};
  }
  if (std::abs(dir) > 2.5) {
    return train ? Phrases{"jumps backward" + n, "hops backward" + n, "jumps back" + n,
                           "jumps backwards" + n}
                 : Phrases{"leaps backward" + n, "bounds backward" + n};
  }
  const std::string s = Side(dir > 0.0);
  return train ? Phrases{"jumps to the " + s + n, "hops to the " + s + n,
                         "jumps sideways to the " + s + n, "jumps to their " + s + n}
               : Phrases{"leaps to the " + s + n, "bounds sideways to the " + s + n};
}

Phrases Squat(const SquatParams& p, Rng& rng, bool train, bool digits) {
  const std::string n = CountSuffix(p.count, rng, digits);
  const std::string squats = p.count == 1 ? "a squat" : Number(p.count, digits) + " squats";
  if (train) {
    Phrases out = {"squats" + n, "squats down and stands back up" + n, "does " + squats,
                   "bends the knees into a squat" + n, "squats down" + n};
    if (p.arms_forward) out.push_back("squats with the arms held out in front" + n);
    return out;
  }
  return {"performs " + squats, "drops into a squat" + n};
}

Phrases Crouch(const CrouchParams& p, bool train) {
  if (train) {
    Phrases out = {"crouches down", "crouches down and stands back up",
                   "crouches low and then stands up", "squats down low and holds the position",
                   "crouches down for a moment"};
    if (p.hands_on_knees) out.push_back("crouches with the hands on the knees");
    return out;
  }
  return {"hunkers down", "ducks down low and rises again"};
}

std::string HandWords(kinema::model::Side side) {
  if (side == kinema::model::Side::kBoth) return "both hands";
  return "the " + SideOf(side) + " hand";
}

Phrases Wave(const WaveParams& p, bool train) {
  const std::string hand = HandWords(p.hand);
  const bool both = p.hand == kinema::model::Side::kBoth;
  if (train) {
    Phrases out = {"waves with " + hand, "waves " + hand, "raises " + hand + " and waves",
                   "waves hello with " + hand};
    if (p.overhead) out.push_back("waves " + hand + " above the head");
    if (!both) out.push_back("waves with the " + SideOf(p.hand) + " arm");
    return out;
  }
  return {"greets with a wave of " + hand, "signals hello with " + hand, "beckons with " + hand,
          "gives a wave with " + hand};
}

Phrases RaiseArms(const RaiseArmsParams& p, Rng& rng, bool train, bool digits) {
  const std::string arm =
      p.arms == kinema::model::Side::kBoth ? "both arms" : "the " + SideOf(p.arms) + " arm";
  const std::string n = p.count > 1 ? " " + Times(p.count, rng, digits) : "";
  Phrases out;
  switch (p.style) {
    case RaiseStyle::kForward:
      out = train ? Phrases{"raises " + arm + " forward", "lifts " + arm + " to shoulder height",
                            "raises " + arm + " in front of the body",
                            "holds " + arm + " out in front"}
                  : Phrases{"elevates " + arm + " to the front",
                            "brings " + arm + " up level with the chest"};
      break;
    case RaiseStyle::kSideways:
      out = train ? Phrases{"raises " + arm + " to the side", "lifts " + arm + " out to the side",
                            "raises " + arm + " sideways", "holds " + arm + " out to the side"}
                  : Phrases{"elevates " + arm + " laterally", "spreads " + arm + " wide"};
      break;
    case RaiseStyle::kOverhead:
      out = train ? Phrases{"raises " + arm + " above the head", "raises " + arm + " up",
                            "lifts " + arm + " overhead", "puts " + arm + " up over the head"}
                  : Phrases{"elevates " + arm + " overhead", "thrusts " + arm + " into the air"};
      break;
  }
  for (auto& phrase : out) phrase += n;
  return out;
}

Phrases Reach(const ReachParams& p, bool train) {
  const std::string hand = HandWords(p.hand);
  const std::string where = p.height < 1.0 ? " and down" : p.height > 1.35 ? " and up" : "";
  if (train) {
    return {"reaches forward" + where + " with " + hand, "reaches out in front with " + hand,
            "extends " +
                (p.hand == kinema::model::Side::kBoth ? std::string("both arms")
                                                      : "the " + SideOf(p.hand) + " arm") +
                " forward",
            "reaches forward" + where, "reaches for something in front with " + hand};
  }
  return {"stretches forward to grab something with " + hand,
          "extends a hand forward to grasp an object"};
}

Phrases Kick(const KickParams& p, Rng& rng, bool train, bool digits) {
  const std::string s = SideOf(p.leg);
  const std::string n = CountSuffix(p.count, rng, digits);
  const std::string high = p.height > 0.75 ? " high" : "";
  if (train) {
    Phrases out = {
        "kicks" + high + " with the " + s + " leg" + n, "kicks forward with the " + s + " foot" + n,
        "kicks the " + s + " leg forward" + n, "kicks" + high + " with the " + s + " foot" + n};
    if (p.count == 1) out.push_back("does a " + s + " kick");
    return out;
  }
  return {"boots something with the " + s + " foot" + n, "delivers a " + s + " kick" + n};
}

Phrases Punch(const PunchParams& p, Rng& rng, bool train, bool digits) {
  const std::string n = CountSuffix(p.count, rng, digits);
  if (p.hand == kinema::model::Side::kBoth) {
    return train ? Phrases{"throws punches with both hands", "punches alternating left and right",
                           "punches with both fists" + n, "punches forward with both hands"}
                 : Phrases{"jabs with alternating fists", "strikes forward left and right"};
  }
  const std::string s = SideOf(p.hand);
  const std::string punches = p.count == 1 ? "a punch" : Number(p.count, digits) + " punches";
  return train ? Phrases{"punches forward with the " + s + " hand" + n,
                         "punches with the " + s + " fist" + n,
                         "throws " + punches + " with the " + s + " hand", "punches" + n}
               : Phrases{"jabs forward with the " + s + " fist" + n,
                         "strikes forward with the " + s + " fist" + n};
}

Phrases Clap(const ClapParams& p, Rng& rng, bool train, bool digits) {
  const std::string n = CountSuffix(p.count, rng, digits);
  if (train) {
    Phrases out = {"claps" + n, "claps the hands" + n, "claps their hands" + n,
                   "claps the hands together" + n};
    out.push_back(p.overhead ? "claps the hands above the head" : "claps in front of the chest");
    return out;
  }
  return {"applauds", "gives a round of applause"};
}

Phrases Sidestep(const SidestepParams& p, Rng& rng, bool train, bool digits) {
  const std::string s = p.direction == TravelDirection::kLeft ? "left" : "right";
  const std::string n = CountSuffix(p.count, rng, digits);
  const std::string steps = p.count == 1 ? "a step" : Number(p.count, digits) + " steps";
  if (train) {
    return {"takes " + steps + " to the " + s, "steps to the " + s + n,
            "side-steps to the " + s + n, "steps sideways to the " + s + n};
  }
  return {"slides " + steps + " to the " + s, "scoots over to the " + s};
}

// The verb phrases of the parameters in one pool; `digits`: counts and angles as digits.
Phrases Candidates(const MotionParams& params, Rng& rng, bool train, bool digits) {
  struct Visitor {
    Rng& rng;
    bool train;
    bool digits;
    Phrases operator()(const IdleParams& p) const { return Idle(p, train); }
    Phrases operator()(const LocomotionParams& p) const { return Locomotion(p, rng, train); }
    Phrases operator()(const TurnParams& p) const { return Turn(p, rng, train, digits); }
    Phrases operator()(const JumpParams& p) const { return Jump(p, rng, train, digits); }
    Phrases operator()(const SquatParams& p) const { return Squat(p, rng, train, digits); }
    Phrases operator()(const CrouchParams& p) const { return Crouch(p, train); }
    Phrases operator()(const WaveParams& p) const { return Wave(p, train); }
    Phrases operator()(const RaiseArmsParams& p) const { return RaiseArms(p, rng, train, digits); }
    Phrases operator()(const ReachParams& p) const { return Reach(p, train); }
    Phrases operator()(const KickParams& p) const { return Kick(p, rng, train, digits); }
    Phrases operator()(const PunchParams& p) const { return Punch(p, rng, train, digits); }
    Phrases operator()(const ClapParams& p) const { return Clap(p, rng, train, digits); }
    Phrases operator()(const SidestepParams& p) const { return Sidestep(p, rng, train, digits); }
  };
  return std::visit(Visitor{rng, train, digits}, params);
}

// The phrases of an arm action played over another motion (a layer): what the arms do as a verb
// phrase ("waves the right hand") and as a gerund phrase ("waving the right hand"); the first
// gerund is the plain one every layered caption form can use. `with`: "with both arms raised".
struct LayerPhrases {
  Phrases verbs;
  Phrases gerunds;
  Phrases with;
};

std::string ArmWords(kinema::model::Side side) {
  if (side == kinema::model::Side::kBoth) return "both arms";
  return "the " + SideOf(side) + " arm";
}

LayerPhrases TrainingLayer(const MotionParams& layer) {
  if (const auto* p = std::get_if<WaveParams>(&layer)) {
    const std::string hand = HandWords(p->hand);
    return {{"waves " + hand, "waves with " + hand}, {"waving " + hand, "waving with " + hand}, {}};
  }
  if (const auto* p = std::get_if<RaiseArmsParams>(&layer)) {
    const std::string arm = ArmWords(p->arms);
    const std::string where = p->style == RaiseStyle::kForward    ? " forward"
                              : p->style == RaiseStyle::kSideways ? " to the side"
                                                                  : " above the head";
    return {{"raises " + arm, "raises " + arm + where},
            {"raising " + arm, "raising " + arm + where},
            {"with " + arm + " raised"}};
  }
  if (const auto* p = std::get_if<PunchParams>(&layer)) {
    const std::string hand = HandWords(p->hand);
    if (p->hand == kinema::model::Side::kBoth) {
      return {{"punches with both hands", "throws punches with both hands"},
              {"punching with both hands", "throwing punches with both hands"},
              {}};
    }
    return {{"punches with " + hand, "punches forward with " + hand},
            {"punching with " + hand, "punching forward with " + hand},
            {}};
  }
  if (std::holds_alternative<ClapParams>(layer)) {
    return {{"claps the hands", "claps"}, {"clapping the hands", "clapping"}, {}};
  }
  if (const auto* p = std::get_if<ReachParams>(&layer)) {
    const std::string hand = HandWords(p->hand);
    return {{"reaches forward with " + hand, "reaches out with " + hand},
            {"reaching forward with " + hand, "reaching out with " + hand},
            {}};
  }
  return {};
}

Phrases HeldOutLayerGerunds(const MotionParams& layer) {
  if (const auto* p = std::get_if<WaveParams>(&layer)) {
    const std::string hand = HandWords(p->hand);
    return {"greeting with " + hand, "signalling hello with " + hand};
  }
  if (const auto* p = std::get_if<RaiseArmsParams>(&layer)) {
    return {"elevating " + ArmWords(p->arms)};
  }
  if (const auto* p = std::get_if<PunchParams>(&layer)) {
    return {p->hand == kinema::model::Side::kBoth
                ? "jabbing with both fists"
                : "jabbing with the " + SideOf(p->hand) + " fist"};
  }
  if (std::holds_alternative<ClapParams>(layer)) return {"applauding"};
  if (const auto* p = std::get_if<ReachParams>(&layer)) {
    return {"stretching " + HandWords(p->hand) + " forward"};
  }
  return {};
}

// The gerund of a verb phrase of the moving families ("walks forward and curves to the left" ->
// "walking forward and curving to the left"): its first word and every verb after "and",
// "then" or "gradually" in gerund form. Empty when the first word is not a verb it knows.
std::string GerundPhrase(const std::string& phrase) {
  static const std::map<std::string, std::string> kGerunds = {
      {"walks", "walking"},  {"jogs", "jogging"},   {"runs", "running"},
      {"moves", "moving"},   {"turns", "turning"},  {"curves", "curving"},
      {"spins", "spinning"}, {"does", "doing"},     {"makes", "making"},
      {"takes", "taking"},   {"steps", "stepping"}, {"side-steps", "side-stepping"},
      {"stops", "stopping"}};
  std::istringstream stream(phrase);
  std::vector<std::string> words;
  for (std::string word; stream >> word;) words.push_back(word);
  if (words.empty()) return "";
  if (words[0] == "is") {
    words.erase(words.begin());  // "is walking forward": a gerund already
  } else if (kGerunds.count(words[0]) == 0) {
    return "";
  } else {
    words[0] = kGerunds.at(words[0]);
  }
  std::string out = words.empty() ? "" : words[0];
  for (size_t i = 1; i < words.size(); ++i) {
    const std::string& before = words[i - 1];
    const bool verb_slot = before == "and" || before == "then" || before == "gradually";
    out += " " + (verb_slot && kGerunds.count(words[i]) ? kGerunds.at(words[i]) : words[i]);
  }
  return out;
}

// How one caption words its segments: the pool, and whether counts and angles are digits.
struct Wording {
  bool train = true;
  bool digits = false;
  double distance_share = 0.0;  // of the segments that can state their distance
};

// The wording of one caption: digits for a share of them (no draw when the share is 0).
Wording WordingFor(Rng& rng, CaptionPool pool, const CaptionOptions& options) {
  Wording wording;
  wording.train = pool == CaptionPool::kTraining;
  wording.digits = options.digits_share > 0.0 && rng.Bernoulli(options.digits_share);
  wording.distance_share = options.distance_share;
  return wording;
}

// A distance as a caption states it, m: whole metres, half metres below 3 m; none (a negative
// value) below half a metre or when that is more than 15 % off the measured `metres`.
double StatedDistance(double metres) {
  const double stated = metres < 3.0 ? 0.5 * std::round(2.0 * metres) : std::round(metres);
  if (stated < 0.5 || std::abs(stated - metres) > 0.15 * metres) return -1.0;
  return stated;
}

// "three metres", "one and a half meters", "half a metre"; "3 metres", "1.5 meters" with
// `digits`, and beyond twelve metres always.
std::string DistanceWords(double stated, Rng& rng, bool digits) {
  const std::string metre = rng.Bernoulli(0.5) ? "metre" : "meter";
  const std::string unit = metre + (stated == 1.0 ? "" : "s");
  const int whole = static_cast<int>(std::floor(stated));
  const bool half = stated - whole > 0.25;
  if (digits || stated > 12.0) {
    return std::to_string(whole) + (half ? ".5 " : " ") + unit;
  }
  if (whole == 0) return "half a " + metre;
  return Number(whole, false) + (half ? " and a half " : " ") + unit;
}

// Whether a segment's captions may state how far it goes: a straight walk, jog or run forward or
// backward, measured.
bool CanStateDistance(const CaptionedSegment& segment) {
  const auto* p = std::get_if<LocomotionParams>(&segment.params);
  return p != nullptr && p->path == PathShape::kStraight && segment.distance >= 0.0 &&
         (p->direction == TravelDirection::kForward || p->direction == TravelDirection::kBackward);
}

// The phrases of a straight walk, jog or run that state its distance (and, for walks, its steps:
// "takes four steps forward"); empty when the distance cannot be stated within 15 %.
Phrases DistancePhrases(const CaptionedSegment& segment, Rng& rng, const Wording& wording) {
  const auto& p = std::get<LocomotionParams>(segment.params);
  const double stated = StatedDistance(segment.distance);
  if (stated < 0.0) return {};
  const bool train = wording.train;
  const std::string d = DistanceWords(stated, rng, wording.digits);
  const bool back = p.direction == TravelDirection::kBackward;
  const bool walk = p.gait == Gait::kWalk;
  const bool steps = walk && segment.steps >= 2 && (wording.digits || segment.steps <= 12);
  const std::string n = steps ? Number(segment.steps, wording.digits) + " steps" : "";
  Phrases out;
  if (p.gait == Gait::kJog) {
    out = train ? Phrases{"jogs forward " + d, "jogs " + d, "jogs " + d + " forward"}
                : Phrases{"trots forward " + d, "trots " + d};
  } else if (p.gait == Gait::kRun) {
    out = train ? Phrases{"runs forward " + d, "runs " + d, "runs " + d + " forward"}
                : Phrases{"dashes forward " + d, "dashes " + d};
  } else if (back) {
    out = train ? Phrases{"walks backward " + d, "walks " + d + " backward", "walks backwards " + d}
                : Phrases{"retreats " + d, "backs up " + d};
    if (steps) {
      out.push_back(train ? "takes " + n + " backward" : "retreats " + n);
      if (train) out.push_back("takes " + n + " back");
    }
  } else {
    out = train ? Phrases{"walks forward " + d, "walks " + d + " forward",
                          "walks " + d + " straight ahead"}
                : Phrases{"strolls forward " + d, "advances " + d + " on foot"};
    if (steps) out.push_back(train ? "takes " + n + " forward" : "paces " + n + " forward");
  }
  if (p.stop_at_end) {
    const std::string stop =
        train ? (rng.Bernoulli(0.5) ? " and stops" : " and then stops") : " before halting";
    for (auto& phrase : out) phrase += stop;
  }
  return out;
}

// The verb phrases of a segment (its layer aside): for a share of the segments that can state
// their distance, the phrases that do; otherwise those of its parameters.
Phrases SegmentCandidates(const CaptionedSegment& segment, Rng& rng, const Wording& wording) {
  if (wording.distance_share > 0.0 && CanStateDistance(segment) &&
      rng.Bernoulli(wording.distance_share)) {
    Phrases phrases = DistancePhrases(segment, rng, wording);
    if (!phrases.empty()) return phrases;
  }
  return Candidates(segment.params, rng, wording.train, wording.digits);
}

// A motion of the legs with an arm action over it: the base's own phrasing (one without
// "while") joined to the layer's.
std::string DescribeLayered(const CaptionedSegment& segment, Rng& rng, const Wording& wording) {
  const bool train = wording.train;
  const MotionParams& layer = *segment.layer;
  Phrases bases;
  for (const std::string& phrase : SegmentCandidates(segment, rng, wording)) {
    if (phrase.find(" while ") == std::string::npos) bases.push_back(phrase);
  }
  const std::string b = rng.Choice(bases);
  if (!train) {
    const std::string gerund = rng.Choice(HeldOutLayerGerunds(layer));
    return b + (rng.Bernoulli(0.5) ? ", " : " whilst ") + gerund;
  }
  const LayerPhrases arms = TrainingLayer(layer);
  const int forms = arms.with.empty() ? 4 : 5;
  switch (rng.UniformInt(forms)) {
    case 0:
      return b + " while " + arms.gerunds.front();
    case 1:
      return b + " while " + rng.Choice(arms.gerunds);
    case 2:
      return b + " and " + rng.Choice(arms.verbs);
    case 3: {
      const std::string verb = rng.Choice(arms.verbs);
      const std::string moving = GerundPhrase(b);
      return moving.empty() ? b + " while " + arms.gerunds.front() : verb + " while " + moving;
    }
    default:
      return b + " " + rng.Choice(arms.with);
  }
}

std::string Subject(Rng& rng, bool train) {
  static const std::vector<std::string> kTrainSubjects = {"a person", "someone", "a man", "a woman",
                                                          "the person"};
  static const std::vector<std::string> kHeldOutSubjects = {"an individual", "a human"};
  return rng.Choice(train ? kTrainSubjects : kHeldOutSubjects);
}

// The part of speech of every word a caption can hold but the verbs.
const std::map<std::string, std::string>& Lexicon() {
  static const std::map<std::string, std::string> kLexicon = [] {
    std::map<std::string, std::string> m;
    for (const char* w : {"a", "an", "the", "their", "both"}) m[w] = "DET";
    for (const char* w : {"someone", "something"}) m[w] = "PRON";
    for (const char* w :
         {"person", "man",    "woman",    "individual", "human",    "figure", "hand",   "hands",
          "arm",    "arms",   "leg",      "foot",       "feet",     "fist",   "fists",  "knee",
          "knees",  "head",   "body",     "chest",      "circle",   "curve",  "arc",    "loop",
          "squat",  "squats", "punch",    "punches",    "jump",     "step",   "steps",  "kick",
          "spin",   "turn",   "turns",    "wave",       "degrees",  "times",  "pace",   "side",
          "place",  "spot",   "position", "height",     "shoulder", "air",    "jog",    "applause",
          "round",  "weight", "moment",   "object",     "front",    "metre",  "metres", "meter",
          "meters"}) {
      m[w] = "NOUN";
    }
    for (const char* w : {"left", "right", "slow", "normal", "fast", "steady", "full", "high",
                          "low", "quarter", "light", "clockwise", "counter-clockwise", "ordinary",
                          "leisurely", "alternating", "wide", "level"}) {
      m[w] = "ADJ";
    }
    for (const char* w :
         {"forward",     "backward",  "backwards",  "sideways", "slowly",    "quickly",  "straight",
          "ahead",       "back",      "up",         "down",     "around",    "once",     "twice",
          "briskly",     "laterally", "still",      "then",     "gradually", "overhead", "halfway",
          "unhurriedly", "hurriedly", "afterwards", "out",      "over",      "together", "again",
          "relaxed",     "idle",      "hello"}) {
      m[w] = "ADV";
    }
    for (const char* w : {"to", "with", "in", "on", "at", "of", "above", "into", "along", "before",
                          "while", "for", "toward", "without", "after", "whilst"}) {
      m[w] = "ADP";
    }
    m["and"] = "CCONJ";
    for (const char* w :
         {"one", "two", "three", "four", "five", "six", "seven", "eight", "nine", "ten", "eleven",
          "twelve", "forty-five", "ninety", "hundred", "thirty-five", "eighty", "half"}) {
      m[w] = "NUM";
    }
    return m;
  }();
  return kLexicon;
}

// The lemma of every verb form a caption can hold.
const std::map<std::string, std::string>& VerbLemmas() {
  static const std::map<std::string, std::string> kVerbs = [] {
    // Training phrasings: standing, travelling and turning.
    const std::pair<const char*, const char*> training_moves[] = {
        {"walks", "walk"},     {"walking", "walk"}, {"is", "be"},      {"stands", "stand"},
        {"standing", "stand"}, {"shifts", "shift"}, {"looks", "look"}, {"moves", "move"},
        {"jogs", "jog"},       {"jogging", "jog"},  {"runs", "run"},   {"running", "run"},
        {"curves", "curve"},   {"turning", "turn"}, {"turns", "turn"}, {"makes", "make"},
        {"spins", "spin"},     {"does", "do"}};
    // Training phrasings: the actions.
    const std::pair<const char*, const char*> training_actions[] = {
        {"jumps", "jump"},           {"hops", "hop"},
        {"squats", "squat"},         {"bends", "bend"},
        {"crouches", "crouch"},      {"holds", "hold"},
        {"waves", "wave"},           {"raises", "raise"},
        {"lifts", "lift"},           {"puts", "put"},
        {"reaches", "reach"},        {"extends", "extend"},
        {"kicks", "kick"},           {"throws", "throw"},
        {"claps", "clap"},           {"takes", "take"},
        {"side-steps", "side-step"}, {"stops", "stop"}};
    // Training phrasings: gerunds and participles of layered captions.
    const std::pair<const char*, const char*> training_gerunds[] = {
        {"waving", "wave"},    {"raising", "raise"},  {"raised", "raise"},
        {"punching", "punch"}, {"throwing", "throw"}, {"clapping", "clap"},
        {"reaching", "reach"}, {"moving", "move"},    {"curving", "curve"},
        {"spinning", "spin"},  {"doing", "do"},       {"making", "make"},
        {"taking", "take"},    {"stepping", "step"},  {"side-stepping", "side-step"},
        {"stopping", "stop"}};
    // Held-out phrasings: standing, travelling and turning.
    const std::pair<const char*, const char*> held_out_moves[] = {
        {"remains", "remain"},   {"waits", "wait"},       {"idles", "idle"},
        {"strolls", "stroll"},   {"advances", "advance"}, {"paces", "pace"},
        {"retreats", "retreat"}, {"backs", "back"},       {"shuffles", "shuffle"},
        {"travels", "travel"},   {"trots", "trot"},       {"goes", "go"},
        {"dashes", "dash"},      {"races", "race"},       {"veers", "veer"},
        {"circles", "circle"},   {"twirls", "twirl"},     {"pirouettes", "pirouette"},
        {"rotates", "rotate"},   {"pivots", "pivot"},     {"swivels", "swivel"}};
    // Held-out phrasings: the actions.
    const std::pair<const char*, const char*> held_out_actions[] = {
        {"leaps", "leap"},         {"bounces", "bounce"},    {"bounds", "bound"},
        {"performs", "perform"},   {"drops", "drop"},        {"hunkers", "hunker"},
        {"ducks", "duck"},         {"rises", "rise"},        {"greets", "greet"},
        {"signals", "signal"},     {"elevates", "elevate"},  {"brings", "bring"},
        {"spreads", "spread"},     {"thrusts", "thrust"},    {"stretches", "stretch"},
        {"grab", "grab"},          {"grasp", "grasp"},       {"boots", "boot"},
        {"delivers", "deliver"},   {"jabs", "jab"},          {"strikes", "strike"},
        {"applauds", "applaud"},   {"gives", "give"},        {"slides", "slide"},
        {"scoots", "scoot"},       {"halting", "halt"},      {"greeting", "greet"},
        {"signalling", "signal"},  {"elevating", "elevate"}, {"jabbing", "jab"},
        {"applauding", "applaud"}, {"stretching", "stretch"}};
    std::map<std::string, std::string> m;
    for (const auto& [form, lemma] : training_moves) m.emplace(form, lemma);
    for (const auto& [form, lemma] : training_actions) m.emplace(form, lemma);
    for (const auto& [form, lemma] : training_gerunds) m.emplace(form, lemma);
    for (const auto& [form, lemma] : held_out_moves) m.emplace(form, lemma);
    for (const auto& [form, lemma] : held_out_actions) m.emplace(form, lemma);
    return m;
  }();
  return kVerbs;
}

// A subject noun: the word after it is a verb.
bool IsSubject(const std::string& word) {
  static const std::vector<std::string> kSubjects = {"person",     "man",   "woman", "someone",
                                                     "individual", "human", "figure"};
  return std::find(kSubjects.begin(), kSubjects.end(), word) != kSubjects.end();
}

// The word without commas and periods.
std::string WithoutPunctuation(const std::string& word) {
  std::string clean;
  for (char c : word) {
    if (c != ',' && c != '.') clean += c;
  }
  return clean;
}

// "word/TAG" of one cleaned word. `verb_slot`: it follows a subject or a conjunction, so a word
// ending in s that the lexicon does not know as a verb is one ("punches" -> "punch/VERB").
std::string TagWord(const std::string& clean, bool verb_slot) {
  if (const auto verb = VerbLemmas().find(clean); verb != VerbLemmas().end()) {
    return verb->second + "/VERB";
  }
  if (clean.find_first_not_of("0123456789.") == std::string::npos) return clean + "/NUM";
  if (verb_slot && clean.size() > 3 && clean.back() == 's') {
    const bool es = clean.size() > 4 && clean.compare(clean.size() - 3, 3, "hes") == 0;
    return clean.substr(0, clean.size() - (es ? 2 : 1)) + "/VERB";
  }
  if (const auto entry = Lexicon().find(clean); entry != Lexicon().end()) {
    return clean + "/" + entry->second;
  }
  return clean + "/OTHER";
}
// The verb phrase of one segment in the caption's wording.
std::string Describe(const CaptionedSegment& segment, Rng& rng, const Wording& wording) {
  if (segment.layer) return DescribeLayered(segment, rng, wording);
  const Phrases phrases = SegmentCandidates(segment, rng, wording);
  return rng.Choice(phrases);
}

}  // namespace

std::string DescribeSegment(const CaptionedSegment& segment, Rng& rng, CaptionPool pool,
                            const CaptionOptions& options) {
  const Wording wording = WordingFor(rng, pool, options);
  return Describe(segment, rng, wording);
}

std::string DescribeSegment(const MotionParams& params, Rng& rng, CaptionPool pool) {
  return DescribeSegment(CaptionedSegment{params}, rng, pool);
}

std::string CaptionSegment(const CaptionedSegment& segment, Rng& rng, CaptionPool pool,
                           const CaptionOptions& options) {
  const Wording wording = WordingFor(rng, pool, options);
  const std::string subject = Subject(rng, wording.train);
  return subject + " " + Describe(segment, rng, wording);
}

std::string CaptionSegment(const MotionParams& params, Rng& rng, CaptionPool pool) {
  return CaptionSegment(CaptionedSegment{params}, rng, pool);
}

std::string CaptionSequence(const std::vector<CaptionedSegment>& segments, Rng& rng,
                            CaptionPool pool, const CaptionOptions& options) {
  if (segments.size() != 2 && segments.size() != 3) {
    throw std::invalid_argument("CaptionSequence: expected 2 or 3 segments, got " +
                                std::to_string(segments.size()));
  }
  const Wording wording = WordingFor(rng, pool, options);
  const bool train = wording.train;
  const std::string subject = Subject(rng, train);
  std::vector<std::string> parts;
  for (const CaptionedSegment& segment : segments) parts.push_back(Describe(segment, rng, wording));
  // The words between the parts, one list per form.
  using Joins = std::vector<std::vector<std::string>>;
  static const Joins kTrainPairs = {{", then "}, {" and then "}, {", and then "}};
  static const Joins kHeldOutPairs = {{", after which the figure "}, {" and afterwards "}};
  static const Joins kTrainTriples = {
      {", then ", ", then "}, {", ", " and then "}, {" and then ", ", then "}};
  static const Joins kHeldOutTriples = {{", after which the figure ", ", and afterwards "},
                                        {" and afterwards ", ", after which the figure "}};
  const Joins& forms = segments.size() == 2 ? (train ? kTrainPairs : kHeldOutPairs)
                                            : (train ? kTrainTriples : kHeldOutTriples);
  const std::vector<std::string>& joins = rng.Choice(forms);
  std::string out = subject + " " + parts[0];
  for (size_t k = 1; k < parts.size(); ++k) out += joins[k - 1] + parts[k];
  return out;
}

std::string CaptionSequence(const MotionParams& first, const MotionParams& second, Rng& rng,
                            CaptionPool pool) {
  return CaptionSequence({CaptionedSegment{first}, CaptionedSegment{second}}, rng, pool);
}

std::vector<std::string> DistinctCaptions(const CaptionedSegment& segment, Rng& rng,
                                          CaptionPool pool, int count,
                                          const CaptionOptions& options) {
  std::vector<std::string> out;
  for (int attempt = 0; attempt < 8 * count && static_cast<int>(out.size()) < count; ++attempt) {
    std::string caption = CaptionSegment(segment, rng, pool, options);
    if (std::find(out.begin(), out.end(), caption) == out.end()) out.push_back(caption);
  }
  return out;
}

std::vector<std::string> DistinctCaptions(const MotionParams& params, Rng& rng, CaptionPool pool,
                                          int count) {
  return DistinctCaptions(CaptionedSegment{params}, rng, pool, count);
}

std::vector<std::string> HeldOutPhrases() {
  return {"an individual",
          "a human",
          "remains stationary",
          "waits on the spot",
          "idles",
          "leisurely",
          "unhurriedly",
          "ordinary pace",
          "briskly",
          "hurriedly",
          "before halting",
          "veers",
          "in an arc",
          "circles around",
          "loop",
          "trots",
          "light jog",
          "dashes",
          "races",
          "strolls",
          "advances",
          "paces",
          "retreats",
          "backs up",
          "shuffles",
          "laterally",
          "twirls",
          "pirouettes",
          "rotates",
          "pivots",
          "swivels",
          "leaps",
          "bounces",
          "bounds",
          "performs",
          "drops into",
          "hunkers",
          "ducks",
          "greets",
          "signals",
          "beckons",
          "gives a wave",
          "elevates",
          "level with the chest",
          "spreads",
          "thrusts",
          "into the air",
          "stretches",
          "grab",
          "grasp",
          "boots",
          "delivers",
          "jabs",
          "strikes",
          "applauds",
          "applause",
          "slides",
          "scoots",
          "after which",
          "afterwards",
          "whilst",
          "greeting",
          "signalling",
          "elevating",
          "jabbing",
          "applauding",
          "stretching"};
}

int CaptionTemplateCount(const MotionParams& params, CaptionPool pool) {
  Rng rng(1);
  return static_cast<int>(Candidates(params, rng, pool == CaptionPool::kTraining, false).size());
}

std::string CaptionTokens(const std::string& caption) {
  std::istringstream words(caption);
  std::string word, out;
  bool expect_verb = false;  // right after the subject or a conjunction: "punches" is a verb
  while (words >> word) {
    const std::string clean = WithoutPunctuation(word);
    if (clean.empty()) continue;
    const bool verb_slot = expect_verb;
    expect_verb = IsSubject(clean) || clean == "then" || clean == "and" || clean == "afterwards";
    if (!out.empty()) out += ' ';
    out += TagWord(clean, verb_slot);
  }
  return out;
}

}  // namespace kinema::model
