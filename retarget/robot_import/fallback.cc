#include "retarget/robot_import/fallback.h"

#include <filesystem>
#include <fstream>
#include <functional>

#include "retarget/robot_import/import_error.h"

namespace kinema::robot_import {
namespace {

namespace fs = std::filesystem;
using tinyxml2::XMLElement;

constexpr char kWhy[] = "dropped: not expressible in MuJoCo 2.2.2 (its loader rejects it)";
constexpr char kEffect[] = "not expressible in MuJoCo 2.2.2: not carried over";

bool Printed(const MjcfFile& file, WriteMode mode) {
  return mode == WriteMode::kIntermediate || file.changed;
}

void WriteText(const fs::path& path, const std::string& text) {
  fs::create_directories(path.parent_path());
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
  if (!out) throw ImportError("cannot write " + path.string());
}

// The element MuJoCo names by `element` and `line` in `file` as written, or nullptr.
XMLElement* Locate(const MjcfFile& file, WriteMode mode, const Rejection& rejection) {
  const bool without_keyframes = mode == WriteMode::kIntermediate;
  const std::vector<XMLElement*> ours = PrintedElements(file, without_keyframes);
  std::vector<int> lines;
  tinyxml2::XMLDocument written;
  if (Printed(file, mode)) {
    const std::string text = PrintFile(file, without_keyframes);
    if (written.Parse(text.data(), text.size()) != tinyxml2::XML_SUCCESS) return nullptr;
    const XMLElement* root = written.RootElement();
    // Pre-order, as PrintedElements walks.
    const std::function<void(const XMLElement*)> walk = [&](const XMLElement* e) {
      lines.push_back(e->GetLineNum());
      for (const XMLElement* c = e->FirstChildElement(); c != nullptr;
           c = c->NextSiblingElement()) {
        walk(c);
      }
    };
    if (root != nullptr) walk(root);
  } else {
    for (const XMLElement* e : ours) lines.push_back(e->GetLineNum());
  }
  if (lines.size() != ours.size()) return nullptr;
  for (size_t i = 0; i < ours.size(); ++i) {
    if (lines[i] == rejection.line && rejection.element == ours[i]->Name()) return ours[i];
  }
  return nullptr;
}

std::string ParentName(const XMLElement& e) {
  const XMLElement* parent = e.Parent() != nullptr ? e.Parent()->ToElement() : nullptr;
  return parent != nullptr ? parent->Name() : "";
}

// Removes what `rejection` names from the model's files; false when it finds nothing to remove.
bool Fix(MjcfFileSet& files, const std::string& root, WriteMode mode, const Rejection& rejection,
         ChangeLog* log) {
  const std::vector<MjcfFile*> closure = files.Closure(root);
  std::string attribute;  // the attribute to drop (kAttribute, kKeyword)
  std::string parent;     // the parent of the element to drop (kElement)
  bool found = false;
  for (MjcfFile* file : closure) {
    XMLElement* e = Locate(*file, mode, rejection);
    if (e == nullptr) continue;
    if (rejection.kind == Rejection::Kind::kAttribute && e->Attribute(rejection.word.c_str())) {
      attribute = rejection.word;
      found = true;
    } else if (rejection.kind == Rejection::Kind::kKeyword) {
      for (const tinyxml2::XMLAttribute* a = e->FirstAttribute(); a != nullptr; a = a->Next()) {
        if (rejection.word == a->Value()) {
          attribute = a->Name();
          found = true;
        }
      }
    } else if (rejection.kind == Rejection::Kind::kElement) {
      parent = ParentName(*e);
      found = true;
    }
  }
  if (!found) return false;
  for (MjcfFile* file : closure) {
    std::vector<XMLElement*> doomed;
    for (XMLElement* e : PrintedElements(*file, false)) {
      if (rejection.element != e->Name()) continue;
      if (rejection.kind == Rejection::Kind::kElement) {
        if (ParentName(*e) != parent) continue;
        log->Changed(*file, *e, "<" + rejection.element + "> dropped", kWhy);
        log->Lost(*file, *e, "<" + rejection.element + ">", kEffect);
        doomed.push_back(e);
        continue;
      }
      const char* value = e->Attribute(attribute.c_str());
      if (value == nullptr) continue;
      if (rejection.kind == Rejection::Kind::kKeyword && rejection.word != value) continue;
      log->DropAttribute(*file, e, attribute.c_str(), kWhy, kEffect);
    }
    for (XMLElement* e : doomed) {
      // An element nested in one dropped already went with it.
      bool nested = false;
      for (const tinyxml2::XMLNode* n = e->Parent(); n != nullptr; n = n->Parent()) {
        for (XMLElement* other : doomed) nested = nested || (other != e && n == other);
      }
      if (!nested) e->Parent()->DeleteChild(e);
    }
  }
  return true;
}

}  // namespace

void WriteModelFiles(MjcfFileSet& files, const std::string& root, const std::string& out_dir,
                     WriteMode mode) {
  for (MjcfFile* file : files.Closure(root)) {
    const fs::path path = fs::path(out_dir) / file->name;
    WriteText(path, Printed(*file, mode) ? PrintFile(*file, mode == WriteMode::kIntermediate)
                                         : file->text);
  }
}

LoadResult LoadConverted(MjcfFileSet& files, const std::string& root, const std::string& out_dir,
                         WriteMode mode, int max_fixes, ChangeLog* log) {
  for (int fixes = 0;; ++fixes) {
    WriteModelFiles(files, root, out_dir, mode);
    LoadResult result = LoadModel((fs::path(out_dir) / root).string());
    if (result.model) return result;
    const Rejection rejection = ReadRejection(result.message);
    const std::string message = OneLine(result.message);
    if (rejection.kind == Rejection::Kind::kOther) {
      throw ImportError(root + " does not load in MuJoCo 2.2.2 after conversion: " + message);
    }
    if (fixes >= max_fixes) {
      throw ImportError(root + " still does not load in MuJoCo 2.2.2 after " +
                        std::to_string(max_fixes) + " automatic fixes: " + message);
    }
    if (!Fix(files, root, mode, rejection, log)) {
      throw ImportError(root +
                        " does not load in MuJoCo 2.2.2 and the importer cannot find "
                        "what the loader names: " +
                        message);
    }
  }
}

}  // namespace kinema::robot_import
