#include "model/training/checkpoint.h"

#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

#include "model/checkpoint/safetensors.h"

namespace kinema::model::training {
namespace {

namespace fs = std::filesystem;

void Rename(const fs::path& from, const fs::path& to) {
  std::error_code error;
  fs::rename(from, to, error);
  if (error) throw std::runtime_error(to.string() + ": cannot write: " + error.message());
}

}  // namespace

void WriteCheckpoint(const std::string& dir, const Checkpoint& checkpoint) {
  const fs::path folder(dir);
  fs::create_directories(folder);
  const std::map<std::string, std::string> metadata = {
      {"format", "kinema-training-checkpoint"},
      {"iteration", std::to_string(checkpoint.iteration)}};
  WriteSafetensors((folder / "weights.safetensors.tmp").string(), checkpoint.weights, metadata);
  WriteSafetensors((folder / "optimizer.safetensors.tmp").string(), checkpoint.optimizer, metadata);
  {
    std::ofstream out(folder / "state.json.tmp", std::ios::trunc);
    out << checkpoint.state_json << "\n";
    if (!out.flush()) throw std::runtime_error((folder / "state.json").string() + ": cannot write");
  }
  Rename(folder / "weights.safetensors.tmp", folder / "weights.safetensors");
  Rename(folder / "optimizer.safetensors.tmp", folder / "optimizer.safetensors");
  Rename(folder / "state.json.tmp", folder / "state.json");
}

bool ReadCheckpoint(const std::string& dir, Checkpoint* checkpoint) {
  const fs::path folder(dir);
  if (!fs::exists(folder / "state.json")) return false;
  std::ifstream in(folder / "state.json");
  if (!in) throw std::runtime_error((folder / "state.json").string() + ": cannot read");
  std::ostringstream text;
  text << in.rdbuf();
  checkpoint->state_json = text.str();
  int64_t state_iteration = -1;
  try {
    state_iteration = nlohmann::json::parse(checkpoint->state_json).at("iteration").get<int64_t>();
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error((folder / "state.json").string() +
                             ": not a checkpoint state: " + e.what());
  }
  for (const char* name : {"weights.safetensors", "optimizer.safetensors"}) {
    std::map<std::string, std::string> metadata;
    StateDict tensors = ReadSafetensors((folder / name).string(), &metadata);
    if (metadata["iteration"] != std::to_string(state_iteration)) {
      throw std::runtime_error(
          (folder / name).string() + " is from iteration '" + metadata["iteration"] +
          "' but state.json from " + std::to_string(state_iteration) +
          ": the checkpoint write was interrupted; delete " + dir + " to start over");
    }
    (std::string(name) == "weights.safetensors" ? checkpoint->weights : checkpoint->optimizer) =
        std::move(tensors);
  }
  checkpoint->iteration = state_iteration;
  return true;
}

void CheckSameRun(const nlohmann::json& stored, const nlohmann::json& now, const std::string& dir) {
  // Every key either side records: an option only some runs record (the TAE's real clips) must
  // not be dropped on resuming either.
  nlohmann::json keys = stored;
  keys.update(now);
  for (const auto& [key, ignored] : keys.items()) {
    if (stored.contains(key) && now.contains(key) && stored[key] == now[key]) continue;
    throw std::invalid_argument(dir + ": the checkpoint was made with " + key + " = " +
                                (stored.contains(key) ? stored[key].dump() : "(unset)") +
                                ", this run has " +
                                (now.contains(key) ? now[key].dump() : "it unset") +
                                "; use the same options to resume, or another work folder");
  }
}

bool ResumeRun(const std::string& dir, const nlohmann::json& options, Checkpoint* checkpoint) {
  if (!ReadCheckpoint(dir, checkpoint)) return false;
  CheckSameRun(nlohmann::json::parse(checkpoint->state_json).at("options"), options, dir);
  return true;
}

std::string RunState(const std::string& stage, int64_t iteration, const nlohmann::json& options,
                     const nlohmann::json& losses) {
  return nlohmann::json(
             {{"stage", stage}, {"iteration", iteration}, {"options", options}, {"losses", losses}})
      .dump(2);
}

}  // namespace kinema::model::training
