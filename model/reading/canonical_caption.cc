#include "model/reading/canonical_caption.h"

#include <algorithm>
#include <cmath>

namespace kinema::model {
namespace {

// " twice", " three times"; "" for none or one.
std::string Times(int n) {
  if (n <= 1) return "";
  if (n == 2) return " twice";
  return " " + CaptionNumber(n) + " times";
}

std::string SideWord(Heading heading) { return heading == Heading::kRight ? "right" : "left"; }

std::string Hand(BodySide side) {
  return side == BodySide::kBoth
             ? "both hands"
             : std::string("the ") + (side == BodySide::kLeft ? "left" : "right") + " hand";
}

std::string Arm(BodySide side) {
  return side == BodySide::kBoth
             ? "both arms"
             : std::string("the ") + (side == BodySide::kLeft ? "left" : "right") + " arm";
}

std::string Adverb(Pace pace) {
  if (pace == Pace::kSlow) return " slowly";
  if (pace == Pace::kFast) return " quickly";
  return "";
}

// The training grammar's angle words, to the nearest 45 degrees within [45, 180].
std::string AngleWords(double degrees) {
  return CaptionAngle(std::clamp(static_cast<int>(std::lround(degrees / 45.0)), 1, 4) * 45);
}

std::string SpinWords(double degrees) {
  const double turns = degrees / 360.0;
  if (turns <= 0) return "one full turn";
  if (turns < 0.75) return "half a turn";
  if (turns < 1.25) return "one full turn";
  if (turns < 1.75) return "one and a half turns";
  return "two full turns";
}

// "three metres", "one and a half metres", "half a metre", as the data set's captions say a
// distance (whole metres, half metres below 3 m).
std::string DistanceWords(double metres) {
  const double stated = metres < 3.0 ? 0.5 * std::round(2.0 * metres) : std::round(metres);
  const int whole = static_cast<int>(std::floor(std::max(stated, 0.5)));
  const bool half = stated - whole > 0.25;
  if (whole == 0) return "half a metre";
  const std::string number = whole <= 12 ? CaptionNumber(whole) : std::to_string(whole);
  return number + (half ? " and a half metres" : whole == 1 ? " metre" : " metres");
}

// A straight walk, jog or run that states how far it goes, or "" when it states nothing.
std::string DistancePhrase(const ReadAction& a) {
  const bool back = a.heading == Heading::kBackward;
  if (a.kind == MotionKind::kWalk && a.steps >= 2 && a.steps <= 12 && a.distance_m == 0) {
    return "takes " + CaptionNumber(a.steps) + (back ? " steps backward" : " steps forward");
  }
  if (a.distance_m < 0.25) return "";
  const std::string d = DistanceWords(a.distance_m);
  if (a.kind == MotionKind::kWalk) return back ? "walks backward " + d : "walks forward " + d;
  if (a.kind == MotionKind::kJog) return "jogs forward " + d;
  if (a.kind == MotionKind::kRun)
    return a.pace == Pace::kSlow ? "jogs forward " + d : "runs forward " + d;
  return "";
}

// The verb phrase of one action.
std::string Phrase(const ReadAction& a, const CanonicalCaptionOptions& options) {
  if (options.distances) {
    if (std::string phrase = DistancePhrase(a); !phrase.empty()) return phrase;
  }
  switch (a.kind) {
    case MotionKind::kIdle:
      return "stands still";
    case MotionKind::kWalk:
      // The data set walks backward only slowly.
      return a.heading == Heading::kBackward ? "walks backward slowly"
                                             : "walks forward" + Adverb(a.pace);
    case MotionKind::kJog:
      return "jogs forward";
    case MotionKind::kRun:
      return a.pace == Pace::kSlow ? "jogs forward" : "runs forward";
    case MotionKind::kWalkSideways:
      return "walks sideways to the " + SideWord(a.heading);
    case MotionKind::kSidestep: {
      const int n = a.count > 0 ? std::clamp(a.count, 1, 6) : 2;
      return n == 1 ? "takes a step to the " + SideWord(a.heading)
                    : "takes " + CaptionNumber(n) + " steps to the " + SideWord(a.heading);
    }
    case MotionKind::kTurn: {
      const double degrees = a.angle_degrees > 0 ? a.angle_degrees : 90.0;
      if (degrees >= 157.5) {
        return a.heading == Heading::kLeft || a.heading == Heading::kRight
                   ? "turns around to the " + SideWord(a.heading)
                   : "turns around";
      }
      return "turns to the " + SideWord(a.heading) + " " + AngleWords(degrees);
    }
    case MotionKind::kSpin: {
      const std::string amount = SpinWords(a.angle_degrees);
      if (a.heading == Heading::kLeft) return "spins around counter-clockwise " + amount;
      if (a.heading == Heading::kRight) return "spins around clockwise " + amount;
      return "spins around " + amount;
    }
    case MotionKind::kCurve:
      return "walks in a curve to the " + SideWord(a.heading);
    case MotionKind::kCircle:
      return a.heading == Heading::kLeft || a.heading == Heading::kRight
                 ? "walks in a circle to the " + SideWord(a.heading)
                 : "walks in a circle";
    case MotionKind::kJump: {
      const std::string n = Times(std::min(a.count, 4));
      switch (a.heading) {
        case Heading::kForward:
          return "jumps forward" + n;
        case Heading::kBackward:
          return "jumps backward" + n;
        case Heading::kLeft:
        case Heading::kRight:
          return "jumps to the " + SideWord(a.heading) + n;
        case Heading::kNone:
          break;
      }
      return "jumps in place" + n;
    }
    case MotionKind::kSquat:
      return a.count == 1 ? "squats once" : "squats" + Times(std::min(a.count, 6));
    case MotionKind::kCrouch:
      return "crouches down";
    case MotionKind::kWave:
      return "waves with " + Hand(a.side);
    case MotionKind::kRaiseArms: {
      const std::string n = Times(std::min(a.count, 4));
      if (a.style == ArmStyle::kForward) return "raises " + Arm(a.side) + " forward" + n;
      if (a.style == ArmStyle::kSideways) return "raises " + Arm(a.side) + " to the side" + n;
      return "raises " + Arm(a.side) + " above the head" + n;
    }
    case MotionKind::kReach:
      if (a.style == ArmStyle::kUp) return "reaches forward and up with " + Hand(a.side);
      if (a.style == ArmStyle::kDown) return "reaches forward and down with " + Hand(a.side);
      return "reaches forward with " + Hand(a.side);
    case MotionKind::kKick:
      return std::string("kicks with the ") + (a.side == BodySide::kLeft ? "left" : "right") +
             " leg" + Times(std::min(a.count, 5));
    case MotionKind::kPunch:
      if (a.side == BodySide::kBoth) return "punches with both fists" + Times(std::min(a.count, 8));
      return std::string("punches forward with the ") +
             (a.side == BodySide::kLeft ? "left" : "right") + " hand" + Times(std::min(a.count, 8));
    case MotionKind::kClap:
      return "claps the hands" + Times(a.count > 0 ? std::min(a.count, 8) : 4);
  }
  return "stands still";
}

// An arm action done during another motion: "waving the right hand".
std::string LayerPhrase(const ReadAction& a) {
  switch (a.kind) {
    case MotionKind::kWave:
      return "waving " + Hand(a.side);
    case MotionKind::kRaiseArms:
      return "raising " + Arm(a.side);
    case MotionKind::kPunch:
      return "punching with " + Hand(a.side);
    case MotionKind::kClap:
      return "clapping the hands";
    case MotionKind::kReach:
      return "reaching forward with " +
             Hand(a.side == BodySide::kLeft ? BodySide::kLeft : BodySide::kRight);
    default:
      return "";
  }
}

}  // namespace

std::string CaptionNumber(int n) {
  static const char* kWords[] = {
      "zero",     "one",     "two",     "three",     "four",     "five",     "six",
      "seven",    "eight",   "nine",    "ten",       "eleven",   "twelve",   "thirteen",
      "fourteen", "fifteen", "sixteen", "seventeen", "eighteen", "nineteen", "twenty"};
  return kWords[std::clamp(n, 0, 20)];
}

std::string CaptionAngle(int degrees) {
  switch (degrees) {
    case 45:
      return "forty-five degrees";
    case 90:
      return "ninety degrees";
    case 135:
      return "a hundred and thirty-five degrees";
    case 180:
      return "a hundred and eighty degrees";
    default:
      return std::to_string(degrees) + " degrees";
  }
}

std::string CanonicalCaption(const ReadPart& part, const CanonicalCaptionOptions& options) {
  std::string caption = "a person " + Phrase(part.action, options);
  if (part.layered) {
    const std::string layer = LayerPhrase(part.layer);
    if (!layer.empty()) caption += " while " + layer;
  }
  return caption;
}

}  // namespace kinema::model
