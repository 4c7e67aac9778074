// A trainer's resumable checkpoint on disk: DIR/weights.safetensors (the model's tensors under
// their state-dict names), DIR/optimizer.safetensors (the AdamW moments) and DIR/state.json
// (iteration, options, losses). Each file is written to a temporary name and renamed; both
// safetensors files also record the iteration, and reading checks that all three agree, so a
// write interrupted between two renames is reported instead of resuming from mixed files.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>

#include "model/checkpoint/state_dict.h"

namespace kinema::model::training {

struct Checkpoint {
  int64_t iteration = 0;  // iterations done
  StateDict weights;
  StateDict optimizer;
  std::string state_json;  // a JSON object with at least "iteration"
};

// Creates DIR if needed. Throws std::runtime_error naming the file on I/O failure.
void WriteCheckpoint(const std::string& dir, const Checkpoint& checkpoint);

// True and fills `checkpoint` if DIR/state.json exists; false if there is no checkpoint.
// Throws std::runtime_error (or WeightsError) naming the file if one is there but unreadable.
bool ReadCheckpoint(const std::string& dir, Checkpoint* checkpoint);

// Throws std::invalid_argument naming the first option of `now` that differs from (or is
// missing in) `stored`, the options a checkpoint in `dir` was made with: a run resumes only
// with the options it started with.
void CheckSameRun(const nlohmann::json& stored, const nlohmann::json& now, const std::string& dir);

// A trainer's start: ReadCheckpoint, and if there is one, CheckSameRun of the options it was made
// with against `options`. True if the run resumes.
bool ResumeRun(const std::string& dir, const nlohmann::json& options, Checkpoint* checkpoint);

// The state.json of a trainer's checkpoint: its stage ("tae", "ar", "decoder"), the iterations
// done, the run's options (what ResumeRun compares) and the last losses.
std::string RunState(const std::string& stage, int64_t iteration, const nlohmann::json& options,
                     const nlohmann::json& losses);

}  // namespace kinema::model::training
