// The drafted configs as commented YAML text: retarget.yaml and sim.yaml of a humanoid found by
// FindHumanoidStructure, saying only what differs from the defaults, each choice with a comment
// saying how it was made and each UNSURE item as a "# UNSURE: ..." line above its key.
#pragma once

#include <string>
#include <vector>

#include "retarget/mapping_draft/humanoid_structure.h"

namespace kinema::mapping_draft {

// `file_name` names the robot file in the header comment. Appends to `unsure` the items it
// adds itself (the structure's own are written where they belong, in both files' order).
std::string RetargetYaml(const retarget::RobotModel& robot, const HumanoidStructure& h,
                         const std::string& file_name, const DraftOptions& options,
                         std::vector<UnsureItem>* unsure);
std::string SimYaml(const retarget::RobotModel& robot, const HumanoidStructure& h,
                    const std::string& file_name, const DraftOptions& options,
                    std::vector<UnsureItem>* unsure);

}  // namespace kinema::mapping_draft
