#include "retarget/robot_import/model_selection.h"

#include <tinyxml2.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <map>
#include <set>

#include "retarget/robot_import/import_error.h"
#include "retarget/robot_import/mjcf_files.h"

namespace kinema::robot_import {
namespace {

namespace fs = std::filesystem;
using tinyxml2::XMLElement;

struct Outline {
  std::vector<std::string> includes;  // files included anywhere in it
  bool has_bodies = false;            // a <body> in a <worldbody>
};

void Scan(const XMLElement& parent, bool in_worldbody, Outline* outline) {
  for (const XMLElement* e = parent.FirstChildElement(); e != nullptr;
       e = e->NextSiblingElement()) {
    const std::string_view name = e->Name();
    if (name == "include" && e->Attribute("file") != nullptr) {
      outline->includes.push_back(
          fs::path(e->Attribute("file")).lexically_normal().generic_string());
    }
    if (name == "body" && in_worldbody) outline->has_bodies = true;
    Scan(*e, in_worldbody || name == "worldbody", outline);
  }
}

Outline Read(const fs::path& dir, const std::string& name) {
  tinyxml2::XMLDocument doc;
  const std::string path = (dir / name).string();
  const tinyxml2::XMLError error = doc.LoadFile(path.c_str());
  if (error == tinyxml2::XML_ERROR_FILE_NOT_FOUND ||
      error == tinyxml2::XML_ERROR_FILE_COULD_NOT_BE_OPENED) {
    return {};
  }
  if (error != tinyxml2::XML_SUCCESS) throw ImportError(ParseErrorText(name, doc));
  Outline outline;
  if (doc.RootElement() != nullptr) Scan(*doc.RootElement(), false, &outline);
  return outline;
}

bool IsScene(const std::string& name) {
  std::string lower = name;
  std::transform(lower.begin(), lower.end(), lower.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return lower.find("scene") != std::string::npos;
}

std::string List(const std::vector<std::string>& names) {
  std::string text;
  for (const std::string& n : names) text += (text.empty() ? "" : ", ") + n;
  return text;
}

// Every file `name` includes, directly or not.
std::set<std::string> Reach(const fs::path& dir, const std::string& name,
                            std::map<std::string, Outline>* outlines) {
  std::set<std::string> reached;
  std::vector<std::string> pending = {name};
  while (!pending.empty()) {
    const std::string next = pending.back();
    pending.pop_back();
    if (outlines->count(next) == 0) (*outlines)[next] = Read(dir, next);
    for (const std::string& include : (*outlines)[next].includes) {
      if (reached.insert(include).second) pending.push_back(include);
    }
  }
  return reached;
}

}  // namespace

ModelSelection SelectModelFiles(const std::string& source_dir, const std::string& model) {
  const fs::path dir(source_dir);
  std::vector<std::string> xmls;
  std::error_code error;
  for (const fs::directory_entry& entry : fs::directory_iterator(dir, error)) {
    if (entry.is_regular_file() && entry.path().extension() == ".xml") {
      xmls.push_back(entry.path().filename().string());
    }
  }
  std::sort(xmls.begin(), xmls.end());
  if (xmls.empty()) throw ImportError("no .xml file in " + source_dir);

  std::map<std::string, Outline> outlines;
  for (const std::string& name : xmls) outlines[name] = Read(dir, name);
  std::vector<std::string> scenes;
  for (const std::string& name : xmls) {
    if (IsScene(name)) scenes.push_back(name);
  }

  ModelSelection selection;
  if (!model.empty()) {
    fs::path given = fs::path(model);
    if (given.is_absolute()) given = given.lexically_relative(fs::absolute(dir));
    selection.robot = given.lexically_normal().generic_string();
    if (selection.robot.empty() || selection.robot.rfind("..", 0) == 0 ||
        !fs::is_regular_file(dir / selection.robot, error)) {
      throw ImportError("--model " + model + ": no such file in " + source_dir);
    }
  } else {
    std::vector<std::string> candidates;
    for (const std::string& scene : scenes) {
      for (const std::string& include : outlines[scene].includes) {
        if (outlines.count(include) == 0) outlines[include] = Read(dir, include);
        if (outlines[include].has_bodies &&
            std::find(candidates.begin(), candidates.end(), include) == candidates.end()) {
          candidates.push_back(include);
        }
      }
    }
    if (candidates.empty()) {
      for (const std::string& name : xmls) {
        if (!IsScene(name)) candidates.push_back(name);
      }
    }
    if (candidates.empty() && scenes.size() == 1)
      candidates = scenes;  // a scene with the robot in it
    if (candidates.size() != 1) {
      throw ImportError("several robot files in " + source_dir + " (" +
                        List(candidates.empty() ? xmls : candidates) +
                        "): choose one with --model FILE");
    }
    selection.robot = candidates.front();
  }
  for (const std::string& scene : scenes) {
    if (scene != selection.robot && Reach(dir, scene, &outlines).count(selection.robot) != 0) {
      selection.scenes.push_back(scene);
    }
  }
  std::set<std::string> used = Reach(dir, selection.robot, &outlines);
  used.insert(selection.robot);
  for (const std::string& scene : selection.scenes) {
    used.insert(scene);
    for (const std::string& name : Reach(dir, scene, &outlines)) used.insert(name);
  }
  for (const std::string& name : xmls) {
    if (used.count(name) == 0) selection.others.push_back(name);
  }
  return selection;
}

}  // namespace kinema::robot_import
