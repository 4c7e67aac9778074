// Keyframes: MuJoCo 2.2.2 counts the whitespace after a keyframe's last value as one more value
// (a multi-line qpos ending in a line break is "invalid qpos size"). Pass 1 collapses such
// values onto one line; pass 2 checks each key's sizes against the model compiled without its
// keyframes and repairs or drops what does not fit, with the reason.
#pragma once

#include <mujoco/mujoco.h>

#include <vector>

#include "retarget/robot_import/change_log.h"
#include "retarget/robot_import/mjcf_files.h"

namespace kinema::robot_import {

// The qpos, qvel, act, ctrl, mpos and mquat values of every <key> of files not converted yet
// that end in whitespace, collapsed onto one line (values unchanged).
void NormaliseKeyframes(const std::vector<ElementRef>& elements, ChangeLog* log);

// Every <key> of the files in `files`: a qpos of the wrong size drops the key; a qvel, act, ctrl,
// mpos or mquat of the wrong size is dropped (MuJoCo's default, zeros or the body pose, is used).
// Sizes are those of `model` (nq, nv, na, nu, 3·nmocap, 4·nmocap).
void CheckKeyframes(const std::vector<ElementRef>& elements, const std::vector<MjcfFile*>& files,
                    const mjModel& model, ChangeLog* log);

}  // namespace kinema::robot_import
