// What the page draws the robot from (web/README.md, "scene" and "mesh"), checked against the
// compiled MuJoCo models of the shipped robots.
#include "web/scene_message.h"

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <nlohmann/json.hpp>
#include <set>
#include <string>

#include "msgs/smpl_skeleton.h"
#include "tests/web/web_test_support.h"

namespace kinema::web {
namespace {

using nlohmann::json;

TEST(WebSceneTest, TheG1sBodiesGeomsAndMeshesAreMuJoCos) {
  const retarget::RobotModel& robot = testing::G1();
  const mjModel& m = robot.model();
  const SceneMessages scene = MakeSceneMessages(robot, robot.hash());
  const json j = json::parse(scene.scene);
  EXPECT_EQ(j["type"], "scene");
  EXPECT_EQ(j["robot"], robot.name());
  EXPECT_EQ(j["model_hash"], robot.hash());

  const json& bodies = j["bodies"];
  ASSERT_EQ(bodies.size(), static_cast<size_t>(m.nbody - 1));
  for (int b = 1; b < m.nbody; ++b) {
    EXPECT_EQ(bodies[b - 1]["name"], mj_id2name(&m, mjOBJ_BODY, b)) << b;
    EXPECT_EQ(bodies[b - 1]["parent"], m.body_parentid[b] - 1) << b;
    EXPECT_LT(bodies[b - 1]["parent"].get<int>(), b - 1) << "parents come first";
  }
  const int root = j["root_body"];
  ASSERT_GE(root, 0);
  EXPECT_EQ(bodies[root]["name"], robot.root_body());
  EXPECT_EQ(bodies[root]["parent"], -1);

  // Every geom of the robot's bodies, in order.
  const json& geoms = j["geoms"];
  std::vector<int> robot_geoms;
  for (int g = 0; g < m.ngeom; ++g) {
    if (m.geom_bodyid[g] != 0) robot_geoms.push_back(g);
  }
  ASSERT_EQ(geoms.size(), robot_geoms.size());
  const std::set<std::string> types = {"plane",    "sphere", "capsule", "ellipsoid",
                                       "cylinder", "box",    "mesh"};
  int mesh_geoms = 0;
  for (size_t i = 0; i < geoms.size(); ++i) {
    const json& geom = geoms[i];
    const int g = robot_geoms[i];
    EXPECT_EQ(geom["body"], m.geom_bodyid[g] - 1);
    EXPECT_EQ(types.count(geom["type"].get<std::string>()), 1u) << geom["type"];
    ASSERT_EQ(geom["size"].size(), 3u);
    ASSERT_EQ(geom["pos"].size(), 3u);
    ASSERT_EQ(geom["quat"].size(), 4u);
    ASSERT_EQ(geom["rgba"].size(), 4u);
    for (int k = 0; k < 3; ++k) {
      EXPECT_FLOAT_EQ(geom["pos"][k].get<float>(), static_cast<float>(m.geom_pos[3 * g + k]));
      EXPECT_FLOAT_EQ(geom["size"][k].get<float>(), static_cast<float>(m.geom_size[3 * g + k]));
    }
    for (int k = 0; k < 4; ++k) {
      EXPECT_FLOAT_EQ(geom["quat"][k].get<float>(), static_cast<float>(m.geom_quat[4 * g + k]));
    }
    EXPECT_EQ(geom["group"], m.geom_group[g]);
    const int mesh = geom["mesh"];
    if (geom["type"] == "mesh") {
      ++mesh_geoms;
      EXPECT_EQ(mesh, m.geom_dataid[g]);
      EXPECT_GE(mesh, 0);
      EXPECT_LT(mesh, m.nmesh);
    } else {
      EXPECT_EQ(mesh, -1);
    }
  }
  EXPECT_GT(mesh_geoms, 0) << "the G1 is drawn from meshes";

  // The G1's visual meshes take their colour from their materials ("black", "metal").
  int black = 0;
  for (size_t i = 0; i < geoms.size(); ++i) {
    const int material = m.geom_matid[robot_geoms[i]];
    if (material >= 0 && std::string(mj_id2name(&m, mjOBJ_MATERIAL, material)) == "black") {
      ++black;
      EXPECT_FLOAT_EQ(geoms[i]["rgba"][0].get<float>(), 0.2f);
    }
  }
  EXPECT_GT(black, 0);

  // One binary mesh message per mesh, in order, matching the scene's table.
  const json& meshes = j["meshes"];
  ASSERT_EQ(meshes.size(), static_cast<size_t>(m.nmesh));
  ASSERT_EQ(scene.meshes.size(), static_cast<size_t>(m.nmesh));
  for (int k = 0; k < m.nmesh; ++k) {
    const int vertices = m.mesh_vertnum[k], faces = m.mesh_facenum[k];
    EXPECT_EQ(meshes[k]["name"], mj_id2name(&m, mjOBJ_MESH, k));
    EXPECT_EQ(meshes[k]["vertices"], vertices);
    EXPECT_EQ(meshes[k]["faces"], faces);
    const std::string& bytes = scene.meshes[k];
    ASSERT_EQ(bytes.size(), 16u + 12u * vertices + 12u * faces) << k;
    const testing::MeshMessage mesh = testing::ParseMesh(bytes);
    EXPECT_EQ(mesh.index, static_cast<uint32_t>(k));
    EXPECT_EQ(mesh.vertices, static_cast<uint32_t>(vertices));
    EXPECT_EQ(mesh.faces, static_cast<uint32_t>(faces));
    for (int i = 0; i < 3 * vertices; ++i) {
      ASSERT_EQ(mesh.vertex_data[i], m.mesh_vert[3 * m.mesh_vertadr[k] + i]) << k << " " << i;
    }
    for (uint32_t index : mesh.face_data) ASSERT_LT(index, mesh.vertices) << k;
  }

  // The SMPL skeleton the page draws the motion with.
  ASSERT_EQ(j["smpl"]["joints"].size(), static_cast<size_t>(msgs::kSmplJointCount));
  ASSERT_EQ(j["smpl"]["parents"].size(), static_cast<size_t>(msgs::kSmplJointCount));
  EXPECT_EQ(j["smpl"]["joints"][0], msgs::kSmplJointNames[0]);
  EXPECT_EQ(j["smpl"]["parents"][0], -1);
  for (int i = 1; i < msgs::kSmplJointCount; ++i) {
    EXPECT_LT(j["smpl"]["parents"][i].get<int>(), i);
    EXPECT_GE(j["smpl"]["parents"][i].get<int>(), 0);
  }
}

TEST(WebSceneTest, MatchesSaysWhetherTheDescriptionIsThisModel) {
  const retarget::RobotModel& robot = testing::Humanoid();
  EXPECT_TRUE(json::parse(MakeSceneMessages(robot, std::nullopt).scene)["matches"].is_null());
  EXPECT_EQ(json::parse(MakeSceneMessages(robot, robot.hash()).scene)["matches"], true);
  EXPECT_EQ(json::parse(MakeSceneMessages(robot, std::string("0123456789abcdef")).scene)["matches"],
            false);
}

TEST(WebSceneTest, TheWorldsGeomsAreLeftOut) {
  // The humanoid's scene: the robot on a floor, the floor a geom of the world body.
  const retarget::RobotModel scene =
      retarget::RobotModel::Load(testing::HumanoidDir() + "/scene.xml");
  const mjModel& m = scene.model();
  int world_geoms = 0;
  for (int g = 0; g < m.ngeom; ++g) world_geoms += m.geom_bodyid[g] == 0;
  ASSERT_GT(world_geoms, 0) << "the scene has a floor";
  const json j = json::parse(MakeSceneMessages(scene, std::nullopt).scene);
  EXPECT_EQ(j["geoms"].size(), static_cast<size_t>(m.ngeom - world_geoms));
  for (const json& geom : j["geoms"]) {
    EXPECT_NE(geom["type"], "plane");
    EXPECT_GE(geom["body"].get<int>(), 0);
  }
  EXPECT_TRUE(j["meshes"].empty());
  EXPECT_EQ(j["bodies"].size(), static_cast<size_t>(m.nbody - 1));
}

TEST(WebSceneTest, ARgbaOfItsOwnTakesPrecedenceOverTheMaterial) {
  // MuJoCo's rule (MJCF reference, geom/rgba): a geom's rgba other than the default
  // (0.5 0.5 0.5 1) is drawn instead of its material's.
  const retarget::RobotModel robot = retarget::RobotModel::FromString(R"(
    <mujoco model="coloured">
      <asset><material name="red" rgba="1 0 0 1"/></asset>
      <worldbody>
        <body name="base">
          <freejoint/>
          <geom name="plain" type="sphere" size="0.1" material="red"/>
          <geom name="own" type="box" size="0.1 0.1 0.1" material="red" rgba="0 0 1 1"/>
          <geom name="none" type="capsule" size="0.05 0.1" rgba="0 1 0 0.5"/>
          <body name="arm" pos="0 0 0.3">
            <joint name="elbow" type="hinge"/>
            <geom type="sphere" size="0.05"/>
          </body>
        </body>
      </worldbody>
    </mujoco>)",
                                                                      "coloured");
  const json geoms = json::parse(MakeSceneMessages(robot, std::nullopt).scene)["geoms"];
  ASSERT_EQ(geoms.size(), 4u);
  EXPECT_EQ(geoms[0]["rgba"], json({1.0, 0.0, 0.0, 1.0})) << "the material's";
  EXPECT_EQ(geoms[1]["rgba"], json({0.0, 0.0, 1.0, 1.0})) << "its own";
  EXPECT_EQ(geoms[2]["rgba"], json({0.0, 1.0, 0.0, 0.5})) << "its own, no material";
  EXPECT_EQ(geoms[3]["rgba"], json({0.5, 0.5, 0.5, 1.0})) << "the default";
  EXPECT_EQ(geoms[3]["body"], 1);
  EXPECT_EQ(geoms[1]["type"], "box");
  EXPECT_EQ(geoms[2]["type"], "capsule");
}

}  // namespace
}  // namespace kinema::web
