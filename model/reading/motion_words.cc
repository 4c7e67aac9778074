#include "model/reading/motion_words.h"

#include <cstdlib>
#include <set>

#include "model/reading/prompt_tokens.h"

namespace kinema::model {
namespace {

// Stems of the verbs (and nouns) that name a motion. Built from the common English words for
// each kind of motion (WordNet's verb groups of walk, run, turn, jump, ... and everyday usage).
struct MotionLexicon {
  std::map<std::string, MotionWord> stems;               // stem -> the motion it names
  std::map<MotionKind, std::vector<std::string>> words;  // as listed, for people
};

const MotionLexicon& Lexicon() {
  static const MotionLexicon kLexicon = [] {
    MotionLexicon lexicon;
    std::map<std::string, MotionWord>& m = lexicon.stems;
    const auto add = [&](std::initializer_list<const char*> words, MotionWord word) {
      for (const char* w : words) {
        m.emplace(WordStem(w), word);
        lexicon.words[word.kind].push_back(w);
      }
    };
    add({"walk", "walks", "stride", "march", "tread", "hike", "strut", "promenade", "stomp", "trek",
         "perambulate", "ambulate", "footstep"},
        {MotionKind::kWalk});
    add({"stroll", "amble",   "saunter", "wander", "trudge",  "plod",   "tiptoe",
         "limp",   "mosey",   "creep",   "sneak",  "shuffle", "toddle", "meander",
         "dawdle", "stagger", "totter",  "waddle", "lumber",  "hobble", "inch"},
        {MotionKind::kWalk, Heading::kNone, Pace::kSlow});
    add({"hurry", "hasten", "scurry", "scuttle", "hustle", "speedwalk"},
        {MotionKind::kWalk, Heading::kNone, Pace::kFast});
    add({"go", "goes", "went", "head", "proceed", "advance", "travel", "move", "come", "progress",
         "approach", "continue", "journey"},
        {MotionKind::kWalk, Heading::kNone, Pace::kNone, true});
    add({"retreat", "backpedal", "reverse", "recede", "withdraw"},
        {MotionKind::kWalk, Heading::kBackward});
    add({"jog", "trot", "lope"}, {MotionKind::kJog});
    add({"run", "ran", "sprint", "dash", "race", "rush", "bolt", "gallop", "scamper", "flee",
         "charge", "zoom"},
        {MotionKind::kRun});
    add({"sidestep", "strafe", "slide", "scoot", "sidle"}, {MotionKind::kSidestep});
    add({"turn", "rotate", "rotation", "pivot", "swivel", "face", "wheel", "revolve"},
        {MotionKind::kTurn});
    add({"spin", "spun", "twirl", "pirouette", "whirl", "twist", "revolution"},
        {MotionKind::kSpin});
    add({"curve", "arc", "swerve", "veer"}, {MotionKind::kCurve});
    add({"circle", "loop", "orbit", "encircle", "circumnavigate"}, {MotionKind::kCircle});
    add({"jump", "leap", "leapt", "hop", "bounce", "spring", "sprang", "bound", "vault"},
        {MotionKind::kJump});
    add({"squat", "squatting"}, {MotionKind::kSquat});
    add({"crouch", "duck", "hunker", "stoop", "cower", "kneel", "knelt", "huddle"},
        {MotionKind::kCrouch});
    add({"wave", "greet", "wag", "hello", "goodbye", "bye", "farewell"}, {MotionKind::kWave});
    add({"raise", "lift", "elevate", "hoist", "uplift", "rise", "raised", "lifted"},
        {MotionKind::kRaiseArms});
    add({"reach", "grab", "grasp", "extend", "stretch", "point", "outstretch"},
        {MotionKind::kReach});
    add({"kick", "punt", "boot"}, {MotionKind::kKick});
    add({"punch", "jab", "box", "strike", "hit", "uppercut", "sock", "hook"}, {MotionKind::kPunch});
    add({"clap", "applaud", "applause"}, {MotionKind::kClap});
    add({"stand", "stood", "stay", "wait", "remain", "idle", "rest", "pause", "freeze", "linger",
         "loiter", "hover", "relax"},
        {MotionKind::kIdle});
    return lexicon;
  }();
  return kLexicon;
}

const std::map<std::string, MotionWord>& MotionWords() { return Lexicon().stems; }

// Words that are never motions, however close they are spelt to one.
bool NeverMotion(const std::string& word) {
  static const std::set<std::string> kWords = {
      "wall",  "talk",   "walkway", "turner", "runner", "jumper",  "band",   "hand",   "back",
      "pace",  "space",  "place",   "base",   "case",   "left",    "right",  "hold",   "cold",
      "bold",  "rant",   "hunk",    "went",   "want",   "wand",    "stance", "stance", "hands",
      "head",  "heads",  "dance",   "dances", "danced", "dancing", "play",   "plays",  "played",
      "lunch", "bunch",  "hunch",   "punchy", "sit",    "sits",    "fit",    "gait",   "sway",
      "clasp", "grip",   "goal",    "gone",   "lap",    "slap",    "flap",   "mode",   "mood",
      "rover", "rowing", "mover",   "ship",   "skip",   "stop",    "step",   "steps",  "stops",
      "lie",   "lies",   "fall",    "falls",  "roll"};
  return kWords.count(word) > 0;
}

}  // namespace

const std::map<MotionKind, std::vector<std::string>>& MotionWordLists() { return Lexicon().words; }

bool IsOneOf(const std::string& w, std::initializer_list<const char*> words) {
  for (const char* x : words) {
    if (w == x) return true;
  }
  return false;
}

// A motion word within one edit of a lexicon stem (typing slips: "walkin", "crouchs",
// "backwrds"): only words of 5 letters or more, and only when the word is nothing else.
std::optional<MotionWord> FindMotion(const std::string& word) {
  if (NeverMotion(word)) return std::nullopt;
  const std::string stem = WordStem(word);
  const auto& words = MotionWords();
  if (const auto it = words.find(stem); it != words.end()) return it->second;
  if (const auto it = words.find(word); it != words.end()) return it->second;
  if (word.size() < 5) return std::nullopt;
  // "walkin" (a dropped g), "jumpin".
  if (word.size() > 4 && word.compare(word.size() - 2, 2, "in") == 0) {
    if (const auto it = words.find(WordStem(word + "g")); it != words.end()) return it->second;
  }
  for (const auto& [lexeme, motion] : words) {
    if (lexeme.size() >= 4 &&
        std::abs(static_cast<int>(lexeme.size()) - static_cast<int>(stem.size())) <= 1 &&
        EditDistance(stem, lexeme) <= 1) {
      return motion;
    }
  }
  return std::nullopt;
}

// Heading words, misspellings one edit away included for the long ones.
std::optional<Heading> FindHeading(const std::string& w) {
  if (IsOneOf(w, {"forward", "forwards", "ahead", "straight", "onward", "onwards", "front",
                  "frontward", "frontwards", "forth", "toward", "towards"})) {
    return Heading::kForward;
  }
  if (IsOneOf(w, {"backward", "backwards", "back", "backwardly", "behind", "rear", "rearward",
                  "rearwards", "backs", "backed", "backing"})) {
    return Heading::kBackward;
  }
  if (IsOneOf(w, {"left", "leftward", "leftwards", "lefthand", "counterclockwise", "anticlockwise",
                  "widdershins", "port"})) {
    return Heading::kLeft;
  }
  if (IsOneOf(w, {"right", "rightward", "rightwards", "righthand", "clockwise", "starboard"})) {
    return Heading::kRight;
  }
  if (w.size() >= 7) {
    for (const char* f : {"forward", "forwards"}) {
      if (EditDistance(w, f) <= 1) return Heading::kForward;
    }
    for (const char* b : {"backward", "backwards"}) {
      if (EditDistance(w, b) <= 1) return Heading::kBackward;
    }
    if (EditDistance(w, "clockwise") <= 1) return Heading::kRight;
  }
  return std::nullopt;
}

std::optional<Pace> FindPace(const std::string& w) {
  if (IsOneOf(w, {"slow",        "slowly",      "slower",    "leisurely", "leisure",   "unhurried",
                  "unhurriedly", "careful",     "carefully", "gentle",    "gently",    "calm",
                  "calmly",      "lazy",        "lazily",    "relaxed",   "sluggish",  "sluggishly",
                  "cautious",    "cautiously",  "lethargic", "languid",   "languidly", "snail",
                  "gradual",     "deliberately"})) {
    return Pace::kSlow;
  }
  if (IsOneOf(w, {"quick",      "quickly",  "fast",    "faster",    "brisk", "briskly",
                  "rapid",      "rapidly",  "hurried", "hurriedly", "swift", "swiftly",
                  "speedy",     "speedily", "hastily", "hasty",     "hurry", "energetically",
                  "vigorously", "speed",    "urgently"})) {
    return Pace::kFast;
  }
  if (IsOneOf(w, {"normal", "normally", "ordinary", "regular", "moderate", "steady", "steadily",
                  "average", "usual", "comfortable", "natural", "naturally", "medium"})) {
    return Pace::kNormal;
  }
  return std::nullopt;
}

const char* MotionKindName(MotionKind k) {
  switch (k) {
    case MotionKind::kIdle:
      return "stand";
    case MotionKind::kWalk:
      return "walk";
    case MotionKind::kJog:
      return "jog";
    case MotionKind::kRun:
      return "run";
    case MotionKind::kWalkSideways:
      return "walk sideways";
    case MotionKind::kSidestep:
      return "side-step";
    case MotionKind::kTurn:
      return "turn";
    case MotionKind::kSpin:
      return "spin";
    case MotionKind::kCurve:
      return "curve";
    case MotionKind::kCircle:
      return "circle";
    case MotionKind::kJump:
      return "jump";
    case MotionKind::kSquat:
      return "squat";
    case MotionKind::kCrouch:
      return "crouch";
    case MotionKind::kWave:
      return "wave";
    case MotionKind::kRaiseArms:
      return "raise";
    case MotionKind::kReach:
      return "reach";
    case MotionKind::kKick:
      return "kick";
    case MotionKind::kPunch:
      return "punch";
    case MotionKind::kClap:
      return "clap";
  }
  return "?";
}

}  // namespace kinema::model
