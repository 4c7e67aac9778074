#include "retarget/robot_import/mujoco_loader.h"

#include <regex>
#include <stdexcept>

namespace kinema::robot_import {
namespace {

constexpr int kMessageSize = 2048;

struct DataDeleter {
  void operator()(mjData* data) const { mj_deleteData(data); }
};

}  // namespace

LoadResult LoadModel(const std::string& path) {
  char message[kMessageSize] = "";
  LoadResult result;
  result.model.reset(mj_loadXML(path.c_str(), nullptr, message, kMessageSize));
  result.message = message;
  if (!result.model && result.message.empty()) result.message = "MuJoCo could not load the model";
  return result;
}

Rejection ReadRejection(const std::string& message) {
  static const std::regex kAttribute("unrecognized attribute: '([^']*)'");
  static const std::regex kKeyword("invalid keyword: '([^']*)'");
  static const std::regex kWhere("Element '([^']*)', line ([0-9]+)");
  Rejection rejection;
  std::smatch where;
  if (!std::regex_search(message, where, kWhere)) return rejection;
  std::smatch what;
  if (std::regex_search(message, what, kAttribute)) {
    rejection.kind = Rejection::Kind::kAttribute;
    rejection.word = what[1];
  } else if (message.find("unrecognized element") != std::string::npos) {
    rejection.kind = Rejection::Kind::kElement;
  } else if (std::regex_search(message, what, kKeyword)) {
    rejection.kind = Rejection::Kind::kKeyword;
    rejection.word = what[1];
  } else {
    return rejection;
  }
  rejection.element = where[1];
  rejection.line = std::stoi(where[2]);
  return rejection;
}

std::string OneLine(const std::string& message) {
  std::string line;
  for (char c : message) {
    if (c == '\n' || c == '\r') {
      if (!line.empty() && line.back() != ' ') line += "; ";
    } else {
      line += c;
    }
  }
  while (!line.empty() && (line.back() == ' ' || line.back() == ';')) line.pop_back();
  return line;
}

Qpos0Measurements MeasureAtQpos0(const mjModel& model) {
  std::unique_ptr<mjData, DataDeleter> data(mj_makeData(&model));
  if (!data) throw std::runtime_error("mj_makeData failed (out of memory?)");
  mj_resetData(&model, data.get());  // qpos = qpos0
  mj_forward(&model, data.get());
  const int nv = model.nv;
  std::vector<mjtNum> full(static_cast<size_t>(nv) * nv);
  if (nv > 0) mj_fullM(&model, full.data(), data->qM);
  Qpos0Measurements result;
  result.inertia_diagonal.resize(nv);
  for (int i = 0; i < nv; ++i) result.inertia_diagonal[i] = full[static_cast<size_t>(i) * nv + i];
  result.moment.assign(data->actuator_moment,
                       data->actuator_moment + static_cast<size_t>(model.nu) * nv);
  return result;
}

ModelFigures Figures(const mjModel& model) {
  ModelFigures figures;
  figures.nq = model.nq;
  figures.nv = model.nv;
  figures.nu = model.nu;
  figures.na = model.na;
  figures.nbody = model.nbody;
  figures.njnt = model.njnt;
  figures.nmesh = model.nmesh;
  figures.nkey = model.nkey;
  for (int i = 0; i < model.nbody; ++i) figures.mass += model.body_mass[i];
  return figures;
}

std::string NameOf(const mjModel& model, int type, int id) {
  const char* name = mj_id2name(&model, type, id);
  return name != nullptr ? name : "";
}

}  // namespace kinema::robot_import
