#include "retarget/robot_import/change_log.h"

#include <algorithm>

namespace kinema::robot_import {

std::string AttributeText(const char* name, const char* value) {
  return std::string(name) + "=\"" + (value != nullptr ? value : "") + "\"";
}

void ChangeLog::Changed(MjcfFile& file, const tinyxml2::XMLElement& element, std::string change,
                        std::string why) {
  file.changed = true;
  changes_.push_back(
      {file.name, element.GetLineNum(), Describe(element), std::move(change), std::move(why)});
}

void ChangeLog::Changed(MjcfFile& file, int line, std::string element, std::string change,
                        std::string why) {
  file.changed = true;
  changes_.push_back({file.name, line, std::move(element), std::move(change), std::move(why)});
}

void ChangeLog::Lost(const MjcfFile& file, const tinyxml2::XMLElement& element, std::string what,
                     std::string effect) {
  losses_.push_back(
      {file.name, element.GetLineNum(), Describe(element), std::move(what), std::move(effect)});
}

void ChangeLog::DropAttribute(MjcfFile& file, tinyxml2::XMLElement* element, const char* attribute,
                              const std::string& why, const std::string& effect) {
  const std::string old = AttributeText(attribute, element->Attribute(attribute));
  Changed(file, *element, old + " dropped", why);
  if (!effect.empty()) Lost(file, *element, old, effect);
  element->DeleteAttribute(attribute);
}

void ChangeLog::SetAttribute(MjcfFile& file, tinyxml2::XMLElement* element, const char* attribute,
                             const std::string& value, const std::string& why) {
  const char* old = element->Attribute(attribute);
  const std::string change = old != nullptr ? AttributeText(attribute, old) + " → " +
                                                  AttributeText(attribute, value.c_str())
                                            : AttributeText(attribute, value.c_str()) + " added";
  Changed(file, *element, change, why);
  element->SetAttribute(attribute, value.c_str());
}

int ChangeLog::ChangesIn(const std::string& file) const {
  return static_cast<int>(std::count_if(changes_.begin(), changes_.end(),
                                        [&](const Change& c) { return c.file == file; }));
}

}  // namespace kinema::robot_import
