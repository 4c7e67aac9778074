// Writing a model's files and loading them in MuJoCo 2.2.2 until they load: whatever the loader
// still rejects (an attribute, an element, a keyword that no deliberate conversion handles) is
// dropped as "not expressible in MuJoCo 2.2.2" and the model loaded again, a bounded number of
// times.
#pragma once

#include <string>

#include "retarget/robot_import/change_log.h"
#include "retarget/robot_import/mjcf_files.h"
#include "retarget/robot_import/mujoco_loader.h"

namespace kinema::robot_import {

enum class WriteMode {
  kIntermediate,  // every file printed, without its keyframes (the model for pass 2)
  kFinal,         // changed files printed, unchanged ones copied byte for byte
};

// Writes the files of the model `root` under `out_dir` (sub-folders as in the source).
void WriteModelFiles(MjcfFileSet& files, const std::string& root, const std::string& out_dir,
                     WriteMode mode);

// Writes the model `root` and loads out_dir/root. While MuJoCo rejects an attribute (element,
// keyword), removes it from every element of that name in the model's files, records it, writes
// and loads again, at most `max_fixes` times. Throws ImportError with the loader's message when
// the model still does not load or the rejection is not of that kind.
LoadResult LoadConverted(MjcfFileSet& files, const std::string& root, const std::string& out_dir,
                         WriteMode mode, int max_fixes, ChangeLog* log);

}  // namespace kinema::robot_import
