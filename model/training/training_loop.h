// The parts of a training run that the three trainers (TrainTae, TuneDecoder, TrainAr) share:
// their option errors, resuming or starting the weights, where the run stops, when it
// checkpoints or reports, the optimizer step, the error of a non-finite loss and the progress
// reports averaged over an interval. Included only by the trainers' translation units.
#pragma once

#include <ATen/ATen.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "model/checkpoint/state_dict.h"
#include "model/training/checkpoint.h"
#include "model/training/progress.h"
#include "model/training/training_util.h"
#include "msgs/clock.h"

namespace kinema::model::training {

// A bad option of `trainer` ("tae", "ar", "decoder"): "kinema_train <trainer>: <what>".
[[noreturn]] inline void FailOption(const std::string& trainer, const std::string& what) {
  throw std::invalid_argument("kinema_train " + trainer + ": " + what);
}

// The folders every trainer needs: a data set and a work folder (FailOption otherwise).
inline void CheckFolders(const std::string& trainer, const std::string& dataset,
                         const std::string& work) {
  if (dataset.empty()) FailOption(trainer, "no data set folder given");
  if (work.empty()) FailOption(trainer, "no work folder given");
}

// The intervals every trainer has (iterations; FailOption unless warmup >= 0 and the others >= 1).
inline void CheckIntervals(const std::string& trainer, int64_t warmup, int64_t checkpoint_every,
                           int64_t log_every) {
  if (warmup < 0 || checkpoint_every < 1 || log_every < 1)
    FailOption(trainer, "warmup must be >= 0, checkpoint and log intervals >= 1");
}

// The options every trainer's run identity (what ResumeRun compares) holds: the data set folder
// (absolute), the schedule with its warm-up `warmup`, the seed and the clip limit. `Options` is
// a trainer's options struct.
template <typename Options>
nlohmann::json CommonIdentity(const Options& o, int64_t warmup) {
  return {{"dataset", std::filesystem::absolute(o.dataset).lexically_normal().string()},
          {"iterations", o.iterations},
          {"batch", o.batch},
          {"learning_rate", o.learning_rate},
          {"warmup", warmup},
          {"seed", o.seed},
          {"max_clips", o.max_clips}};
}

// A trainer's start: ResumeRun of the checkpoint in `dir` (made with the options `identity`),
// whose weights must then match `expected`; a fresh run starts from `initial()`. True if the
// run resumes.
template <typename Initial>
bool ResumeOrStart(const std::string& dir, const nlohmann::json& identity,
                   const std::vector<ExpectedTensor>& expected, const Initial& initial,
                   Checkpoint* checkpoint) {
  const bool resumed = ResumeRun(dir, identity, checkpoint);
  if (resumed) {
    CheckWeights(checkpoint->weights, expected, dir);
  } else {
    checkpoint->weights = initial();
  }
  return resumed;
}

// The iteration a run stops after: `stop_at` if it is set (> 0) and comes before `iterations`.
inline int64_t StopIteration(int64_t stop_at, int64_t iterations) {
  return stop_at > 0 ? std::min(stop_at, iterations) : iterations;
}

// Whether, `done` iterations in, a periodic action of interval `every` (a checkpoint, a progress
// report) is due: every `every` iterations and after the run's `last` one.
inline bool IsDue(int64_t done, int64_t every, int64_t last) {
  return done % every == 0 || done == last;
}

// What one training step gives: the losses of its batch and the learning rate it stepped with.
struct StepResult {
  std::map<std::string, double> losses;
  double learning_rate = 0.0;
};

// Backpropagates `loss` and steps `optimizer` at the learning rate the schedule gives 0-based
// iteration `iteration` (ScheduledLearningRate); returns that rate.
inline double TakeOptimizerStep(const at::Tensor& loss, double base_learning_rate,
                                int64_t iteration, int64_t warmup, int64_t iterations,
                                torch_impl::AdamW* optimizer) {
  loss.backward();
  const double learning_rate =
      torch_impl::ScheduledLearningRate(base_learning_rate, iteration, warmup, iterations);
  optimizer->Step(learning_rate);
  return learning_rate;
}

// The error of a loss that is not finite (`what` says so) at 0-based `iteration`: the run stops
// there and the checkpoint in `dir` is the one before.
inline std::runtime_error NonFiniteLoss(const std::string& trainer, const std::string& what,
                                        int64_t iteration, const std::string& dir) {
  return std::runtime_error("kinema_train " + trainer + ": " + what + " at iteration " +
                            std::to_string(iteration + 1) + "; the last checkpoint in " + dir +
                            " is intact (try a lower learning rate)");
}

// Writes the checkpoint of `stage` after `iteration` iterations to `dir`: `weights`, the moments
// of `optimizer` and the run state (the options `identity` and the last `losses`).
inline void WriteTrainingCheckpoint(const std::string& dir, const std::string& stage,
                                    int64_t iteration, const nlohmann::json& identity,
                                    const nlohmann::json& losses,
                                    const torch_impl::TensorMap& weights,
                                    const torch_impl::AdamW& optimizer) {
  Checkpoint out;
  out.iteration = iteration;
  out.weights = torch_impl::ToStateDict(weights);
  out.optimizer = torch_impl::ToStateDict(optimizer.State());
  out.state_json = RunState(stage, iteration, identity, losses);
  WriteCheckpoint(dir, out);
}

// The losses of the iterations since the last progress report, averaged into the next one.
class ProgressInterval {
 public:
  void Add(const std::map<std::string, double>& losses) {
    for (const auto& [name, value] : losses) sums_[name] += value;
    ++count_;
  }
  // Reports the averages (and `latest`, values of the last iteration that are not averaged) to
  // `progress` after `done` of `iterations`, and starts the next interval.
  void Report(const ProgressCallback& progress, const char* stage, int64_t done, int64_t iterations,
              double learning_rate, const std::map<std::string, double>& latest = {}) {
    TrainingProgress p;
    p.stage = stage;
    p.iteration = done;
    p.iterations = iterations;
    for (const auto& [name, sum] : sums_) p.losses[name] = sum / count_;
    for (const auto& [name, value] : latest) p.losses[name] = value;
    p.learning_rate = learning_rate;
    p.iterations_per_second = count_ / std::max(1e-9, msgs::SecondsSince(start_));
    p.eta_seconds = (iterations - done) / p.iterations_per_second;
    progress(p);
    sums_.clear();
    count_ = 0;
    start_ = std::chrono::steady_clock::now();
  }

 private:
  std::map<std::string, double> sums_;
  int64_t count_ = 0;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

}  // namespace kinema::model::training
