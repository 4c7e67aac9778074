#include "model/reading/prompt_reader.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>
#include <ostream>
#include <set>

#include "model/reading/motion_words.h"
#include "model/reading/prompt_tokens.h"

namespace kinema::model {
namespace {

enum class Join { kNone, kSequence, kSimultaneous, kAnd };

// What one token of the prompt is to the reader.
struct Item {
  enum Type {
    kOther,
    kMotion,
    kHeading,
    kSide,
    kPace,
    kStyle,
    kAngle,
    kCount,
    kDistance,
    kSequence,
    kSimultaneous,
    kAnd,
    kAfter,
    kBefore,
    kBreak,
    kAround,
    kUp,
    kStop,
    kSideways,
    kInPlace,
    kOne
  } type = kOther;
  MotionWord motion{MotionKind::kIdle};
  Heading heading = Heading::kNone;
  BodySide side = BodySide::kNone;
  Pace pace = Pace::kNone;
  ArmStyle style = ArmStyle::kNone;
  double value = 0.0;
  std::string counted;  // a count's noun ("step", "jump", "" for "times")
  bool gerund = false;  // a motion word ending in -ing or a participle -ed ("waving", "raised")
  bool used = false;    // assigned to an action
  std::string word;     // the prompt's word ("" for a number)
  std::vector<std::string> source;  // a number's words ("a", "hundred", "degrees")
};

// The prompt as items, one per token.
std::vector<Item> Classify(const std::vector<PromptToken>& tokens) {
  std::vector<Item> items;
  const auto word_at = [&](size_t k) -> std::string {
    return k < tokens.size() && tokens[k].kind == TokenKind::kWord ? tokens[k].text : "";
  };
  for (size_t i = 0; i < tokens.size(); ++i) {
    const PromptToken& t = tokens[i];
    Item item;
    item.word = t.kind == TokenKind::kWord ? t.text : "";
    item.source = t.source;
    switch (t.kind) {
      case TokenKind::kBreak:
        item.type = Item::kBreak;
        items.push_back(item);
        continue;
      case TokenKind::kAngle:
        item.type = Item::kAngle;
        item.value = t.value;
        items.push_back(item);
        continue;
      case TokenKind::kDistance:
        item.type = Item::kDistance;
        item.value = t.value;
        items.push_back(item);
        continue;
      case TokenKind::kCount:
        item.type = Item::kCount;
        item.value = t.value;
        item.counted = t.text;
        items.push_back(item);
        continue;
      case TokenKind::kNumber:
        item.type = t.value == 1 ? Item::kOne : Item::kOther;
        item.value = t.value;
        items.push_back(item);
        continue;
      case TokenKind::kWord:
        break;
    }
    const std::string& w = t.text;
    const std::string next = word_at(i + 1);
    if (IsOneOf(w, {"then", "afterwards", "afterward", "next", "finally", "later", "subsequently",
                    "thereafter", "lastly", "first", "firstly", "second", "secondly", "third",
                    "eventually"}) ||
        (w == "followed" && next == "by")) {
      item.type = Item::kSequence;
    } else if (w == "after" || w == "once" || w == "having") {
      // "after that" and "after five metres" keep the order; "after X, Y" and "Y after X" put
      // X first.
      const bool quantity = i + 1 < tokens.size() && tokens[i + 1].kind != TokenKind::kWord &&
                            tokens[i + 1].kind != TokenKind::kBreak;
      item.type = next == "that" || next == "this" || next == "which" || next == "a" ||
                          next == "some" || quantity
                      ? Item::kSequence
                      : Item::kAfter;
    } else if (w == "before") {
      item.type = Item::kBefore;
    } else if (IsOneOf(w, {"while", "whilst", "meanwhile", "simultaneously", "during", "as", "when",
                           "together"}) ||
               (w == "same" && word_at(i - 1) == "the")) {
      // "as if" and "as though" start a comparison, not a simultaneous action.
      item.type = w == "as" && (next == "if" || next == "though" || next == "far" ||
                                next == "much" || next == "well")
                      ? Item::kOther
                      : Item::kSimultaneous;
    } else if (w == "u" && IsOneOf(next, {"turn", "turns"})) {
      item.type = Item::kAround;  // "a u-turn"
    } else if ((w == "counter" || w == "anti") && next == "clockwise") {
      item.type = Item::kHeading;  // "counter clockwise": the next word is part of this one
      item.heading = Heading::kLeft;
      items.push_back(item);
      ++i;
      Item rest;
      rest.word = next;
      rest.used = true;
      items.push_back(rest);
      continue;
    } else if (w == "and" || w == "plus" || w == "also") {
      item.type = Item::kAnd;
    } else if (w == "around" || w == "round" || w == "about" || w == "opposite" ||
               (w.size() >= 5 && EditDistance(w, "around") <= 1) || w == "other" || w == "behind" ||
               w == "rear") {
      // "turns around", "about face", "faces the opposite way", "turns to face behind".
      item.type = Item::kAround;
      if (w == "behind" || w == "rear") item.heading = Heading::kBackward;
      if (w == "about" && !IsOneOf(next, {"face", "turn", "faces", "turns"})) {
        item.type = Item::kOther;  // "about two metres": an approximation
      }
      if (w == "other" && !IsOneOf(next, {"way", "direction", "side"})) item.type = Item::kOther;
    } else if (IsOneOf(w, {"up", "upward", "upwards", "overhead", "above", "high", "higher", "sky",
                           "ceiling", "skyward", "aloft", "heavens", "air", "top"})) {
      item.type = Item::kUp;
      item.style = ArmStyle::kUp;
    } else if (IsOneOf(w, {"down", "downward", "downwards", "low", "lower", "floor", "ground"})) {
      item.type = Item::kStyle;
      item.style = ArmStyle::kDown;
    } else if (IsOneOf(w, {"sideways", "sideway", "sidewards", "laterally", "lateral", "side",
                           "sides", "wide", "apart", "outward", "outwards", "out", "crabwise"})) {
      item.type = Item::kSideways;
      item.style = ArmStyle::kSideways;
      // "out in front", "out ahead": forward.
      if (w == "out" && IsOneOf(next, {"in", "forward", "ahead", "front", "straight"})) {
        item.type = Item::kOther;
      }
    } else if (IsOneOf(w, {"stop", "stops", "stopped", "stopping", "halt", "halts", "halted",
                           "halting"})) {
      item.type = Item::kStop;
    } else if (w == "nothing" && word_at(i - 1) == "do") {
      item.type = Item::kMotion;  // "do nothing"
      item.motion = {MotionKind::kIdle};
    } else if (IsOneOf(w, {"place", "spot", "still", "stationary", "motionless", "nothing"})) {
      item.type = Item::kInPlace;
    } else if (IsOneOf(w, {"both", "two"}) &&
               IsOneOf(next, {"hand", "hands", "arm", "arms", "fist", "fists"})) {
      item.type = Item::kSide;
      item.side = BodySide::kBoth;
    } else if (IsOneOf(w, {"hands", "arms", "fists"})) {
      item.type = Item::kSide;  // plural: both, unless a side is stated
      item.side = BodySide::kBoth;
    } else if (IsOneOf(w, {"hand", "arm", "fist"})) {
      item.type = Item::kOne;  // singular: one, the right unless a side is stated
    } else if (w == "one" || w == "single" || w == "an" || w == "a") {
      item.type = IsOneOf(next, {"hand", "arm", "fist", "leg", "foot"}) ? Item::kOne : Item::kOther;
    } else if (const std::optional<Heading> heading = FindHeading(w)) {
      const bool not_side = (w == "right" && IsOneOf(next, {"away", "now", "there", "here"})) ||
                            (w == "back" && IsOneOf(next, {"up"}) && false);
      if (!not_side) {
        item.type = Item::kHeading;
        item.heading = *heading;
        if (w == "left" || w == "right" || w == "lefthand" || w == "righthand") {
          item.side = *heading == Heading::kLeft ? BodySide::kLeft : BodySide::kRight;
        }
      }
    } else if (const std::optional<Pace> pace = FindPace(w)) {
      item.type = Item::kPace;
      item.pace = *pace;
    } else if (const std::optional<MotionWord> motion = FindMotion(w)) {
      item.type = Item::kMotion;
      item.motion = *motion;
      item.gerund = (w.size() > 5 && w.compare(w.size() - 3, 3, "ing") == 0) ||
                    (w.size() > 4 && w.compare(w.size() - 2, 2, "ed") == 0);
    } else if (IsOneOf(w, {"step", "steps", "stepping", "stepped", "pace", "paces", "pacing",
                           "paced", "stride"})) {
      // "pace" after an adjective is the manner ("at a slow pace"); "steps" are walking.
      const std::string before = i > 0 ? word_at(i - 1) : "";
      if ((w == "pace" || w == "paces") &&
          (FindPace(before) || before == "a" || before == "same" || before == "own")) {
        item.type = Item::kOther;
      } else {
        item.type = Item::kMotion;
        item.motion = {MotionKind::kWalk};
        item.counted = "step";
        item.gerund = w == "stepping" || w == "pacing";
      }
    }
    // Words that are motion words only with a partner: "back up", "backs away".
    if (IsOneOf(w, {"backs", "backed", "backing"}) ||
        (w == "back" && IsOneOf(next, {"up", "away", "off", "out"}) &&
         !(i > 0 && FindMotion(word_at(i - 1))))) {
      item.type = Item::kMotion;
      item.motion = {MotionKind::kWalk, Heading::kBackward};
    }
    items.push_back(item);
  }
  // "deep knee bends", "bends the knees": squats.
  for (size_t i = 0; i < items.size(); ++i) {
    if (!IsOneOf(items[i].word, {"bend", "bends", "bending", "bent"})) continue;
    for (size_t k = i >= 2 ? i - 2 : 0; k < items.size() && k <= i + 3; ++k) {
      if (IsOneOf(items[k].word, {"knee", "knees"})) {
        items[i].type = Item::kMotion;
        items[i].motion = {MotionKind::kSquat};
        items[i].gerund = items[i].word == "bending";
      }
    }
  }
  // "holds the left arm out", "puts both hands up", "spreads the arms": a raise by another verb.
  for (size_t i = 0; i < items.size(); ++i) {
    if (!IsOneOf(items[i].word, {"hold", "holds", "holding", "held", "put", "puts", "putting",
                                 "spread", "spreads", "spreading", "stick", "sticks", "throw",
                                 "throws", "fling", "flings", "bring", "brings"})) {
      continue;
    }
    bool limb = false, motion = false;
    for (size_t k = i + 1; k < items.size() && k <= i + 4; ++k) {
      if (IsOneOf(items[k].word, {"hand", "hands", "arm", "arms"})) limb = true;
    }
    for (size_t k = i + 1; k < items.size() && items[k].type != Item::kBreak; ++k) {
      if (items[k].type == Item::kMotion) motion = true;
    }
    if (limb && !motion) {
      items[i].type = Item::kMotion;
      items[i].motion = {MotionKind::kRaiseArms};
      items[i].gerund = items[i].word.size() > 5 &&
                        items[i].word.compare(items[i].word.size() - 3, 3, "ing") == 0;
    }
  }
  // "hands up", "puts both arms overhead", "arms in the air": a raise without a raise verb.
  for (size_t i = 0; i < items.size(); ++i) {
    if (items[i].type != Item::kUp) continue;
    bool limb = false, motion = false;
    for (size_t k = i >= 3 ? i - 3 : 0; k < items.size() && k <= i + 3; ++k) {
      if (IsOneOf(items[k].word, {"hand", "hands", "arm", "arms"})) limb = true;
    }
    for (size_t k = i; k > 0 && items[k - 1].type != Item::kBreak; --k) {
      if (items[k - 1].type == Item::kMotion) motion = true;
    }
    for (size_t k = i + 1; k < items.size() && items[k].type != Item::kBreak; ++k) {
      if (items[k].type == Item::kMotion) motion = true;
    }
    if (limb && !motion) {
      items[i].type = Item::kMotion;
      items[i].motion = {MotionKind::kRaiseArms};
    }
  }
  return items;
}

// The kinds that take each modifier.
bool TakesHeading(MotionKind k) {
  return k == MotionKind::kWalk || k == MotionKind::kJog || k == MotionKind::kRun ||
         k == MotionKind::kWalkSideways || k == MotionKind::kSidestep || k == MotionKind::kTurn ||
         k == MotionKind::kSpin || k == MotionKind::kCurve || k == MotionKind::kCircle ||
         k == MotionKind::kJump;
}
bool TakesSide(MotionKind k) {
  return k == MotionKind::kWave || k == MotionKind::kRaiseArms || k == MotionKind::kReach ||
         k == MotionKind::kKick || k == MotionKind::kPunch;
}
bool TakesPace(MotionKind k) {
  return k == MotionKind::kWalk || k == MotionKind::kJog || k == MotionKind::kRun ||
         k == MotionKind::kWalkSideways;
}
bool TakesCount(MotionKind k) {
  return k == MotionKind::kJump || k == MotionKind::kSquat || k == MotionKind::kKick ||
         k == MotionKind::kPunch || k == MotionKind::kClap || k == MotionKind::kSidestep ||
         k == MotionKind::kRaiseArms || k == MotionKind::kWalk || k == MotionKind::kSpin ||
         k == MotionKind::kWave;
}
bool TakesDistance(MotionKind k) {
  return k == MotionKind::kWalk || k == MotionKind::kJog || k == MotionKind::kRun ||
         k == MotionKind::kWalkSideways || k == MotionKind::kSidestep;
}
bool TakesAngle(MotionKind k) {
  return k == MotionKind::kTurn || k == MotionKind::kSpin || k == MotionKind::kWalk ||
         k == MotionKind::kCircle;
}
bool IsArmAction(MotionKind k) {
  return k == MotionKind::kWave || k == MotionKind::kRaiseArms || k == MotionKind::kPunch ||
         k == MotionKind::kClap || k == MotionKind::kReach;
}
bool CanCarryLayer(MotionKind k) {
  return k == MotionKind::kWalk || k == MotionKind::kJog || k == MotionKind::kRun ||
         k == MotionKind::kWalkSideways || k == MotionKind::kSidestep || k == MotionKind::kTurn ||
         k == MotionKind::kSpin || k == MotionKind::kCurve || k == MotionKind::kCircle;
}

// A motion found in the prompt, with the items its modifiers came from.
struct Found {
  size_t index;  // of its motion word in the items
  ReadAction action;
  bool gerund = false;
  bool needs_heading = false;
  bool around = false;
  bool up = false;
  bool in_place = false;
  bool stop = false;       // "stops", "halts": the end of the motion before it
  bool sideways = false;   // "sideways", "to the side"
  bool one = false;        // "one hand"
  bool step_word = false;  // named by "step", "pace": to a side it is a side step
  bool plural = false;     // "hands", "arms": both
  Pace implied_pace = Pace::kNone;
};

// Whether a modifier item can go to the motion.
bool Accepts(const Found& f, const Item& item) {
  const MotionKind k = f.action.kind;
  switch (item.type) {
    case Item::kHeading:
      return TakesHeading(k) || (TakesSide(k) && item.side != BodySide::kNone) ||
             ((k == MotionKind::kReach || k == MotionKind::kRaiseArms) &&
              item.heading == Heading::kForward);
    case Item::kSide:
      return TakesSide(k) || k == MotionKind::kClap;
    case Item::kOne:
      return TakesSide(k);
    case Item::kPace:
      return TakesPace(k) || k == MotionKind::kTurn || k == MotionKind::kCurve ||
             k == MotionKind::kCircle || k == MotionKind::kSidestep;
    case Item::kStyle:
      return k == MotionKind::kReach || k == MotionKind::kRaiseArms || k == MotionKind::kCrouch ||
             k == MotionKind::kSquat;
    case Item::kUp:
      return k == MotionKind::kReach || k == MotionKind::kRaiseArms || k == MotionKind::kJump ||
             k == MotionKind::kIdle || k == MotionKind::kCrouch || k == MotionKind::kWave ||
             k == MotionKind::kWalk || k == MotionKind::kClap;
    case Item::kSideways:
      return TakesHeading(k) || k == MotionKind::kRaiseArms || k == MotionKind::kReach;
    case Item::kAngle:
      return TakesAngle(k);
    case Item::kCount:
      return TakesCount(k) || (item.counted == "step" && TakesDistance(k));
    case Item::kDistance:
      return TakesDistance(k) || k == MotionKind::kJump;
    case Item::kAround:
      return k == MotionKind::kTurn || k == MotionKind::kSpin || k == MotionKind::kWalk ||
             k == MotionKind::kCircle || k == MotionKind::kRun || k == MotionKind::kJog;
    case Item::kInPlace:
      return k == MotionKind::kJump || k == MotionKind::kIdle || k == MotionKind::kTurn ||
             k == MotionKind::kSpin || k == MotionKind::kRun || k == MotionKind::kJog ||
             k == MotionKind::kWalk;
    default:
      return false;
  }
}

void Apply(Found* f, const Item& item) {
  ReadAction& a = f->action;
  switch (item.type) {
    case Item::kHeading:
      if (TakesSide(a.kind) && item.side != BodySide::kNone) {
        a.side = a.side == BodySide::kNone ? item.side : a.side;
      } else if ((a.kind == MotionKind::kReach || a.kind == MotionKind::kRaiseArms) &&
                 item.heading == Heading::kForward) {
        if (a.style == ArmStyle::kNone) a.style = ArmStyle::kForward;
      } else if (a.heading == Heading::kNone || a.heading == Heading::kForward) {
        a.heading = item.heading;
      }
      break;
    case Item::kSide:
      if (a.side == BodySide::kNone) a.side = item.side;
      f->plural = f->plural || item.side == BodySide::kBoth;
      break;
    case Item::kOne:
      f->one = true;
      break;
    case Item::kPace:
      a.pace = item.pace;
      break;
    case Item::kStyle:
      if (a.style == ArmStyle::kNone) a.style = item.style;
      break;
    case Item::kUp:
      f->up = true;
      if (a.style == ArmStyle::kNone) a.style = ArmStyle::kUp;
      break;
    case Item::kSideways:
      f->sideways = true;
      if ((a.kind == MotionKind::kRaiseArms || a.kind == MotionKind::kReach) &&
          a.style == ArmStyle::kNone) {
        a.style = ArmStyle::kSideways;
      }
      break;
    case Item::kAngle:
      a.angle_degrees = item.value;
      break;
    case Item::kCount:
      if (item.counted == "step") {
        a.steps = static_cast<int>(std::lround(item.value));
        if (a.kind == MotionKind::kSidestep) a.count = a.steps;
      } else {
        a.count = static_cast<int>(std::lround(item.value));
      }
      break;
    case Item::kDistance:
      a.distance_m = item.value;
      break;
    case Item::kAround:
      f->around = true;
      break;
    case Item::kInPlace:
      f->in_place = true;
      break;
    default:
      break;
  }
}

// Final decisions once all modifiers are in: the kind a motion word plus its modifiers name.
void Resolve(Found* f) {
  ReadAction& a = f->action;
  if (a.pace == Pace::kNone) a.pace = f->implied_pace;
  switch (a.kind) {
    case MotionKind::kWalk:
    case MotionKind::kJog:
    case MotionKind::kRun:
      if (f->step_word && a.steps == 0 && a.count > 0) {
        a.steps = a.count;  // "steps back four times"
        a.count = 0;
      }
      if (f->step_word &&
          (a.heading == Heading::kLeft || a.heading == Heading::kRight || f->sideways)) {
        a.kind = MotionKind::kSidestep;  // "steps to the left", "side-steps"
        if (a.heading != Heading::kLeft && a.heading != Heading::kRight) {
          a.heading = Heading::kLeft;
        }
        a.count = a.steps;
        break;
      }
      if (f->around && a.angle_degrees == 0 && a.distance_m == 0 && a.steps == 0) {
        a.kind = MotionKind::kCircle;  // "walks around in a circle", "runs around"
      } else if (a.heading == Heading::kLeft || a.heading == Heading::kRight) {
        a.kind = f->sideways || a.kind == MotionKind::kWalk ? MotionKind::kWalkSideways
                                                            : MotionKind::kCurve;
        if (!f->sideways && a.steps > 0) a.kind = MotionKind::kSidestep;
      } else if (f->sideways) {
        a.kind = MotionKind::kWalkSideways;
        a.heading = Heading::kLeft;
      } else if (a.heading == Heading::kBackward && a.kind != MotionKind::kWalk) {
        a.kind = MotionKind::kWalk;  // the data set walks backward only
        if (a.pace == Pace::kNone) a.pace = Pace::kFast;
      }
      if (a.kind == MotionKind::kWalkSideways && a.steps > 0) a.kind = MotionKind::kSidestep;
      if (a.kind == MotionKind::kSidestep && a.count == 0) a.count = a.steps;
      break;
    case MotionKind::kSidestep:
      if (a.heading != Heading::kLeft && a.heading != Heading::kRight) a.heading = Heading::kLeft;
      if (a.count == 0) a.count = a.steps;
      break;
    case MotionKind::kTurn:
      if (a.angle_degrees == 0 && f->around) a.angle_degrees = 180;
      if (a.angle_degrees == 0 && a.heading == Heading::kBackward) a.angle_degrees = 180;
      if (a.count >= 2 && a.angle_degrees == 0) a.angle_degrees = 360.0 * a.count;
      if (a.angle_degrees >= 270) a.kind = MotionKind::kSpin;
      break;
    case MotionKind::kSpin:
      if (a.angle_degrees == 0 && a.count > 0) a.angle_degrees = 360.0 * a.count;
      if (a.angle_degrees > 0 && a.angle_degrees < 150) a.kind = MotionKind::kTurn;
      break;
    case MotionKind::kCircle:
    case MotionKind::kCurve:
      break;
    case MotionKind::kJump:
      if (f->sideways && a.heading != Heading::kLeft && a.heading != Heading::kRight) {
        a.heading = Heading::kLeft;
      }
      if (f->up || f->in_place) {
        if (a.heading == Heading::kNone) a.heading = Heading::kNone;
      }
      break;
    case MotionKind::kSquat:
      break;
    case MotionKind::kCrouch:
      break;
    case MotionKind::kRaiseArms:
      if (a.side == BodySide::kNone) a.side = f->one ? BodySide::kRight : BodySide::kBoth;
      if (f->one && a.side == BodySide::kBoth && !f->plural) a.side = BodySide::kRight;
      break;
    case MotionKind::kReach:
      if (a.style == ArmStyle::kSideways) {  // "stretches the arms out to the sides"
        a.kind = MotionKind::kRaiseArms;
        if (a.side == BodySide::kNone) a.side = f->one ? BodySide::kRight : BodySide::kBoth;
        break;
      }
      if (a.side == BodySide::kNone) a.side = BodySide::kRight;
      break;
    case MotionKind::kWave:
    case MotionKind::kKick:
    case MotionKind::kPunch:
      if (a.side == BodySide::kNone) a.side = BodySide::kRight;
      break;
    case MotionKind::kWalkSideways:
    case MotionKind::kClap:
    case MotionKind::kIdle:
      break;
  }
  if (!TakesSide(a.kind)) a.side = BodySide::kNone;
}

bool IsGeneric(const Found& f) {
  return f.needs_heading && f.action.kind == MotionKind::kWalk &&
         f.action.heading == Heading::kNone && f.action.distance_m == 0 && f.action.steps == 0;
}

bool Travels(MotionKind k) {
  return k == MotionKind::kWalk || k == MotionKind::kJog || k == MotionKind::kRun;
}

// The kind of one motion named by two neighbouring motion words, if they name one.
std::optional<MotionKind> MergedKind(const Found& a, const Found& b, Join join) {
  if (a.stop || b.stop) return std::nullopt;
  if (IsGeneric(a)) return b.action.kind;
  if (IsGeneric(b)) return a.action.kind;
  if (join == Join::kAnd) return std::nullopt;
  const Heading ha = a.action.heading, hb = b.action.heading;
  if (ha != Heading::kNone && hb != Heading::kNone && ha != hb) return std::nullopt;
  const MotionKind ka = a.action.kind, kb = b.action.kind;
  if (ka == kb) return ka;
  const auto path = [](MotionKind k) {
    return k == MotionKind::kCircle || k == MotionKind::kCurve || k == MotionKind::kSidestep;
  };
  if (Travels(ka) && path(kb)) return kb;
  if (path(ka) && Travels(kb)) return ka;
  if ((ka == MotionKind::kSquat && kb == MotionKind::kCrouch) ||
      (ka == MotionKind::kCrouch && kb == MotionKind::kSquat)) {
    return MotionKind::kCrouch;
  }
  if ((ka == MotionKind::kTurn && kb == MotionKind::kSpin) ||
      (ka == MotionKind::kSpin && kb == MotionKind::kTurn)) {
    return MotionKind::kSpin;
  }
  return std::nullopt;
}

// `other`'s modifiers added to `into`'s where `into` has none.
void Merge(Found* into, const Found& other, MotionKind kind) {
  ReadAction& a = into->action;
  const ReadAction& b = other.action;
  a.kind = kind;
  if (a.heading == Heading::kNone) a.heading = b.heading;
  if (a.side == BodySide::kNone) a.side = b.side;
  if (a.style == ArmStyle::kNone) a.style = b.style;
  if (a.pace == Pace::kNone) a.pace = b.pace;
  if (a.angle_degrees == 0) a.angle_degrees = b.angle_degrees;
  if (a.count == 0) a.count = b.count;
  if (a.distance_m == 0) a.distance_m = b.distance_m;
  if (a.steps == 0) a.steps = b.steps;
  into->needs_heading = into->needs_heading && other.needs_heading;
  into->around = into->around || other.around;
  into->up = into->up || other.up;
  into->in_place = into->in_place || other.in_place;
  into->sideways = into->sideways || other.sideways;
  into->one = into->one || other.one;
  into->plural = into->plural || other.plural;
  into->step_word = into->step_word || other.step_word;
  if (into->implied_pace == Pace::kNone) into->implied_pace = other.implied_pace;
}

}  // namespace

bool ReadAction::operator==(const ReadAction& o) const {
  return kind == o.kind && heading == o.heading && side == o.side && style == o.style &&
         pace == o.pace && angle_degrees == o.angle_degrees && count == o.count &&
         distance_m == o.distance_m && steps == o.steps;
}

namespace {

// What the stages of reading share.
struct Work {
  std::vector<Item> items;
  std::vector<Found> found;         // the motions, in prompt order
  std::vector<int> clause;          // per item: clauses end at breaks and joining words
  std::vector<Join> joins;          // per motion: how it joins the one before
  std::vector<bool> after, before;  // per motion: "Y after X", "X before Y"
  bool leading_after = false, leading_before = false, leading_while = false;
};

// Negated and compared motions are not asked for.
void SkipUnasked(Work& w) {
  std::vector<Item>& items = w.items;
  // Negated motions ("without stopping", "don't run") and comparisons ("as if hiding", "like a
  // cat") are not asked for: their words are skipped up to the clause's end.
  for (size_t i = 0; i < items.size(); ++i) {
    const std::string& w = items[i].word;
    if (w == "without" || w == "not" || w == "dont" || w == "never" || w == "no") {
      for (size_t k = i + 1; k < items.size() && k <= i + 3; ++k) {
        if (items[k].type == Item::kMotion || items[k].type == Item::kStop) {
          items[k].type = Item::kOther;
          break;
        }
      }
    }
    if ((w == "as" && i + 1 < items.size() &&
         (items[i + 1].word == "if" || items[i + 1].word == "though")) ||
        w == "like" || w == "pretending") {
      for (size_t k = i + 1; k < items.size() && items[k].type != Item::kBreak; ++k) {
        items[k].type = Item::kOther;
      }
    }
  }
}

// The motion words (and stops), in prompt order.
void FindMotions(Work& w) {
  std::vector<Item>& items = w.items;
  std::vector<Found>& found = w.found;
  // The motions, in prompt order.
  for (size_t i = 0; i < items.size(); ++i) {
    if (items[i].type == Item::kMotion) {
      Found f;
      f.index = i;
      f.action.kind = items[i].motion.kind;
      f.action.heading = items[i].motion.heading;
      f.implied_pace = items[i].motion.pace;
      f.needs_heading = items[i].motion.needs_heading;
      f.gerund = items[i].gerund;
      f.step_word = items[i].counted == "step";
      items[i].used = true;
      found.push_back(f);
    } else if (items[i].type == Item::kStop) {
      Found f;
      f.index = i;
      f.action.kind = MotionKind::kIdle;
      f.stop = true;
      items[i].used = true;
      found.push_back(f);
    }
  }
}

// Each item's clause number.
void NumberClauses(Work& w) {
  std::vector<Item>& items = w.items;
  std::vector<int>& clause = w.clause;
  // A clause number per item: clauses end at breaks and at sequence and simultaneity words.
  clause.assign(items.size(), 0);
  int current = 0;
  bool boundary = false;  // the item before was a boundary too: ", and then" is one
  for (size_t i = 0; i < items.size(); ++i) {
    const Item::Type t = items[i].type;
    const bool is_boundary = t == Item::kBreak || t == Item::kSequence ||
                             t == Item::kSimultaneous || t == Item::kAfter || t == Item::kBefore ||
                             t == Item::kAnd;
    if (is_boundary && !boundary) ++current;
    boundary = is_boundary;
    clause[i] = current;
  }
}

// Each direction, side, speed and amount to the motion it belongs to.
void AttachModifiers(Work& w) {
  std::vector<Item>& items = w.items;
  std::vector<Found>& found = w.found;
  std::vector<int>& clause = w.clause;
  std::set<int> clause_verbs;  // clauses with a verb the reader knows is not a motion
  for (size_t i = 0; i < items.size(); ++i) {
    if (IsOneOf(items[i].word,
                {"look", "looks", "looking", "watch",  "watches", "watching", "glance", "glances",
                 "nod",  "nods",  "smile",   "smiles", "talk",    "talks",    "stare",  "stares",
                 "gaze", "gazes", "peer",    "peers",  "shake",   "shakes",   "sing",   "sings"})) {
      clause_verbs.insert(clause[i]);
    }
  }
  // Modifiers go to the nearest motion of their clause that takes them, else the nearest in a
  // neighbouring clause ("Backwards, he walks.").
  for (size_t i = 0; i < items.size(); ++i) {
    Item& item = items[i];
    if (item.type == Item::kMotion || item.type == Item::kOther || item.type == Item::kBreak ||
        item.type == Item::kStop) {
      continue;
    }
    Found* best = nullptr;
    double best_score = 1e9;
    for (Found& f : found) {
      if (f.stop || !Accepts(f, item)) continue;
      // A modifier leaves its clause only when the clause names no motion ("Backwards, he
      // walks."), or, for an amount, none that takes it ("walk, and after five metres turn").
      const bool amount =
          item.type == Item::kDistance || item.type == Item::kCount || item.type == Item::kAngle;
      // A clause of a verb that is no motion ("and look around") keeps its modifiers too.
      if (clause[f.index] != clause[i] && !amount && clause_verbs.count(clause[i]) > 0) continue;
      if (clause[f.index] != clause[i] &&
          std::any_of(found.begin(), found.end(), [&](const Found& g) {
            return clause[g.index] == clause[i] && (!amount || (!g.stop && Accepts(g, item)));
          })) {
        continue;
      }
      const double distance = std::abs(static_cast<double>(f.index) - static_cast<double>(i));
      const int clauses = std::abs(clause[f.index] - clause[i]);
      // A modifier after its verb is the usual order ("walks forward"), before it the rarer.
      const double score = clauses * 100.0 + distance + (f.index > i ? 0.5 : 0.0);
      if (score < best_score) {
        best_score = score;
        best = &f;
      }
    }
    if (best != nullptr && best_score < 150.0) {  // its clause or the next one
      Apply(best, item);
      item.used = true;
    }
  }
}

// How each motion joins the one before it: in sequence, at the same time, or by "and".
void ReadJoins(Work& w) {
  std::vector<Item>& items = w.items;
  std::vector<Found>& found = w.found;
  std::vector<Join>& joins = w.joins;
  std::vector<bool>& after = w.after;
  std::vector<bool>& before = w.before;
  bool& leading_after = w.leading_after;
  bool& leading_before = w.leading_before;
  bool& leading_while = w.leading_while;
  // Joins between consecutive motions, read from the items between them.
  joins.assign(found.size(), Join::kNone);
  after.assign(found.size(), false);
  before.assign(found.size(), false);
  for (size_t m = 0; m < found.size(); ++m) {
    const size_t from = m == 0 ? 0 : found[m - 1].index + 1;
    for (size_t i = from; i < found[m].index; ++i) {
      const Item::Type t = items[i].type;
      const bool lead = m == 0;
      if (t == Item::kSequence) {
        joins[m] = Join::kSequence;
      } else if (t == Item::kSimultaneous) {
        if (lead) {
          leading_while = true;
        } else if (joins[m] != Join::kSequence) {
          joins[m] = Join::kSimultaneous;
        }
      } else if (t == Item::kAnd && joins[m] == Join::kNone) {
        joins[m] = Join::kAnd;
      } else if (t == Item::kAfter) {
        if (lead) {
          leading_after = true;
        } else {
          after[m] = true;
          joins[m] = Join::kSequence;
        }
      } else if (t == Item::kBefore) {
        if (lead) {
          leading_before = true;
        } else {
          before[m] = true;
          joins[m] = Join::kSequence;
        }
      }
      if (t == Item::kSequence || t == Item::kSimultaneous || t == Item::kAnd ||
          t == Item::kAfter || t == Item::kBefore) {
        items[i].used = true;
      }
    }
  }
}

// Neighbouring words that name one motion become one.
void MergeRepeats(Work& w) {
  std::vector<Found>& found = w.found;
  std::vector<Join>& joins = w.joins;
  std::vector<bool>& after = w.after;
  std::vector<bool>& before = w.before;
  // One motion named twice ("turns to face", "ducks down into a crouch", "walks in a circle",
  // "five steps forward, walking") is one motion.
  {
    std::vector<Found> merged;
    std::vector<Join> merged_joins;
    std::vector<bool> merged_after, merged_before;
    for (size_t m = 0; m < found.size(); ++m) {
      if (!merged.empty() && joins[m] != Join::kSequence && !after[m] && !before[m]) {
        if (const std::optional<MotionKind> kind = MergedKind(merged.back(), found[m], joins[m])) {
          Merge(&merged.back(), found[m], *kind);
          continue;
        }
      }
      merged.push_back(found[m]);
      merged_joins.push_back(joins[m]);
      merged_after.push_back(after[m]);
      merged_before.push_back(before[m]);
    }
    found = std::move(merged);
    joins = std::move(merged_joins);
    after = std::move(merged_after);
    before = std::move(merged_before);
  }
}

// The parts, in the order they play, with arm actions layered over walks and turns.
PromptReading Compose(Work& w) {
  std::vector<Item>& items = w.items;
  std::vector<Found>& found = w.found;
  std::vector<int>& clause = w.clause;
  std::vector<Join>& joins = w.joins;
  const std::vector<bool>& after = w.after;
  const bool leading_after = w.leading_after, leading_before = w.leading_before,
             leading_while = w.leading_while;
  // "squats down low and holds the position": a crouch (as the training captions say it).
  for (Found& f : found) {
    if (f.action.kind != MotionKind::kSquat) continue;
    for (size_t i = f.index; i < items.size() && clause[i] <= clause[f.index] + 1; ++i) {
      if (IsOneOf(items[i].word, {"low", "hold", "holds", "holding", "stay", "stays"})) {
        f.action.kind = MotionKind::kCrouch;
      }
    }
  }
  for (Found& f : found) Resolve(&f);

  // Motions of generic verbs ("goes", "moves") without a direction or distance name nothing.
  std::vector<size_t> order;
  for (size_t m = 0; m < found.size(); ++m) {
    const Found& f = found[m];
    const bool named = !f.needs_heading || f.action.heading != Heading::kNone ||
                       f.action.distance_m > 0 || f.action.steps > 0 ||
                       f.action.kind != MotionKind::kWalk;
    if (named) order.push_back(m);
  }
  // Order: "Y after X" and "before X, Y" put X first; "after X, Y" and "X before Y" keep it.
  std::vector<size_t> sequence;
  for (size_t k = 0; k < order.size(); ++k) {
    const size_t m = order[k];
    if (after[m] && !sequence.empty()) {
      sequence.insert(sequence.end() - 1, m);
    } else {
      sequence.push_back(m);
    }
  }
  if (leading_before && sequence.size() >= 2) std::swap(sequence[0], sequence[1]);
  // "after X, Y" and "before X, Y" are one thing after the other.
  if ((leading_before || leading_after) && sequence.size() >= 2) {
    joins[sequence[1]] = Join::kSequence;
    joins[sequence[0]] = Join::kSequence;
  }

  // Parts: a walk or turn with an arm action at the same time is one layered part; a stand
  // with another motion, the stand-up after a crouch and a stop after a walk add nothing.
  PromptReading reading;
  std::vector<const Found*> kept;
  for (size_t k = 0; k < sequence.size(); ++k) {
    const Found& f = found[sequence[k]];
    const bool idle = f.action.kind == MotionKind::kIdle;
    if (idle && sequence.size() > 1) {
      // Standing (up, still, in place) beside a motion is part of it; a stop ends the one
      // before. A stand or a wait of its own ("..., then stands still") stays.
      const bool own_clause =
          f.in_place && k > 0 && joins[sequence[k]] == Join::kSequence && !f.stop && !f.up;
      if (!own_clause) continue;
    }
    kept.push_back(&f);
  }
  if (kept.empty() && !sequence.empty()) kept.push_back(&found[sequence.front()]);
  for (size_t k = 0; k < kept.size(); ++k) {
    const Found& f = *kept[k];
    const size_t m = static_cast<size_t>(&f - found.data());
    ReadPart part;
    part.action = f.action;
    if (!reading.parts.empty()) {
      ReadPart& previous = reading.parts.back();
      const Join join = joins[m];
      // A participle clause joined by a comma is at the same time, before or after the main
      // verb ("walking forward, he waves"; "with her arms raised, she walks").
      const bool together = join == Join::kSimultaneous || join == Join::kAnd ||
                            (join == Join::kNone && (f.gerund || kept[k - 1]->gerund)) ||
                            (k == 1 && leading_while);
      // A walk with a turn at the same time is a curve ("walks forward while turning left").
      if (together && !previous.layered && previous.action.kind == MotionKind::kWalk &&
          previous.action.heading != Heading::kBackward && f.action.kind == MotionKind::kTurn &&
          join != Join::kAnd) {
        previous.action.kind = MotionKind::kCurve;
        previous.action.heading =
            f.action.heading == Heading::kNone ? Heading::kLeft : f.action.heading;
        continue;
      }
      if (together && !previous.layered && CanCarryLayer(previous.action.kind) &&
          IsArmAction(f.action.kind)) {
        previous.layered = true;
        previous.layer = f.action;
        continue;
      }
      if (together && !previous.layered && IsArmAction(previous.action.kind) &&
          CanCarryLayer(f.action.kind)) {
        ReadPart swapped;
        swapped.action = f.action;
        swapped.layered = true;
        swapped.layer = previous.action;
        previous = swapped;
        continue;
      }
    }
    if (static_cast<int>(reading.parts.size()) < kMaxReadParts) reading.parts.push_back(part);
  }
  std::set<std::string> seen;
  for (const Item& item : items) {
    if (!item.used) continue;
    if (!item.word.empty() && seen.insert(item.word).second)
      reading.used_words.push_back(item.word);
    for (const std::string& word : item.source) {
      if (seen.insert(word).second) reading.used_words.push_back(word);
    }
  }
  return reading;
}

}  // namespace

PromptReading ReadPrompt(const std::string& text) {
  Work w;
  w.items = Classify(TokenizePrompt(text));
  SkipUnasked(w);
  FindMotions(w);
  NumberClauses(w);
  AttachModifiers(w);
  ReadJoins(w);
  MergeRepeats(w);
  return Compose(w);
}

namespace {}  // namespace

std::string DescribeAction(const ReadAction& a) {
  std::string out = MotionKindName(a.kind);
  switch (a.heading) {
    case Heading::kForward:
      out += " forward";
      break;
    case Heading::kBackward:
      out += " backward";
      break;
    case Heading::kLeft:
      out += " left";
      break;
    case Heading::kRight:
      out += " right";
      break;
    case Heading::kNone:
      break;
  }
  switch (a.side) {
    case BodySide::kLeft:
      out += " left";
      break;
    case BodySide::kRight:
      out += " right";
      break;
    case BodySide::kBoth:
      out += " both";
      break;
    case BodySide::kNone:
      break;
  }
  switch (a.style) {
    case ArmStyle::kForward:
      out += " forward";
      break;
    case ArmStyle::kSideways:
      out += " sideways";
      break;
    case ArmStyle::kUp:
      out += " up";
      break;
    case ArmStyle::kDown:
      out += " down";
      break;
    case ArmStyle::kNone:
      break;
  }
  switch (a.pace) {
    case Pace::kSlow:
      out += " slowly";
      break;
    case Pace::kFast:
      out += " quickly";
      break;
    case Pace::kNormal:
      out += " at a normal pace";
      break;
    case Pace::kNone:
      break;
  }
  const auto number = [](double v) {
    const double r = std::round(v * 10) / 10;
    std::string s = std::to_string(r);
    s.erase(s.find_last_not_of('0') + 1);
    if (!s.empty() && s.back() == '.') s.pop_back();
    return s;
  };
  if (a.angle_degrees > 0) out += " " + number(a.angle_degrees) + " deg";
  if (a.count > 0) out += " x" + std::to_string(a.count);
  if (a.distance_m > 0) out += " " + number(a.distance_m) + " m";
  if (a.steps > 0) out += " " + std::to_string(a.steps) + " steps";
  return out;
}

void PrintReaderWords(std::ostream& out) {
  out << "The prompt reader reads these words (any ending, or one letter off) as motions:\n";
  for (const auto& [kind, words] : MotionWordLists()) {
    std::string line = std::string("  ") + MotionKindName(kind) + ":";
    for (const std::string& word : words) {
      if (line.size() + 1 + word.size() > 100) {
        out << line << "\n";
        line = "   ";
      }
      line += " " + word;
    }
    out << line << "\n";
    if (kind == MotionKind::kWalk) {
      out << "    (step, pace: a walk, or side steps to a side; go, move, head, advance, ...: a "
             "walk\n     only with a direction or a distance)\n";
    }
  }
  out << "and directions (forward, ahead, back, backward, left, right, sideways, clockwise,\n"
         "counter-clockwise, around, up, down, out), hands and sides (right hand, left arm, both\n"
         "hands, one arm), speeds (slowly, quickly, briskly, ...), amounts in digits or words (3\n"
         "times, twice, 90 degrees, a quarter turn, half a turn, 2 metres, ten feet, four steps)\n"
         "and order (then, after, before, commas, sentences: one after the other; while, as, a\n"
         "gerund, or and: an arm action during a walk or a turn).\n";
}

std::string DescribePart(const ReadPart& part) {
  return part.layered ? DescribeAction(part.action) + " + " + DescribeAction(part.layer)
                      : DescribeAction(part.action);
}

}  // namespace kinema::model
