// The evaluation report as files: JSON (every trial) and Markdown (the tables, against the
// targets).
#pragma once

#include <string>

#include "model/evaluation/evaluation.h"

namespace kinema::model {

// The report as JSON (every trial) and as Markdown (the tables, against the targets).
std::string EvaluationReportJson(const EvaluationReport& report);
std::string EvaluationReportMarkdown(const EvaluationReport& report);

// Writes `text` to `path` (a report file of kinema_evaluate or kinema_quality_guard), creating
// its folder. Throws std::runtime_error naming the path when it cannot be written.
void WriteReportFile(const std::string& path, const std::string& text);

}  // namespace kinema::model
