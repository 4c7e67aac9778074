#include "retarget/robot_import/assets.h"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <set>

#include "retarget/robot_import/import_error.h"

namespace kinema::robot_import {
namespace {

namespace fs = std::filesystem;

// meshdir, texturedir and strippath as the model's <compiler> elements leave them (the last one
// read wins, as in MuJoCo).
struct AssetDir {
  std::string source;                  // as the source model says, relative to its folder
  std::string output;                  // in the output folder
  const ElementRef* set_by = nullptr;  // the <compiler> that set it
};
struct AssetDirs {
  AssetDir mesh, texture;
  bool strippath = false;
};

bool Escapes(const fs::path& relative) {
  return relative.is_absolute() || (!relative.empty() && *relative.begin() == "..");
}

// A meshdir or texturedir outside the model folder: the output keeps the files in "assets".
void KeepInside(AssetDir* dir, const char* attribute, ChangeLog* log) {
  dir->output = dir->source;
  if (dir->set_by == nullptr || !Escapes(fs::path(dir->source).lexically_normal())) return;
  dir->output = "assets";
  log->SetAttribute(*dir->set_by->file, dir->set_by->element, attribute, dir->output,
                    "the source folder is outside the model folder; the output keeps the files "
                    "beside the model");
}

AssetDirs ReadDirs(const std::vector<ElementRef>& elements, ChangeLog* log) {
  AssetDirs dirs;
  for (const ElementRef& ref : elements) {
    if (ref.name() != "compiler") continue;
    if (const char* v = ref.element->Attribute("meshdir")) dirs.mesh = {v, v, &ref};
    if (const char* v = ref.element->Attribute("texturedir")) dirs.texture = {v, v, &ref};
    if (const char* v = ref.element->Attribute("strippath")) {
      dirs.strippath = std::string(v) == "true";
    }
  }
  KeepInside(&dirs.mesh, "meshdir", log);
  KeepInside(&dirs.texture, "texturedir", log);
  return dirs;
}

bool StartsWith(const std::string& name, const char* prefix) {
  std::string lower = name;
  std::transform(lower.begin(), lower.end(), lower.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return lower.rfind(prefix, 0) == 0;
}

}  // namespace

std::vector<AssetFile> FindAssets(const std::vector<ElementRef>& elements,
                                  const std::string& source_dir, const std::string& meshes_dir,
                                  ChangeLog* log) {
  const AssetDirs dirs = ReadDirs(elements, log);
  std::vector<AssetFile> assets;
  std::set<std::string> seen;
  for (const ElementRef& ref : elements) {
    const std::string kind(ref.name());
    if (ref.parent_name() != "asset" ||
        (kind != "mesh" && kind != "texture" && kind != "hfield" && kind != "skin")) {
      continue;
    }
    const AssetDir& asset_dir = kind == "texture" ? dirs.texture : dirs.mesh;
    const std::string& dir = asset_dir.source;
    for (const char* attribute :
         {"file", "fileright", "fileleft", "fileup", "filedown", "filefront", "fileback"}) {
      const char* value = ref.element->Attribute(attribute);
      if (value == nullptr || value[0] == '\0') continue;
      fs::path name = dirs.strippath ? fs::path(value).filename() : fs::path(value);
      std::vector<fs::path> candidates;
      if (name.is_absolute()) {
        candidates.push_back(name);
      } else {
        candidates.push_back(fs::path(dir).is_absolute() ? fs::path(dir) / name
                                                         : fs::path(source_dir) / dir / name);
      }
      if (!meshes_dir.empty()) {
        candidates.push_back(fs::path(meshes_dir) / name.relative_path());
        candidates.push_back(fs::path(meshes_dir) / name.filename());
      }
      const auto found = std::find_if(candidates.begin(), candidates.end(), [](const fs::path& p) {
        std::error_code error;
        return fs::is_regular_file(p, error);
      });
      if (found == candidates.end()) {
        std::string looked;
        for (const fs::path& p : candidates) looked += (looked.empty() ? "" : ", ") + p.string();
        throw ImportError(kind + " file " + value + " (" + ref.file->name + " line " +
                          std::to_string(ref.element->GetLineNum()) + ") not found: looked for " +
                          looked +
                          "; give the folder that holds the meshes and textures with "
                          "--meshes DIR");
      }
      // Where it goes: meshdir/texturedir as MuJoCo will look for it in the output folder.
      fs::path dest = (fs::path(asset_dir.output) / name).lexically_normal();
      if (Escapes(dest)) {
        const std::string flat = name.filename().string();
        log->SetAttribute(*ref.file, ref.element, attribute, flat,
                          "the file is outside the output folder: copied beside the others");
        dest = (fs::path(asset_dir.output) / flat).lexically_normal();
      }
      if (!seen.insert(dest.generic_string()).second) continue;
      assets.push_back({kind, found->string(), dest.generic_string(), fs::file_size(*found)});
    }
  }
  return assets;
}

void CopyAssets(const std::vector<AssetFile>& assets, const std::string& out_dir) {
  for (const AssetFile& asset : assets) {
    const fs::path dest = fs::path(out_dir) / asset.dest;
    std::error_code error;
    fs::create_directories(dest.parent_path(), error);
    fs::copy_file(asset.source, dest, fs::copy_options::overwrite_existing, error);
    if (error) {
      throw ImportError("cannot copy " + asset.source + " to " + dest.string() + ": " +
                        error.message());
    }
  }
}

Provenance CopyProvenance(const std::string& source_dir, const std::string& licence,
                          const std::string& out_dir) {
  std::vector<fs::path> sources;
  std::vector<fs::path> licences;
  std::error_code error;
  for (const fs::directory_entry& entry : fs::directory_iterator(source_dir, error)) {
    if (!entry.is_regular_file()) continue;
    const std::string name = entry.path().filename().string();
    if (StartsWith(name, "license") || StartsWith(name, "licence"))
      licences.push_back(entry.path());
    if (StartsWith(name, "readme") || StartsWith(name, "changelog"))
      sources.push_back(entry.path());
  }
  std::sort(licences.begin(), licences.end());
  std::sort(sources.begin(), sources.end());
  Provenance provenance;
  if (!licence.empty()) {
    if (!fs::is_regular_file(licence, error)) {
      throw ImportError("--licence " + licence + ": no such file");
    }
    licences = {fs::path(licence)};
  } else if (licences.empty()) {
    throw ImportError("no LICENSE file in " + source_dir +
                      ": give the robot's licence file with --licence FILE");
  }
  provenance.licence = licences.front().string();
  sources.insert(sources.begin(), licences.begin(), licences.end());
  for (const fs::path& source : sources) {
    const fs::path dest = fs::path(out_dir) / source.filename();
    fs::copy_file(source, dest, fs::copy_options::overwrite_existing, error);
    if (error) {
      throw ImportError("cannot copy " + source.string() + " to " + dest.string() + ": " +
                        error.message());
    }
    provenance.copied.push_back(source.filename().string());
  }
  return provenance;
}

}  // namespace kinema::robot_import
