#include "retarget/robot_import/mjcf_files.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "retarget/robot_import/import_error.h"

namespace kinema::robot_import {
namespace {

namespace fs = std::filesystem;
using tinyxml2::XMLElement;

bool IsKeyframe(const XMLElement& element) {
  return std::string_view(element.Name()) == "keyframe";
}

// tinyxml2's printer, optionally leaving out <keyframe> sections (children included).
class Printer : public tinyxml2::XMLPrinter {
 public:
  explicit Printer(bool without_keyframes)
      : XMLPrinter(nullptr, false), without_keyframes_(without_keyframes) {}
  bool VisitEnter(const XMLElement& element, const tinyxml2::XMLAttribute* attribute) override {
    if (without_keyframes_ && IsKeyframe(element)) return false;
    return XMLPrinter::VisitEnter(element, attribute);
  }
  bool VisitExit(const XMLElement& element) override {
    if (without_keyframes_ && IsKeyframe(element)) return true;
    return XMLPrinter::VisitExit(element);
  }
  void PrintSpace(int depth) override {
    for (int i = 0; i < depth; ++i) Write("  ");
  }

 private:
  bool without_keyframes_;
};

void PreOrder(XMLElement* parent, bool without_keyframes, std::vector<XMLElement*>* out) {
  for (XMLElement* e = parent->FirstChildElement(); e != nullptr; e = e->NextSiblingElement()) {
    if (without_keyframes && IsKeyframe(*e)) continue;
    out->push_back(e);
    PreOrder(e, without_keyframes, out);
  }
}

// The include's file name relative to the source folder, or an error.
std::string IncludeName(const MjcfFile& file, const XMLElement& include) {
  const char* name = include.Attribute("file");
  if (name == nullptr || name[0] == '\0') {
    throw ImportError(file.name + " line " + std::to_string(include.GetLineNum()) +
                      ": <include> without a file");
  }
  const fs::path path = fs::path(name).lexically_normal();
  if (path.is_absolute() || (!path.empty() && *path.begin() == "..")) {
    throw ImportError(file.name + " line " + std::to_string(include.GetLineNum()) +
                      ": <include file=\"" + name +
                      "\"> is outside the model folder; only files inside it are converted");
  }
  return path.generic_string();
}

void FindIncludes(const MjcfFile& file, const XMLElement& parent, std::vector<std::string>* out) {
  for (const XMLElement* e = parent.FirstChildElement(); e != nullptr;
       e = e->NextSiblingElement()) {
    if (std::string_view(e->Name()) == "include") {
      out->push_back(IncludeName(file, *e));
    } else {
      FindIncludes(file, *e, out);
    }
  }
}

}  // namespace

bool ElementRef::Inside(std::string_view section) const {
  return std::any_of(ancestors.begin(), ancestors.end(),
                     [&](const XMLElement* a) { return section == a->Name(); });
}

MjcfFileSet::MjcfFileSet(std::string source_dir) : source_dir_(std::move(source_dir)) {}

MjcfFile& MjcfFileSet::Add(const std::string& name) {
  std::vector<std::string> stack;
  return Read(name, &stack);
}

MjcfFile& MjcfFileSet::Read(const std::string& name, std::vector<std::string>* stack) {
  if (std::find(stack->begin(), stack->end(), name) != stack->end()) {
    throw ImportError(stack->back() + " includes " + name + ", which includes it again");
  }
  if (MjcfFile* known = Find(name)) return *known;
  auto file = std::make_unique<MjcfFile>();
  file->name = name;
  file->path = (fs::path(source_dir_) / name).string();
  std::ifstream in(file->path, std::ios::binary);
  if (!in) {
    throw ImportError(stack->empty() ? "cannot read " + file->path
                                     : stack->back() + " includes " + name +
                                           ", which cannot be read (" + file->path + ")");
  }
  std::ostringstream bytes;
  bytes << in.rdbuf();
  file->text = bytes.str();
  if (file->doc.Parse(file->text.data(), file->text.size()) != tinyxml2::XML_SUCCESS) {
    throw ImportError(ParseErrorText(name, file->doc));
  }
  const XMLElement* root = file->doc.RootElement();
  if (root == nullptr || std::string_view(root->Name()) != "mujoco") {
    throw ImportError(name + ": the root element is <" +
                      (root != nullptr ? std::string(root->Name()) : std::string("nothing")) +
                      ">, not <mujoco>: not an MJCF file");
  }
  FindIncludes(*file, *root, &file->includes);
  files_.push_back(std::move(file));
  MjcfFile& added = *files_.back();
  stack->push_back(name);
  for (const std::string& include : added.includes) Read(include, stack);
  stack->pop_back();
  return added;
}

MjcfFile* MjcfFileSet::Find(std::string_view name) {
  for (const auto& file : files_) {
    if (file->name == name) return file.get();
  }
  return nullptr;
}

std::vector<MjcfFile*> MjcfFileSet::Closure(const std::string& root) {
  std::vector<MjcfFile*> closure;
  std::vector<std::string> pending = {root};
  while (!pending.empty()) {
    const std::string name = pending.front();
    pending.erase(pending.begin());
    MjcfFile* file = Find(name);
    if (file == nullptr || std::find(closure.begin(), closure.end(), file) != closure.end()) {
      continue;
    }
    closure.push_back(file);
    pending.insert(pending.end(), file->includes.begin(), file->includes.end());
  }
  return closure;
}

std::vector<ElementRef> MjcfFileSet::Elements(const std::string& root) {
  std::vector<ElementRef> elements;
  MjcfFile* file = Find(root);
  if (file == nullptr) return elements;
  std::vector<XMLElement*> ancestors = {file->doc.RootElement()};
  Collect(file, file->doc.RootElement(), &ancestors, &elements);
  return elements;
}

void MjcfFileSet::Collect(MjcfFile* file, XMLElement* parent, std::vector<XMLElement*>* ancestors,
                          std::vector<ElementRef>* out) {
  for (XMLElement* e = parent->FirstChildElement(); e != nullptr; e = e->NextSiblingElement()) {
    if (std::string_view(e->Name()) == "include") {
      const char* name = e->Attribute("file");
      MjcfFile* included =
          name != nullptr ? Find(fs::path(name).lexically_normal().generic_string()) : nullptr;
      if (included != nullptr) Collect(included, included->doc.RootElement(), ancestors, out);
      continue;
    }
    out->push_back({e, file, *ancestors});
    ancestors->push_back(e);
    Collect(file, e, ancestors, out);
    ancestors->pop_back();
  }
}

std::string ParseErrorText(const std::string& name, const tinyxml2::XMLDocument& doc) {
  // tinyxml2's ErrorStr() is "Error=<name> ErrorID=<n> (0x..) Line number=<n>[: <detail>]".
  const std::string text = doc.ErrorStr() != nullptr ? doc.ErrorStr() : "";
  const size_t line_part = text.find("Line number=");
  const size_t detail = line_part == std::string::npos ? line_part : text.find(": ", line_part);
  std::string what = doc.ErrorName();
  if (detail != std::string::npos) what += ": " + text.substr(detail + 2);
  const int line = doc.ErrorLineNum();
  return name + (line > 0 ? " line " + std::to_string(line) : std::string()) +
         ": the XML does not parse (" + what + ")";
}

std::string PrintFile(const MjcfFile& file, bool without_keyframes) {
  Printer printer(without_keyframes);
  file.doc.Print(&printer);
  return std::string(printer.CStr(), printer.CStrSize() - 1);
}

std::vector<XMLElement*> PrintedElements(const MjcfFile& file, bool without_keyframes) {
  std::vector<XMLElement*> elements;
  XMLElement* root = const_cast<XMLElement*>(file.doc.RootElement());
  if (root == nullptr) return elements;
  elements.push_back(root);
  PreOrder(root, without_keyframes, &elements);
  return elements;
}

std::string Describe(const XMLElement& element) {
  std::string text = "<" + std::string(element.Name());
  for (const char* key : {"name", "class", "file", "joint", "tendon"}) {
    if (const char* value = element.Attribute(key)) {
      text += std::string(" ") + key + "=\"" + value + "\"";
      break;
    }
  }
  text += ">";
  const XMLElement* parent = element.Parent() != nullptr ? element.Parent()->ToElement() : nullptr;
  if (parent != nullptr && std::string_view(parent->Name()) == "default" &&
      std::string_view(element.Name()) != "default") {
    const char* cls = parent->Attribute("class");
    text += std::string(" of <default class=\"") + (cls != nullptr ? cls : "main") + "\">";
  }
  return text;
}

}  // namespace kinema::robot_import
