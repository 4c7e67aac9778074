#include "model/evaluation/prompt_set.h"

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <fstream>
#include <set>

namespace kinema::model {
namespace {

// The values a parameter key takes: a positive number, or one of a few words.
bool ValidValue(const std::string& key, const std::string& value) {
  if (key == "speed") return value == "slow" || value == "fast";
  if (key == "side") return value == "left" || value == "right";
  if (key == "direction") {
    return value == "forward" || value == "up" || value == "left" || value == "right";
  }
  char* end = nullptr;
  const double number = std::strtod(value.c_str(), &end);
  if (value.empty() || *end != '\0' || !(number > 0)) return false;
  const bool whole = key == "steps" || key == "count" || key == "turns";
  return !whole || number == static_cast<double>(static_cast<long>(number));
}

// Splits at `separator` outside brackets.
std::vector<std::string> SplitOutsideBrackets(const std::string& text, char separator) {
  std::vector<std::string> pieces(1);
  int depth = 0;
  for (char c : text) {
    if (c == '(') ++depth;
    if (c == ')') --depth;
    if (c == separator && depth == 0) {
      pieces.emplace_back();
    } else {
      pieces.back().push_back(c);
    }
  }
  return pieces;
}

class LineReader {
 public:
  LineReader(std::string path, int line) : where_(std::move(path) + ":" + std::to_string(line)) {}

  [[noreturn]] void Fail(const std::string& what) const {
    throw PromptSetError(where_ + ": " + what);
  }

  // "k=v;k=v" (or "-") for `family`, checked against its keys.
  std::map<std::string, std::string> Params(const std::string& family, const std::string& text,
                                            const std::vector<std::string>& keys) const {
    std::map<std::string, std::string> params;
    if (text == "-") return params;
    for (const std::string& pair : SplitOutsideBrackets(text, ';')) {
      const size_t equals = pair.find('=');
      if (equals == std::string::npos) Fail("parameter \"" + pair + "\": expected key=value");
      const std::string key = pair.substr(0, equals), value = pair.substr(equals + 1);
      if (std::find(keys.begin(), keys.end(), key) == keys.end()) {
        std::string known;
        for (const std::string& k : keys) known += (known.empty() ? "" : ", ") + k;
        Fail(family + " has no parameter \"" + key + "\" (" +
             (known.empty() ? "it takes none" : "it takes " + known) + ")");
      }
      if (key != "parts" && !ValidValue(key, value)) {
        Fail("parameter " + key + ": \"" + value + "\" is not a value it takes");
      }
      if (!params.emplace(key, value).second) Fail("parameter " + key + " twice");
    }
    return params;
  }

  // One part, "family" or "family(k=v;...)".
  PromptPart Part(const std::string& text) const {
    PromptPart part;
    const size_t open = text.find('(');
    part.family = text.substr(0, open);
    const auto family = PromptFamilies().find(part.family);
    if (family == PromptFamilies().end()) Fail("part \"" + text + "\": unknown family");
    if (open != std::string::npos) {
      if (text.back() != ')') Fail("part \"" + text + "\": expected family(key=value;...)");
      part.params =
          Params(part.family, text.substr(open + 1, text.size() - open - 2), family->second);
    }
    return part;
  }

  std::vector<PromptPart> Parts(const std::string& family, const std::string& params) const {
    if (params.rfind("parts=", 0) != 0) Fail(family + ": expected parts=...");
    const char separator = family == "sequence" ? '>' : '+';
    std::vector<PromptPart> parts;
    for (const std::string& text : SplitOutsideBrackets(params.substr(6), separator)) {
      parts.push_back(Part(text));
    }
    const size_t most = family == "sequence" ? 3 : 2;
    if (parts.size() < 2 || parts.size() > most) {
      Fail(family + ": expected 2" + (most == 3 ? " or 3" : "") + " parts joined by '" + separator +
           "'");
    }
    return parts;
  }

 private:
  std::string where_;
};

std::string Lowercase(std::string text) {
  for (char& c : text) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return text;
}

}  // namespace

const std::map<std::string, std::vector<std::string>>& PromptFamilies() {
  static const auto* families = [] {
    const std::vector<std::string> travel = {"distance_m", "steps", "speed"};
    return new std::map<std::string, std::vector<std::string>>{
        {"walk_forward", travel},
        {"walk_backward", travel},
        {"sidestep_left", travel},
        {"sidestep_right", travel},
        {"jog", travel},
        {"run", travel},
        {"turn_left", {"angle_deg"}},
        {"turn_right", {"angle_deg"}},
        {"turn_around", {"angle_deg"}},
        {"spin_clockwise", {"turns"}},
        {"spin_counterclockwise", {"turns"}},
        {"curve_left", {}},
        {"curve_right", {}},
        {"circle", {}},
        {"jump_in_place", {"count"}},
        {"jump_forward", {"count"}},
        {"jump_backward", {}},
        {"jump_sideways", {}},
        {"squat", {"count"}},
        {"crouch", {}},
        {"wave_right", {"count"}},
        {"wave_left", {"count"}},
        {"wave_both", {"count"}},
        {"raise_one_arm", {"side"}},
        {"raise_both_arms", {}},
        {"reach", {"direction"}},
        {"kick_left", {"count"}},
        {"kick_right", {"count"}},
        {"punch", {"count", "side"}},
        {"clap", {"count"}},
        {"idle", {}},
    };
  }();
  return *families;
}

std::vector<HeldOutPrompt> LoadPromptSet(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw PromptSetError(path + ": cannot open the prompt set");
  std::vector<HeldOutPrompt> prompts;
  std::set<std::string> seen;
  int number = 0;
  for (std::string line; std::getline(in, line);) {
    ++number;
    if (line.empty() || line[0] == '#') continue;
    const LineReader reader(path, number);
    const size_t tab1 = line.find('\t');
    const size_t tab2 = tab1 == std::string::npos ? tab1 : line.find('\t', tab1 + 1);
    if (tab2 == std::string::npos || line.find('\t', tab2 + 1) != std::string::npos) {
      reader.Fail("expected family<TAB>parameters<TAB>prompt");
    }
    HeldOutPrompt prompt;
    prompt.family = line.substr(0, tab1);
    const std::string params = line.substr(tab1 + 1, tab2 - tab1 - 1);
    prompt.text = line.substr(tab2 + 1);
    prompt.line = number;
    if (prompt.text.empty()) reader.Fail("the prompt is empty");
    if (prompt.family == "sequence" || prompt.family == "simultaneous") {
      prompt.parts = reader.Parts(prompt.family, params);
    } else {
      const auto family = PromptFamilies().find(prompt.family);
      if (family == PromptFamilies().end()) reader.Fail("unknown family \"" + prompt.family + "\"");
      prompt.params = reader.Params(prompt.family, params, family->second);
    }
    if (!seen.insert(Lowercase(prompt.text)).second) {
      reader.Fail("the prompt \"" + prompt.text + "\" is there twice");
    }
    prompts.push_back(std::move(prompt));
  }
  return prompts;
}

}  // namespace kinema::model
