#include "retarget/mapping_draft/mapping_draft.h"

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "msgs/runtime/config.h"
#include "retarget/ik/retarget_model.h"
#include "retarget/mapping.h"
#include "retarget/mapping_draft/config_text.h"
#include "retarget/mapping_draft/humanoid_structure.h"
#include "sim/sim_settings.h"

namespace kinema::mapping_draft {
namespace {

// An error message on one line (MuJoCo's and the loaders' may span several).
std::string OneLine(std::string text) {
  for (char& c : text) {
    if (c == '\n' || c == '\r') c = ' ';
  }
  while (!text.empty() && text.back() == ' ') text.pop_back();
  return text;
}

retarget::RobotModel LoadRobot(const std::string& path) {
  if (!std::filesystem::exists(path)) throw DraftError(path + ": no such file");
  try {
    return retarget::RobotModel::Load(path);
  } catch (const std::exception& e) {
    throw DraftError(OneLine(e.what()));
  }
}

// The drafts load with the project's loaders and the retarget draft fits the robot; anything
// else is a bug of the drafter, reported as such.
void CheckDrafts(const retarget::RobotModel& robot, const RobotConfigDraft& draft,
                 const std::string& source) {
  try {
    const retarget::MappingConfig mapping = retarget::ParseMappingConfig(
        msgs::Config::Parse(draft.retarget_yaml, "drafted retarget.yaml"), "drafted retarget.yaml");
    retarget::RetargetModel::Create(robot, mapping);
    sim::LoadSimSettings(msgs::Config::Parse(draft.sim_yaml, "drafted sim.yaml"));
  } catch (const std::exception& e) {
    throw DraftError(
        source + ": the drafted configs do not load (a bug of the drafter): " + OneLine(e.what()));
  }
}

}  // namespace

RobotConfigDraft DraftRobotConfigs(const std::string& mjcf_path, const DraftOptions& options) {
  const retarget::RobotModel robot = LoadRobot(mjcf_path);
  const HumanoidStructure h = FindHumanoidStructure(robot, mjcf_path, options);
  const std::string file_name = std::filesystem::path(mjcf_path).filename().string();
  RobotConfigDraft draft;
  draft.robot_name = robot.name();
  draft.retarget_yaml = RetargetYaml(robot, h, file_name, options, &draft.unsure);
  draft.sim_yaml = SimYaml(robot, h, file_name, options, &draft.unsure);
  CheckDrafts(robot, draft, mjcf_path);
  return draft;
}

std::vector<std::string> WriteRobotConfigDraft(const RobotConfigDraft& draft,
                                               const std::string& directory, bool overwrite) {
  namespace fs = std::filesystem;
  const std::vector<std::pair<std::string, const std::string*>> files = {
      {"retarget.yaml", &draft.retarget_yaml}, {"sim.yaml", &draft.sim_yaml}};
  std::vector<std::string> paths;
  for (const auto& [name, text] : files) {
    const std::string path = (fs::path(directory) / name).string();
    if (!overwrite && fs::exists(path)) {
      throw DraftError(path +
                       ": exists and is not replaced (kinema_robot suggest --force replaces it)");
    }
    paths.push_back(path);
  }
  std::error_code error;
  fs::create_directories(directory, error);
  if (error) throw DraftError(directory + ": cannot create the directory: " + error.message());
  for (size_t i = 0; i < files.size(); ++i) {
    std::ofstream out(paths[i]);
    out << *files[i].second;
    if (!out) throw DraftError(paths[i] + ": cannot be written");
  }
  return paths;
}

std::string UnsureList(const RobotConfigDraft& draft) {
  std::string list;
  for (const UnsureItem& item : draft.unsure) {
    list += item.file + " " + item.key + ": " + item.message + "\n";
  }
  return list;
}

}  // namespace kinema::mapping_draft
