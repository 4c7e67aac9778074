#include "model/reading/prompt_tokens.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <map>
#include <optional>
#include <set>

namespace kinema::model {
namespace {

const std::map<std::string, double>& NumberWords() {
  static const std::map<std::string, double> kWords = {
      {"zero", 0},     {"one", 1},      {"two", 2},        {"three", 3},     {"four", 4},
      {"five", 5},     {"six", 6},      {"seven", 7},      {"eight", 8},     {"nine", 9},
      {"ten", 10},     {"eleven", 11},  {"twelve", 12},    {"thirteen", 13}, {"fourteen", 14},
      {"fifteen", 15}, {"sixteen", 16}, {"seventeen", 17}, {"eighteen", 18}, {"nineteen", 19},
      {"twenty", 20},  {"thirty", 30},  {"forty", 40},     {"fourty", 40},   {"fifty", 50},
      {"sixty", 60},   {"seventy", 70}, {"eighty", 80},    {"ninety", 90},   {"hundred", 100},
      {"dozen", 12},   {"single", 1},   {"couple", 2},     {"pair", 2},      {"few", 3},
      {"several", 3},  {"half", 0.5},   {"quarter", 0.25}, {"thrice", 3},    {"once", 1},
      {"twice", 2},    {"double", 2},   {"triple", 3},     {"eigth", 8},     {"nintey", 90}};
  return kWords;
}

// Units of length, in metres.
std::optional<double> LengthUnit(const std::string& word) {
  static const std::map<std::string, double> kUnits = {
      {"m", 1.0},           {"metre", 1.0},        {"metres", 1.0},        {"meter", 1.0},
      {"meters", 1.0},      {"mtrs", 1.0},         {"feet", 0.3048},       {"foot", 0.3048},
      {"ft", 0.3048},       {"yard", 0.9144},      {"yards", 0.9144},      {"yd", 0.9144},
      {"yds", 0.9144},      {"cm", 0.01},          {"centimetres", 0.01},  {"centimeters", 0.01},
      {"km", 1000.0},       {"kilometre", 1000.0}, {"kilometers", 1000.0}, {"kilometres", 1000.0},
      {"kilometer", 1000.0}};
  const auto it = kUnits.find(word);
  if (it == kUnits.end()) return std::nullopt;
  return it->second;
}

// Units of angle, in degrees.
std::optional<double> AngleUnit(const std::string& word) {
  static const std::map<std::string, double> kUnits = {
      {"degree", 1.0},       {"degrees", 1.0},       {"deg", 1.0},        {"degs", 1.0},
      {"degres", 1.0},       {"degree's", 1.0},      {"turn", 360.0},     {"turns", 360.0},
      {"revolution", 360.0}, {"revolutions", 360.0}, {"rotation", 360.0}, {"rotations", 360.0},
      {"spin", 360.0},       {"spins", 360.0},       {"circle", 360.0},   {"circles", 360.0}};
  const auto it = kUnits.find(word);
  if (it == kUnits.end()) return std::nullopt;
  return it->second;
}

// Nouns that count: "times", steps, and the counted actions.
std::optional<std::string> CountNoun(const std::string& word) {
  if (word == "times" || word == "time" || word == "x" || word == "repetitions" || word == "reps" ||
      word == "rep") {
    return std::string();
  }
  static const char* kNouns[] = {"bend", "step",   "pace",   "stride", "jump",  "hop",
                                 "leap", "squat",  "clap",   "kick",   "punch", "jab",
                                 "wave", "bounce", "crouch", "lunge"};
  const std::string stem = WordStem(word);
  for (const char* noun : kNouns) {
    if (stem == noun || stem == WordStem(noun)) return std::string(noun);
  }
  return std::nullopt;
}

// "two turns", "half a spin": the unit also names the motion, so its word stays ("circle" and
// the like read as a turn: "two full circles" on the spot).
void PushTurnWord(const std::string& unit, std::vector<PromptToken>* out) {
  if (unit.rfind("deg", 0) == 0) return;
  out->push_back({TokenKind::kWord, unit.rfind("spin", 0) == 0 ? "spin" : "turn", 0.0, {}});
}

bool IsDigits(const std::string& word) {
  if (word.empty()) return false;
  bool dot = false;
  for (char c : word) {
    if (c == '.') {
      if (dot) return false;
      dot = true;
    } else if (!std::isdigit(static_cast<unsigned char>(c))) {
      return false;
    }
  }
  return std::isdigit(static_cast<unsigned char>(word.front())) &&
         std::isdigit(static_cast<unsigned char>(word.back()));
}

// Splits the text into raw words and breaks. Digits keep a decimal point ("2.5"); a number
// written against its unit ("3m", "90deg", "10ft") is split into the two.
std::vector<PromptToken> RawTokens(const std::string& text) {
  std::vector<PromptToken> out;
  std::string word;
  const auto flush = [&] {
    if (word.empty()) return;
    size_t digits = 0;
    while (digits < word.size() &&
           (std::isdigit(static_cast<unsigned char>(word[digits])) || word[digits] == '.')) {
      ++digits;
    }
    if (digits > 0 && digits < word.size() && IsDigits(word.substr(0, digits))) {
      out.push_back({TokenKind::kWord, word.substr(0, digits), 0.0, {}});
      out.push_back({TokenKind::kWord, word.substr(digits), 0.0, {}});
    } else {
      while (!word.empty() && word.back() == '.') word.pop_back();
      if (!word.empty()) out.push_back({TokenKind::kWord, word, 0.0, {}});
    }
    word.clear();
  };
  const auto brk = [&] {
    flush();
    if (!out.empty() && out.back().kind != TokenKind::kBreak)
      out.push_back({TokenKind::kBreak, "", 0.0, {}});
  };
  for (size_t i = 0; i < text.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    if (c == 0xC2 && i + 1 < text.size() && static_cast<unsigned char>(text[i + 1]) == 0xB0) {
      flush();
      out.push_back({TokenKind::kWord, "degrees", 0.0, {}});
      ++i;
    } else if (c >= 128) {
      flush();
    } else if (std::isalnum(c)) {
      word.push_back(static_cast<char>(std::tolower(c)));
    } else if (c == '.' && !word.empty() && std::isdigit(static_cast<unsigned char>(word.back())) &&
               i + 1 < text.size() && std::isdigit(static_cast<unsigned char>(text[i + 1]))) {
      word.push_back('.');
    } else if (c == '\'') {
      // "don't" -> "dont"; the possessive "'s" is dropped ("robot's" -> "robot").
      if (i + 1 < text.size() && (text[i + 1] == 's' || text[i + 1] == 'S') &&
          (i + 2 >= text.size() || !std::isalpha(static_cast<unsigned char>(text[i + 2])))) {
        ++i;
      }
    } else if (c == ',' || c == ';' || c == '.' || c == '!' || c == '?' || c == ':' || c == '(' ||
               c == ')') {
      brk();
    } else {
      flush();
    }
  }
  flush();
  while (!out.empty() && out.back().kind == TokenKind::kBreak) out.pop_back();
  return out;
}

// Reads a number starting at words[i]; returns its value and sets *end past it.
std::optional<double> ReadNumber(const std::vector<PromptToken>& words, size_t i, size_t* end) {
  const auto word = [&](size_t k) -> const std::string& {
    static const std::string kEmpty;
    return k < words.size() && words[k].kind == TokenKind::kWord ? words[k].text : kEmpty;
  };
  const auto value_of = [&](size_t k) -> std::optional<double> {
    const std::string& w = word(k);
    if (IsDigits(w)) return std::stod(w);
    const auto it = NumberWords().find(w);
    if (it == NumberWords().end()) return std::nullopt;
    return it->second;
  };
  size_t k = i;
  // "a hundred", "a half", "a quarter", "a couple of", "a few", "a dozen"; "an eighth" is rare.
  if (word(k) == "a" || word(k) == "an") {
    const std::string& next = word(k + 1);
    if (next == "hundred" || next == "half" || next == "quarter" || next == "couple" ||
        next == "few" || next == "dozen" || next == "pair" || next == "single") {
      ++k;
    } else {
      return std::nullopt;
    }
  }
  std::optional<double> first = value_of(k);
  if (!first) return std::nullopt;
  const std::string first_word = word(k);
  double total = *first;
  ++k;
  if (first_word == "couple" || first_word == "few" || first_word == "pair" ||
      first_word == "dozen") {
    if (word(k) == "of") ++k;
    *end = k;
    return total;
  }
  if (first_word == "once" || first_word == "twice" || first_word == "thrice") {
    *end = k;
    return total;
  }
  // Compound number words: "forty five", "a hundred and eighty", "one hundred thirty five",
  // "one and a half", "two and a half".
  if (!IsDigits(first_word)) {
    for (;;) {
      const std::string& w = word(k);
      if (w == "hundred" && total >= 1 && total < 10) {
        total *= 100;
        ++k;
        continue;
      }
      if (w == "and" && (word(k + 1) == "a" || word(k + 1) == "an") && word(k + 2) == "half") {
        total += 0.5;
        k += 3;
        break;
      }
      if (w == "and" && total >= 100) {
        const std::optional<double> v = value_of(k + 1);
        if (v && *v < 100 && *v >= 1) {
          ++k;
          continue;
        }
        break;
      }
      const std::optional<double> v = value_of(k);
      if (v && !IsDigits(w) && *v >= 1 && *v < 10 && std::fmod(total, 100) >= 20 &&
          std::fmod(total, 10) == 0) {
        total += *v;
        ++k;
        continue;
      }
      if (v && !IsDigits(w) && *v >= 1 && *v < 100 && total >= 100 && std::fmod(total, 100) == 0) {
        total += *v;
        ++k;
        continue;
      }
      break;
    }
  } else if (word(k) == "and" && (word(k + 1) == "a" || word(k + 1) == "an") &&
             word(k + 2) == "half") {
    total += 0.5;
    k += 3;
  }
  *end = k;
  return total;
}

}  // namespace

std::string WordStem(const std::string& word) {
  const auto ends_with = [&](const char* suffix) {
    const size_t n = std::char_traits<char>::length(suffix);
    return word.size() > n + 2 && word.compare(word.size() - n, n, suffix) == 0;
  };
  std::string stem = word;
  for (const char* suffix : {"ing", "ed", "es", "s"}) {
    if (ends_with(suffix)) {
      stem = word.substr(0, word.size() - std::char_traits<char>::length(suffix));
      break;
    }
  }
  if (stem.size() > 3 && stem.back() == 'e') stem.pop_back();
  if (stem.size() > 3 && stem[stem.size() - 1] == stem[stem.size() - 2] &&
      std::string("aeiouls").find(stem.back()) == std::string::npos) {
    stem.pop_back();  // "spinn" -> "spin", but "roll" and "fall" stay
  }
  return stem;
}

int EditDistance(const std::string& a, const std::string& b) {
  const size_t n = a.size(), m = b.size();
  std::vector<std::vector<int>> d(n + 1, std::vector<int>(m + 1, 0));
  for (size_t i = 0; i <= n; ++i) d[i][0] = static_cast<int>(i);
  for (size_t j = 0; j <= m; ++j) d[0][j] = static_cast<int>(j);
  for (size_t i = 1; i <= n; ++i) {
    for (size_t j = 1; j <= m; ++j) {
      const int cost = a[i - 1] == b[j - 1] ? 0 : 1;
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1]) {
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
      }
    }
  }
  return d[n][m];
}

std::vector<PromptToken> TokenizePrompt(const std::string& text) {
  const std::vector<PromptToken> raw = RawTokens(text);
  std::vector<PromptToken> out;
  // The words raw[from, to) become the source of the number token pushed last.
  const auto source = [&](size_t from, size_t to) {
    for (size_t k = out.size(); k-- > 0;) {
      if (out[k].kind != TokenKind::kWord) {
        for (size_t r = from; r < to && r < raw.size(); ++r) out[k].source.push_back(raw[r].text);
        return;
      }
    }
  };
  for (size_t i = 0; i < raw.size();) {
    if (raw[i].kind == TokenKind::kBreak) {
      out.push_back(raw[i++]);
      continue;
    }
    size_t end = i;
    const std::optional<double> number = ReadNumber(raw, i, &end);
    if (!number) {
      out.push_back(raw[i++]);
      continue;
    }
    const std::string first =
        raw[i].text == "a" || raw[i].text == "an" ? raw[i + 1].text : raw[i].text;
    // "once"/"twice"/"thrice" are counts by themselves.
    if (first == "once" || first == "twice" || first == "thrice") {
      out.push_back({TokenKind::kCount, "", *number, {}});
      source(i, end);
      i = end;
      continue;
    }
    // The unit may follow after adjectives ("three small steps", "two full turns", "a few deep
    // knee bends").
    size_t unit = end;
    static const std::set<std::string> kAdjectives = {
        "full",  "complete", "small", "big",  "quick", "slow",    "short", "long",  "more",
        "whole", "little",   "large", "high", "tiny",  "careful", "deep",  "knee",  "quick",
        "big",   "giant",    "baby",  "fast", "low",   "good",    "hard",  "strong"};
    while (unit < raw.size() && unit < end + 2 && raw[unit].kind == TokenKind::kWord &&
           kAdjectives.count(raw[unit].text) > 0) {
      ++unit;
    }
    const std::string unit_word =
        unit < raw.size() && raw[unit].kind == TokenKind::kWord ? raw[unit].text : "";
    // "on one foot" is a stance, not a length.
    const bool stance = unit_word == "foot" && *number == 1;
    if (const std::optional<double> metres = stance ? std::nullopt : LengthUnit(unit_word)) {
      out.push_back({TokenKind::kDistance, "", *number * *metres, {}});
      source(i, unit + 1);
      i = unit + 1;
    } else if (const std::optional<double> degrees = AngleUnit(unit_word)) {
      out.push_back({TokenKind::kAngle, "", *number * *degrees, {}});
      source(i, unit + 1);
      PushTurnWord(unit_word, &out);
      i = unit + 1;
    } else if (const std::optional<std::string> noun = CountNoun(unit_word)) {
      out.push_back({TokenKind::kCount, *noun, *number, {}});
      source(i, noun->empty() ? unit + 1 : end);
      // The counted action's own words stay: "three jumps" also says "jump", "two knee bends"
      // "knee bends".
      if (!noun->empty()) {
        for (size_t k = end; k <= unit; ++k)
          out.push_back({TokenKind::kWord, raw[k].text, 0.0, {}});
      }
      i = unit + 1;
    } else {
      // "half a turn", "a quarter of a turn", "half a metre".
      size_t of = end;
      if (of < raw.size() && raw[of].text == "of") ++of;
      if ((first == "half" || first == "quarter") && of + 1 < raw.size() &&
          (raw[of].text == "a" || raw[of].text == "an") && LengthUnit(raw[of + 1].text)) {
        out.push_back({TokenKind::kDistance, "", *number * *LengthUnit(raw[of + 1].text), {}});
        source(i, of + 2);
        i = of + 2;
        continue;
      }
      if ((first == "half" || first == "quarter") && of + 1 < raw.size() &&
          (raw[of].text == "a" || raw[of].text == "an") && AngleUnit(raw[of + 1].text)) {
        out.push_back({TokenKind::kAngle, "", *number * *AngleUnit(raw[of + 1].text), {}});
        source(i, of + 2);
        PushTurnWord(raw[of + 1].text, &out);
        i = of + 2;
        continue;
      }
      // "do a 180", "a 360": a turn in degrees by itself.
      if (IsDigits(raw[i].text) &&
          (*number == 180 || *number == 360 || *number == 540 || *number == 720)) {
        out.push_back({TokenKind::kAngle, "", *number, {}});
        source(i, end);
        out.push_back({TokenKind::kWord, "turn", 0.0, {}});
        i = end;
        continue;
      }
      // "half" and "quarter" alone are words the reader reads in context ("halfway").
      if (first == "half" || first == "quarter") {
        for (size_t k = i; k < end; ++k) out.push_back(raw[k]);
      } else {
        out.push_back({TokenKind::kNumber, "", *number, {}});
        source(i, end);
      }
      i = end;
    }
  }
  return out;
}

}  // namespace kinema::model
