// The held-out prompt set of the evaluation: prompts written by hand, unlike the training
// captions, each labelled with the family it asks for and what it states (an angle, a count, a
// distance, a speed, a side), or with its parts for a composition. The set ships as
// model/evaluation/heldout/prompts.tsv (its README has the format); the probes check each
// prompt's motion against its label.
#pragma once

#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace kinema::model {

// A prompt set file that breaks the format: the message names the file, the line and the field.
class PromptSetError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A family with what it asks for: "turn_left" with {"angle_deg": "90"}.
struct PromptPart {
  std::string family;
  std::map<std::string, std::string> params;
};

struct HeldOutPrompt {
  std::string family;                         // a single family, or "sequence" / "simultaneous"
  std::map<std::string, std::string> params;  // a single family's; none for a composition
  // A composition's parts: in order for a sequence, lower body first for a simultaneous one.
  std::vector<PromptPart> parts;
  std::string text;
  int line = 0;  // in the file, from 1
};

// The single families a prompt may name, each with the parameter keys it may state.
const std::map<std::string, std::vector<std::string>>& PromptFamilies();

// Reads a prompt set: one prompt per line, "family<TAB>parameters<TAB>prompt"; '#' lines are
// comments. Parameters are "-" or key=value pairs joined by ';'; a composition's are
// "parts=A>B[>C]" (sequence) or "parts=A+B" (simultaneous), a part with its own parameters in
// brackets ("turn_left(angle_deg=90)"). Throws PromptSetError for an unknown family or key, a
// value that is not one the key takes, a malformed line, or a prompt twice.
std::vector<HeldOutPrompt> LoadPromptSet(const std::string& path);

}  // namespace kinema::model
