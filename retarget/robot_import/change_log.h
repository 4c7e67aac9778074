// What the import did to each file and what it could not carry over: the content of
// import_report.md's "Changes" and "Not carried over" sections.
#pragma once

#include <tinyxml2.h>

#include <string>
#include <vector>

#include "retarget/robot_import/mjcf_files.h"

namespace kinema::robot_import {

struct Change {
  std::string file;     // the MJCF file
  int line = 0;         // the element's line in the source file; 0 for an element the import added
  std::string element;  // Describe() of the element
  std::string change;   // old → new, e.g. `integrator="implicitfast"` → `integrator="implicit"`
  std::string why;      // the reason, or how a new value was worked out
};

struct Loss {
  std::string file;
  int line = 0;
  std::string element;
  std::string what;    // what is not carried over, e.g. `gravcomp="1"`
  std::string effect;  // what differs in MuJoCo 2.2.2 because of it
};

class ChangeLog {
 public:
  // Records a change of `element` of `file` and marks the file changed.
  void Changed(MjcfFile& file, const tinyxml2::XMLElement& element, std::string change,
               std::string why);
  // The same, for an element since rewritten: `line` and `element` as it was written.
  void Changed(MjcfFile& file, int line, std::string element, std::string change, std::string why);
  // Records something not carried over (the change that removed it is recorded separately).
  void Lost(const MjcfFile& file, const tinyxml2::XMLElement& element, std::string what,
            std::string effect);
  // Removes attribute `attribute` of `element` and records both the change and, when `effect`
  // is not empty, the loss.
  void DropAttribute(MjcfFile& file, tinyxml2::XMLElement* element, const char* attribute,
                     const std::string& why, const std::string& effect);
  // Sets attribute `attribute` (added or replaced) and records the change.
  void SetAttribute(MjcfFile& file, tinyxml2::XMLElement* element, const char* attribute,
                    const std::string& value, const std::string& why);

  const std::vector<Change>& changes() const { return changes_; }
  const std::vector<Loss>& losses() const { return losses_; }
  // The number of changes recorded for `file`.
  int ChangesIn(const std::string& file) const;

 private:
  std::vector<Change> changes_;
  std::vector<Loss> losses_;
};

// `name="value"` as MJCF writes it.
std::string AttributeText(const char* name, const char* value);

}  // namespace kinema::robot_import
