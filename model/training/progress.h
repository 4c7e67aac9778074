// What a trainer reports while it runs, and what it returns.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

namespace kinema::model {

// One progress report, every log_every iterations and at the end.
struct TrainingProgress {
  std::string stage;                     // "tae" or "ar"
  int64_t iteration = 0;                 // iterations done (1-based after the first step)
  int64_t iterations = 0;                // total
  std::map<std::string, double> losses;  // averaged over the last report interval
  double learning_rate = 0.0;
  double iterations_per_second = 0.0;  // over the last report interval
  double eta_seconds = 0.0;            // remaining iterations at that rate
};
using ProgressCallback = std::function<void(const TrainingProgress&)>;

// A progress callback printing one line per report to stderr.
ProgressCallback PrintProgress();

struct TrainingResult {
  int64_t iterations = 0;                // iterations done in total (this run and before)
  int64_t resumed_from = 0;              // iteration the run resumed from (0: fresh)
  std::map<std::string, double> losses;  // of the last iteration
  std::vector<double> loss_history;      // total loss of every iteration this run did
  std::string output;                    // the checkpoint folder, or the model's model.yaml
};

}  // namespace kinema::model
