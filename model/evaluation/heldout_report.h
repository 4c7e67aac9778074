// The held-out prompts' evaluation as files: JSON (every run) and a Markdown table (per family,
// composition, amounts, overall).
#pragma once

#include <string>
#include <vector>

#include "model/evaluation/heldout_evaluation.h"

namespace kinema::model {

std::string HeldOutReportJson(const std::vector<HeldOutPromptResult>& results,
                              const HeldOutOptions& options);
std::string HeldOutReportMarkdown(const std::vector<HeldOutPromptResult>& results,
                                  const HeldOutOptions& options);

}  // namespace kinema::model
