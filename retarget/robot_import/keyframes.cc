#include "retarget/robot_import/keyframes.h"

#include <algorithm>
#include <optional>
#include <string>

#include "retarget/robot_import/mjcf_values.h"

namespace kinema::robot_import {
namespace {

constexpr const char* kValues[] = {"qpos", "qvel", "act", "ctrl", "mpos", "mquat"};

}  // namespace

void NormaliseKeyframes(const std::vector<ElementRef>& elements, ChangeLog* log) {
  for (const ElementRef& ref : elements) {
    if (ref.name() != "key" || ref.file->converted) continue;
    for (const char* attribute : kValues) {
      const char* value = ref.element->Attribute(attribute);
      if (value == nullptr || !EndsInWhitespace(value)) continue;
      const std::string collapsed = CollapseWhitespace(value);
      log->Changed(*ref.file, *ref.element,
                   std::string(attribute) + " on one line: \"" + collapsed + "\"",
                   "MuJoCo 2.2.2 counts the whitespace after the last value as one more value");
      ref.element->SetAttribute(attribute, collapsed.c_str());
    }
  }
}

void CheckKeyframes(const std::vector<ElementRef>& elements, const std::vector<MjcfFile*>& files,
                    const mjModel& m, ChangeLog* log) {
  const std::pair<const char*, int> sizes[] = {{"qpos", m.nq},         {"qvel", m.nv},
                                               {"act", m.na},          {"ctrl", m.nu},
                                               {"mpos", 3 * m.nmocap}, {"mquat", 4 * m.nmocap}};
  std::vector<const ElementRef*> doomed;
  for (const ElementRef& ref : elements) {
    if (ref.name() != "key" || std::find(files.begin(), files.end(), ref.file) == files.end()) {
      continue;
    }
    for (const auto& [attribute, expected] : sizes) {
      const char* value = ref.element->Attribute(attribute);
      if (value == nullptr) continue;
      const std::optional<std::vector<double>> numbers = ParseNumbers(value);
      const int count = numbers ? static_cast<int>(numbers->size()) : -1;
      if (count == expected) continue;
      const std::string what =
          std::string(attribute) + " has " +
          (numbers ? std::to_string(count) + " values" : "values that are not numbers") +
          ", the model " + std::to_string(expected);
      if (std::string_view(attribute) == "qpos") {
        log->Changed(*ref.file, *ref.element, "<key> dropped", what);
        log->Lost(*ref.file, *ref.element, "the keyframe", what + ": no repair keeps its pose");
        doomed.push_back(&ref);
        break;
      }
      log->DropAttribute(*ref.file, ref.element, attribute, what,
                         what + ": the key uses MuJoCo's default " + attribute +
                             " (zeros, or the mocap bodies' pose)");
    }
  }
  for (const ElementRef* ref : doomed) ref->element->Parent()->DeleteChild(ref->element);
}

}  // namespace kinema::robot_import
