// The MJCF files of one import, parsed with tinyxml2: the robot, its scenes and every file they
// include, and the model as MuJoCo reads it (includes expanded in place).
#pragma once

#include <tinyxml2.h>

#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace kinema::robot_import {

// One MJCF file. The document is edited in place by the conversions; `text` keeps the bytes read.
struct MjcfFile {
  std::string name;  // relative to the source folder, as an <include> names it: "g1.xml"
  std::string path;  // the file read
  std::string text;  // its bytes, unchanged
  tinyxml2::XMLDocument doc;
  std::vector<std::string> includes;  // the files it includes directly, in order
  bool changed = false;               // edited: written anew rather than copied
  bool converted = false;             // the conversions have run on it
};

// One element of a model, with where it sits once includes are expanded.
struct ElementRef {
  tinyxml2::XMLElement* element = nullptr;
  MjcfFile* file = nullptr;                      // the file the element is written in
  std::vector<tinyxml2::XMLElement*> ancestors;  // the root <mujoco> first, the parent last

  std::string_view name() const { return element->Name(); }
  // The parent's element name ("mujoco" for a top-level section).
  std::string_view parent_name() const { return ancestors.back()->Name(); }
  // Whether an ancestor has this element name (e.g. "worldbody", "default").
  bool Inside(std::string_view section) const;
};

class MjcfFileSet {
 public:
  explicit MjcfFileSet(std::string source_dir);

  // Reads and parses `name` (relative to the source folder) and, recursively, every file it
  // includes; a file already read is not read again. Throws ImportError for a file that cannot
  // be read, XML that does not parse (with its line), a root element other than <mujoco>, an
  // include outside the source folder, and an include cycle.
  MjcfFile& Add(const std::string& name);

  MjcfFile* Find(std::string_view name);
  // `root` and every file it includes, directly or not, root first.
  std::vector<MjcfFile*> Closure(const std::string& root);
  // Every element of the model `root` in the order MuJoCo reads it: depth first, each
  // <include> replaced by the children of the included file's <mujoco> (the <include> elements
  // themselves are not listed).
  std::vector<ElementRef> Elements(const std::string& root);

  const std::string& source_dir() const { return source_dir_; }

 private:
  MjcfFile& Read(const std::string& name, std::vector<std::string>* stack);
  void Collect(MjcfFile* file, tinyxml2::XMLElement* parent,
               std::vector<tinyxml2::XMLElement*>* ancestors, std::vector<ElementRef>* out);

  std::string source_dir_;
  std::vector<std::unique_ptr<MjcfFile>> files_;
};

// The text of `file` as the import writes it (tinyxml2's printer, two-space indent), leaving out
// its <keyframe> sections when `without_keyframes`.
std::string PrintFile(const MjcfFile& file, bool without_keyframes);
// The elements PrintFile writes, in the order it writes them.
std::vector<tinyxml2::XMLElement*> PrintedElements(const MjcfFile& file, bool without_keyframes);

// How the report names an element: `<joint name="left_knee_joint">`, `<position>` of
// `<default class="g1">`, `<mesh file="pelvis.STL">`.
std::string Describe(const tinyxml2::XMLElement& element);

// "<name> line N: the XML does not parse (XML_ERROR_...: detail)" for a failed tinyxml2 parse.
std::string ParseErrorText(const std::string& name, const tinyxml2::XMLDocument& doc);

}  // namespace kinema::robot_import
