#include "retarget/robot_import/compiled_order.h"

#include <algorithm>
#include <map>

#include "retarget/robot_import/default_classes.h"

namespace kinema::robot_import {

std::vector<const ElementRef*> ActuatorElements(const std::vector<ElementRef>& elements) {
  std::vector<const ElementRef*> result;
  for (const ElementRef& ref : elements) {
    if (IsActuatorKind(ref.name()) && ref.parent_name() == "actuator") result.push_back(&ref);
  }
  return result;
}

std::vector<const ElementRef*> JointElements(const std::vector<ElementRef>& elements) {
  std::map<const tinyxml2::XMLElement*, int> body_index;
  std::vector<std::pair<int, const ElementRef*>> joints;
  for (const ElementRef& ref : elements) {
    if (!ref.Inside("worldbody") || ref.Inside("default")) continue;
    if (ref.name() == "body") body_index[ref.element] = static_cast<int>(body_index.size());
    if (ref.name() == "joint" || ref.name() == "freejoint") {
      int index = -1;
      for (auto it = ref.ancestors.rbegin(); it != ref.ancestors.rend(); ++it) {
        if (std::string_view((*it)->Name()) == "body") {
          index = body_index.at(*it);
          break;
        }
      }
      joints.emplace_back(index, &ref);
    }
  }
  std::stable_sort(joints.begin(), joints.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<const ElementRef*> result;
  for (const auto& joint : joints) result.push_back(joint.second);
  return result;
}

std::vector<const ElementRef*> TendonElements(const std::vector<ElementRef>& elements) {
  std::vector<const ElementRef*> result;
  for (const ElementRef& ref : elements) {
    if ((ref.name() == "fixed" || ref.name() == "spatial") && ref.parent_name() == "tendon") {
      result.push_back(&ref);
    }
  }
  return result;
}

}  // namespace kinema::robot_import
