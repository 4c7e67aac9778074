// The files a model references besides its MJCF (meshes, textures, height fields, skins), found
// where MuJoCo would look for them (meshdir, texturedir) or in the folder given with --meshes,
// and copied into the output keeping the meshdir/texturedir layout; and the licence and
// provenance files (LICENSE*, README*, CHANGELOG*) copied beside the model.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "retarget/robot_import/change_log.h"
#include "retarget/robot_import/mjcf_files.h"

namespace kinema::robot_import {

struct AssetFile {
  std::string kind;    // mesh, texture, hfield, skin
  std::string source;  // the file found
  std::string dest;    // relative to the output folder, e.g. "assets/pelvis.STL"
  std::uintmax_t bytes = 0;
};

// The asset files of the model whose elements are `elements`. `meshes_dir` (may be empty) is
// searched after the model's own meshdir/texturedir. A file path that would leave the output
// folder is rewritten to the file's name (recorded in `log`). Throws ImportError for a file found
// nowhere, naming it, where it was looked for and --meshes.
std::vector<AssetFile> FindAssets(const std::vector<ElementRef>& elements,
                                  const std::string& source_dir, const std::string& meshes_dir,
                                  ChangeLog* log);

// Copies each asset to out_dir/dest (the same dest once).
void CopyAssets(const std::vector<AssetFile>& assets, const std::string& out_dir);

struct Provenance {
  std::string licence;              // the licence file copied (its source path)
  std::vector<std::string> copied;  // names written in the output folder
};
// Copies `licence` (--licence) if given, else every LICENSE*/LICENCE* of `source_dir`, and every
// README*/CHANGELOG* of `source_dir`. Throws ImportError when there is no licence, naming
// --licence.
Provenance CopyProvenance(const std::string& source_dir, const std::string& licence,
                          const std::string& out_dir);

}  // namespace kinema::robot_import
