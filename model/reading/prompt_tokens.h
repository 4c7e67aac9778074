// The words of a typed prompt, as the prompt reader (model/reading/prompt_reader.h) sees them:
// lowercase runs of ASCII letters, numbers with their units, and clause punctuation.
//
// Numbers are read however people write them: digits ("3", "2.5", "180"), words ("three",
// "forty-five", "a hundred and eighty", "one and a half"), counts ("once", "twice", "a couple
// of", "a few"), fractions ("half", "a quarter"), and "°". A number followed by a unit becomes
// one token with the value in the unit's base: metres for lengths (metres, meters, m, feet, ft,
// yards, centimetres), degrees for angles (degrees, deg, turns, revolutions), or a count (times,
// steps, and the names of counted actions: "three jumps" is a count of 3 whose word is "jump").
#pragma once

#include <string>
#include <vector>

namespace kinema::model {

enum class TokenKind {
  kWord,      // a lowercase word: `text`
  kNumber,    // a bare number: `value`
  kCount,     // "N times", "twice", "N steps", "N jumps": `value`; `text` the counted noun's
              // stem for a counted action or step ("step", "jump"), "" for "times"
  kDistance,  // `value` metres
  kAngle,     // `value` degrees ("N turns" is 360 N)
  kBreak,     // , ; . ! ? : and the like: where a clause may end
};

struct PromptToken {
  TokenKind kind = TokenKind::kWord;
  std::string text;
  double value = 0.0;
  std::vector<std::string> source;  // the prompt's words a number token stands for
  bool operator==(const PromptToken& other) const {
    return kind == other.kind && text == other.text && value == other.value;
  }
};

// The tokens of `text`, any bytes accepted: non-ASCII bytes separate words (the UTF-8 degree
// sign reads as "degrees"), hyphens and apostrophes split or join words as English does
// ("counter-clockwise" -> "counter" "clockwise", "don't" -> "dont").
std::vector<PromptToken> TokenizePrompt(const std::string& text);

// `word` without an English inflection, as the hashing encoder strips it (walks, walking,
// walked -> walk; spinning -> spin; waves -> wav).
std::string WordStem(const std::string& word);

// Damerau-Levenshtein distance of two short strings (one transposition counts once).
int EditDistance(const std::string& a, const std::string& b);

}  // namespace kinema::model
