// MJCF default classes as MuJoCo resolves them: the class tree of <default> sections, the class an
// element uses, and the value an attribute takes through the class chain.
#pragma once

#include <tinyxml2.h>

#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "retarget/robot_import/mjcf_files.h"

namespace kinema::robot_import {

// Whether `name` is an actuator element (<general>, <position>, ...). They share one default
// per class: a <position> and a <motor> in the same <default> set the same actuator.
bool IsActuatorKind(std::string_view name);
// The default an instance element takes its values from: "actuator" for every actuator kind,
// "tendon" for <fixed> and <spatial>, else its own name.
std::string_view DefaultKind(std::string_view name);

class DefaultClasses {
 public:
  // The classes of the model whose elements are `elements` (MjcfFileSet::Elements). The
  // top-level <default> is "main" (several top-level sections add to it). Throws ImportError
  // for a nested <default> without a class and for a class defined twice.
  static DefaultClasses Read(const std::vector<ElementRef>& elements);

  bool Has(const std::string& cls) const { return parent_.count(cls) != 0; }
  // `cls`, its parent, ..., "main". Throws ImportError for an unknown class, naming `user`.
  std::vector<std::string> Chain(const std::string& cls, const ElementRef& user) const;
  // The settings of `kind` (a DefaultKind: "joint", "actuator", "tendon", ...) written in
  // class `cls`'s own <default>, in document order.
  std::vector<tinyxml2::XMLElement*> Settings(const std::string& cls, std::string_view kind) const;
  // Every settings element of every class (children of <default> other than <default>).
  const std::vector<tinyxml2::XMLElement*>& all_settings() const { return all_settings_; }
  // The value attribute `attribute` of an element of `kind` takes from class `cls` and its
  // ancestors (the last setting wins within a class); nullopt: MuJoCo's built-in default.
  std::optional<std::string> Lookup(const std::string& cls, std::string_view kind,
                                    const char* attribute, const ElementRef& user) const;
  // The value for the instance `element`: its own attribute, else the class lookup.
  std::optional<std::string> Resolve(const ElementRef& element, const char* attribute) const;

  // The class an instance element uses: its class attribute, else the childclass of the
  // nearest enclosing body (or frame), else "main".
  static std::string ClassOf(const ElementRef& element);

 private:
  std::map<std::string, std::string> parent_;  // class -> parent class ("" for main)
  std::map<std::string, std::vector<tinyxml2::XMLElement*>> settings_;  // by class, in order
  std::vector<tinyxml2::XMLElement*> all_settings_;
};

}  // namespace kinema::robot_import
