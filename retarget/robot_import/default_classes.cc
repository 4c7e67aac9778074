#include "retarget/robot_import/default_classes.h"

#include <algorithm>
#include <array>

#include "retarget/robot_import/import_error.h"

namespace kinema::robot_import {
namespace {

using tinyxml2::XMLElement;

constexpr std::array<std::string_view, 9> kActuatorKinds = {"general",  "motor",       "position",
                                                            "velocity", "intvelocity", "damper",
                                                            "cylinder", "muscle",      "adhesion"};

std::string At(const ElementRef& ref) {
  return ref.file->name + " line " + std::to_string(ref.element->GetLineNum());
}

bool SameKind(std::string_view kind, const XMLElement& setting) {
  return kind == DefaultKind(setting.Name());
}

}  // namespace

std::string_view DefaultKind(std::string_view name) {
  if (IsActuatorKind(name)) return "actuator";
  if (name == "fixed" || name == "spatial") return "tendon";
  return name;
}

bool IsActuatorKind(std::string_view name) {
  return std::find(kActuatorKinds.begin(), kActuatorKinds.end(), name) != kActuatorKinds.end();
}

DefaultClasses DefaultClasses::Read(const std::vector<ElementRef>& elements) {
  DefaultClasses classes;
  classes.parent_["main"] = "";
  std::map<const XMLElement*, std::string> class_of;  // each <default> element's class
  for (const ElementRef& ref : elements) {
    if (ref.name() == "default") {
      if (ref.parent_name() != "default") {
        class_of[ref.element] = "main";
        continue;
      }
      const char* cls = ref.element->Attribute("class");
      if (cls == nullptr || cls[0] == '\0') {
        throw ImportError(At(ref) + ": a nested <default> needs a class");
      }
      if (classes.parent_.count(cls) != 0) {
        throw ImportError(At(ref) + ": default class '" + cls + "' is defined twice");
      }
      classes.parent_[cls] = class_of.at(ref.ancestors.back());
      class_of[ref.element] = cls;
    } else if (ref.parent_name() == "default") {
      classes.settings_[class_of.at(ref.ancestors.back())].push_back(ref.element);
      classes.all_settings_.push_back(ref.element);
    }
  }
  return classes;
}

std::vector<std::string> DefaultClasses::Chain(const std::string& cls,
                                               const ElementRef& user) const {
  std::vector<std::string> chain;
  for (std::string c = cls; !c.empty();) {
    const auto it = parent_.find(c);
    if (it == parent_.end()) {
      throw ImportError(At(user) + ": " + Describe(*user.element) + " uses class '" + c +
                        "', which no <default> defines");
    }
    chain.push_back(c);
    c = it->second;
  }
  return chain;
}

std::vector<XMLElement*> DefaultClasses::Settings(const std::string& cls,
                                                  std::string_view kind) const {
  std::vector<XMLElement*> result;
  const auto it = settings_.find(cls);
  if (it == settings_.end()) return result;
  for (XMLElement* setting : it->second) {
    if (SameKind(kind, *setting)) result.push_back(setting);
  }
  return result;
}

std::optional<std::string> DefaultClasses::Lookup(const std::string& cls, std::string_view kind,
                                                  const char* attribute,
                                                  const ElementRef& user) const {
  for (const std::string& c : Chain(cls, user)) {
    const std::vector<XMLElement*> settings = Settings(c, kind);
    for (auto it = settings.rbegin(); it != settings.rend(); ++it) {
      if (const char* value = (*it)->Attribute(attribute)) return std::string(value);
    }
  }
  return std::nullopt;
}

std::optional<std::string> DefaultClasses::Resolve(const ElementRef& element,
                                                   const char* attribute) const {
  if (const char* value = element.element->Attribute(attribute)) return std::string(value);
  return Lookup(ClassOf(element), DefaultKind(element.name()), attribute, element);
}

std::string DefaultClasses::ClassOf(const ElementRef& element) {
  if (const char* cls = element.element->Attribute("class")) return cls;
  for (auto it = element.ancestors.rbegin(); it != element.ancestors.rend(); ++it) {
    if (const char* cls = (*it)->Attribute("childclass")) return cls;
  }
  return "main";
}

}  // namespace kinema::robot_import
