// What the page draws the robot from (web/README.md, "scene" and "mesh"): the compiled MuJoCo
// model's bodies, geoms and meshes, so that the page needs no MJCF parser.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "retarget/robot_model.h"

namespace kinema::web {

struct SceneMessages {
  std::string scene;                // the JSON text
  std::vector<std::string> meshes;  // one binary mesh message per mesh, in order
};

// The scene of `robot`. `description_hash`: the model hash of the robot/description the frames
// come with (nullopt while none arrived): `matches` tells the page whether it is this model.
SceneMessages MakeSceneMessages(const retarget::RobotModel& robot,
                                const std::optional<std::string>& description_hash);

}  // namespace kinema::web
