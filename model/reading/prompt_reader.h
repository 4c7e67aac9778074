// Reads what a typed prompt asks for: the motions, in order, each with its direction, side and
// amount, and an arm action done at the same time as a walk or a turn.
//
// Why: the default model learnt from captions of a small, regular grammar (model/dataset/
// captions.h). People write "she backs up two metres", "Take three steps forward.", "after
// waving, the robot turns around", "walks ahead while waving the right hand", with other verbs,
// subjects, word orders, numbers as digits and clauses the grammar never had. The reader finds
// the motion words (a verb lexicon per kind of motion, its synonyms, misspellings one edit
// away), the modifiers (directions, sides, speeds, amounts) and the clause structure
// (sequence: "then", "after", "before", commas, sentences; simultaneity: "while", "as", a
// gerund, "and" joining a walk or turn to an arm action), and writes each part as the caption
// the model was trained on (model/reading/canonical_caption.h).
//
// What it does not know it leaves out and reports: an action must be named by a motion word for
// the reader to see it. A prompt with no motion word ("a person dances the salsa") reads as
// nothing, and the caller says so rather than guess.
//
// Pure functions, thread-safe.
#pragma once

#include <ostream>
#include <string>
#include <vector>

namespace kinema::model {

// The kinds of motion the data set generates (each a family or a family with a direction).
enum class MotionKind {
  kIdle,
  kWalk,  // forward or backward (direction), walking speed
  kJog,
  kRun,
  kWalkSideways,  // walking sideways (direction left or right)
  kSidestep,      // discrete side steps (direction left or right), count
  kTurn,          // in place by an angle (direction left or right; 180: around)
  kSpin,          // fast whole turns (direction left = counter-clockwise)
  kCurve,         // walking along a curve (direction left or right)
  kCircle,        // walking in a circle
  kJump,          // in place (direction none) or forward, backward, left, right; count
  kSquat,         // count
  kCrouch,
  kWave,       // side
  kRaiseArms,  // side, style
  kReach,      // side, style (forward, up, down)
  kKick,       // side (the leg), count
  kPunch,      // side, count
  kClap,       // count
};

enum class Heading { kNone, kForward, kBackward, kLeft, kRight };
enum class BodySide { kNone, kLeft, kRight, kBoth };
enum class Pace { kNone, kSlow, kNormal, kFast };
enum class ArmStyle { kNone, kForward, kSideways, kUp, kDown };

// One motion as the prompt states it; 0 / kNone: not stated.
struct ReadAction {
  MotionKind kind = MotionKind::kIdle;
  Heading heading = Heading::kNone;  // travel, turn or jump direction
  BodySide side = BodySide::kNone;   // hand, arm or leg
  ArmStyle style = ArmStyle::kNone;  // raise and reach
  Pace pace = Pace::kNone;
  double angle_degrees = 0.0;  // turns and spins (> 0)
  int count = 0;               // jumps, squats, kicks, punches, claps, side steps, raises
  double distance_m = 0.0;     // walks, runs, side steps
  int steps = 0;               // "takes four steps"
  bool operator==(const ReadAction& other) const;
};

// What plays at one time: a motion and, optionally, an arm action over it.
struct ReadPart {
  ReadAction action;
  bool layered = false;  // `layer` plays on the arms during `action` (a walk or a turn)
  ReadAction layer;
};

struct PromptReading {
  std::vector<ReadPart> parts;  // in the order they play; empty: no motion word was found
  // The prompt's words the reader used to read it (motion words, modifiers, numbers' words
  // count as used). Lowercase, each once.
  std::vector<std::string> used_words;
  bool understood() const { return !parts.empty(); }
};

// At most this many parts are read from one prompt; the rest is left out.
inline constexpr int kMaxReadParts = 4;

PromptReading ReadPrompt(const std::string& text);

// For messages: "walk forward slowly", "turn left 90 deg", "walk forward + wave right hand".
std::string DescribeAction(const ReadAction& action);
std::string DescribePart(const ReadPart& part);

// What the reader reads, for people (kinema_generation --vocabulary).
void PrintReaderWords(std::ostream& out);

}  // namespace kinema::model
