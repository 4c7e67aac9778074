// MuJoCo 2.2.2 as the import uses it: loading a written MJCF file (the model or the loader's
// message, never an abort), reading what the loader rejected, and the quantities the conversions
// need from the compiled model.
#pragma once

#include <mujoco/mujoco.h>

#include <memory>
#include <string>
#include <vector>

namespace kinema::robot_import {

struct ModelDeleter {
  void operator()(mjModel* model) const { mj_deleteModel(model); }
};
using UniqueModel = std::unique_ptr<mjModel, ModelDeleter>;

struct LoadResult {
  UniqueModel model;    // null when the loader refused the file
  std::string message;  // the loader's error, or its warning for a model that loaded
};

// mj_loadXML of `path`; relative asset paths resolve against the file's folder.
LoadResult LoadModel(const std::string& path);

// What MuJoCo 2.2.2's loader rejected, read from its message.
struct Rejection {
  enum class Kind {
    kAttribute,  // "Schema violation: unrecognized attribute: 'X'", Element 'E', line N
    kElement,    // "Schema violation: unrecognized element", Element 'E', line N
    kKeyword,    // "invalid keyword: 'X'", Element 'E', line N
    kOther,      // anything else (a compile error): not fixed automatically
  };
  Kind kind = Kind::kOther;
  std::string element;  // E
  int line = 0;         // N, in the file as written
  std::string word;     // X: the attribute or the keyword
};
Rejection ReadRejection(const std::string& message);

// `message` on one line (MuJoCo's messages span several).
std::string OneLine(const std::string& message);

// The model at qpos0 after mj_forward, as MuJoCo 3 measures it for dampratio.
struct Qpos0Measurements {
  std::vector<double> inertia_diagonal;  // [nv] diagonal of the joint-space inertia incl. armature
  std::vector<double> moment;            // [nu x nv] actuator moment arms, row-major
};
Qpos0Measurements MeasureAtQpos0(const mjModel& model);

// Counts and total mass of a compiled model.
struct ModelFigures {
  int nq = 0, nv = 0, nu = 0, na = 0, nbody = 0, njnt = 0, nmesh = 0, nkey = 0;
  double mass = 0;  // kg, sum of body masses
};
ModelFigures Figures(const mjModel& model);

// A compiled name, or "" (MuJoCo's mj_id2name).
std::string NameOf(const mjModel& model, int type, int id);

}  // namespace kinema::robot_import
