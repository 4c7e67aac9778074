// The reader's words (model/reading/prompt_reader.h): the verbs and nouns that name each kind
// of motion, and the words of directions and speeds. Built from the common English words for
// each kind of motion (WordNet's verb groups of walk, run, turn, jump, ... and everyday usage).
#pragma once

#include <initializer_list>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "model/reading/prompt_reader.h"

namespace kinema::model {

// A motion word: the kind it names and what it implies.
struct MotionWord {
  MotionKind kind;
  Heading heading = Heading::kNone;
  Pace pace = Pace::kNone;
  bool needs_heading = false;  // "goes", "moves": a motion only with a direction or distance
};

// The motion `word` names: a lexicon word with any ending, or, for a word of 5 letters or more
// that is nothing else, one letter off one ("walkin", "crouchs").
std::optional<MotionWord> FindMotion(const std::string& word);
// The direction a word gives (forward, back, left, clockwise, ...), misspellings of the long ones
// included.
std::optional<Heading> FindHeading(const std::string& word);
// The speed a word gives (slowly, briskly, at a normal pace, ...).
std::optional<Pace> FindPace(const std::string& word);

// The lexicon's words of each kind, as listed (for people).
const std::map<MotionKind, std::vector<std::string>>& MotionWordLists();
// "walk", "side-step", "turn", ...
const char* MotionKindName(MotionKind kind);

bool IsOneOf(const std::string& word, std::initializer_list<const char*> words);

}  // namespace kinema::model
