#include "web/scene_message.h"

#include <mujoco/mujoco.h>

#include <nlohmann/json.hpp>

#include "msgs/smpl_skeleton.h"
#include "web/binary_writer.h"

namespace kinema::web {
namespace {

using nlohmann::json;

const char* GeomTypeName(int type) {
  switch (type) {
    case mjGEOM_PLANE:
      return "plane";
    case mjGEOM_HFIELD:
      return "hfield";
    case mjGEOM_SPHERE:
      return "sphere";
    case mjGEOM_CAPSULE:
      return "capsule";
    case mjGEOM_ELLIPSOID:
      return "ellipsoid";
    case mjGEOM_CYLINDER:
      return "cylinder";
    case mjGEOM_BOX:
      return "box";
    case mjGEOM_MESH:
      return "mesh";
    default:
      return "unknown";
  }
}

std::string Name(const mjModel& m, mjtObj type, int id) {
  const char* name = mj_id2name(&m, type, id);
  return name != nullptr ? name : "";
}

json Floats(const mjtNum* v, int n) {
  json a = json::array();
  for (int i = 0; i < n; ++i) a.push_back(static_cast<float>(v[i]));
  return a;
}

json Floats(const float* v, int n) {
  json a = json::array();
  for (int i = 0; i < n; ++i) a.push_back(v[i]);
  return a;
}

}  // namespace

SceneMessages MakeSceneMessages(const retarget::RobotModel& robot,
                                const std::optional<std::string>& description_hash) {
  const mjModel& m = robot.model();
  json bodies = json::array();
  for (int b = 1; b < m.nbody; ++b) {
    bodies.push_back({{"name", Name(m, mjOBJ_BODY, b)}, {"parent", m.body_parentid[b] - 1}});
  }
  json geoms = json::array();
  for (int g = 0; g < m.ngeom; ++g) {
    if (m.geom_bodyid[g] == 0) continue;  // the world's (a floor): the page draws its own
    // MuJoCo's rule: the material's colour, unless the geom has an rgba other than the default.
    const int material = m.geom_matid[g];
    const float* own = m.geom_rgba + 4 * g;
    const bool default_rgba = own[0] == 0.5f && own[1] == 0.5f && own[2] == 0.5f && own[3] == 1.0f;
    const float* rgba = material >= 0 && default_rgba ? m.mat_rgba + 4 * material : own;
    const bool mesh = m.geom_type[g] == mjGEOM_MESH;
    geoms.push_back({{"body", m.geom_bodyid[g] - 1},
                     {"type", GeomTypeName(m.geom_type[g])},
                     {"size", Floats(m.geom_size + 3 * g, 3)},
                     {"pos", Floats(m.geom_pos + 3 * g, 3)},
                     {"quat", Floats(m.geom_quat + 4 * g, 4)},
                     {"rgba", Floats(rgba, 4)},
                     {"group", m.geom_group[g]},
                     {"mesh", mesh ? m.geom_dataid[g] : -1}});
  }
  SceneMessages out;
  json meshes = json::array();
  for (int k = 0; k < m.nmesh; ++k) {
    const int vertices = m.mesh_vertnum[k], faces = m.mesh_facenum[k];
    meshes.push_back({{"name", Name(m, mjOBJ_MESH, k)}, {"vertices", vertices}, {"faces", faces}});
    BinaryWriter w(16 + 12 * static_cast<size_t>(vertices) + 12 * static_cast<size_t>(faces));
    w.U32(static_cast<uint32_t>(BinaryKind::kMesh));
    w.U32(static_cast<uint32_t>(k));
    w.U32(static_cast<uint32_t>(vertices));
    w.U32(static_cast<uint32_t>(faces));
    const float* v = m.mesh_vert + 3 * m.mesh_vertadr[k];
    for (int i = 0; i < 3 * vertices; ++i) w.F32(v[i]);
    const int* f = m.mesh_face + 3 * m.mesh_faceadr[k];
    for (int i = 0; i < 3 * faces; ++i) w.U32(static_cast<uint32_t>(f[i]));
    out.meshes.push_back(w.Take());
  }
  json smpl_joints = json::array(), smpl_parents = json::array();
  for (int j = 0; j < msgs::kSmplJointCount; ++j) {
    smpl_joints.push_back(std::string(msgs::kSmplJointNames[j]));
    smpl_parents.push_back(msgs::kSmplParents[j]);
  }
  json scene = {
      {"type", "scene"},
      {"robot", robot.name()},
      {"model_hash", robot.hash()},
      {"matches", description_hash ? json(*description_hash == robot.hash()) : json(nullptr)},
      {"root_body", robot.root_body_id() - 1},
      {"bodies", bodies},
      {"geoms", geoms},
      {"meshes", meshes},
      {"smpl", {{"joints", smpl_joints}, {"parents", smpl_parents}}}};
  out.scene = scene.dump(-1, ' ', false, json::error_handler_t::replace);
  return out;
}

}  // namespace kinema::web
