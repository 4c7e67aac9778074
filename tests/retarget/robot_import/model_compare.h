// Test support for kinema_robot import: load models in MuJoCo 2.2.2 and compare two of them body
// by body, joint by joint and by forward kinematics at random poses.
#pragma once

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <cmath>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

#include "retarget/robot_import/mujoco_loader.h"

namespace kinema::robot_import::import_testing {

inline UniqueModel LoadOrFail(const std::string& path) {
  LoadResult loaded = LoadModel(path);
  EXPECT_TRUE(loaded.model) << path << ": " << loaded.message;
  return std::move(loaded.model);
}

inline std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// The id in `got` of object `id` of `want`: by name, or the same id for an unnamed object.
inline int Match(const mjModel& got, const mjModel& want, int type, int id) {
  const char* name = mj_id2name(&want, type, id);
  return name != nullptr ? mj_name2id(&got, type, name) : id;
}
inline std::string Label(const mjModel& m, int type, int id) {
  const char* name = mj_id2name(&m, type, id);
  return name != nullptr ? name : "#" + std::to_string(id);
}

// Same bodies (names, parents), masses, inertias and inertial frames.
inline void ExpectSameBodies(const mjModel& got, const mjModel& want) {
  ASSERT_EQ(got.nbody, want.nbody);
  for (int b = 1; b < want.nbody; ++b) {
    const std::string name = Label(want, mjOBJ_BODY, b);
    const int g = Match(got, want, mjOBJ_BODY, b);
    ASSERT_GE(g, 0) << name;
    EXPECT_EQ(Label(got, mjOBJ_BODY, got.body_parentid[g]),
              Label(want, mjOBJ_BODY, want.body_parentid[b]))
        << name;
    EXPECT_DOUBLE_EQ(got.body_mass[g], want.body_mass[b]) << name;
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(got.body_inertia[3 * g + k], want.body_inertia[3 * b + k], 1e-15) << name;
      EXPECT_NEAR(got.body_ipos[3 * g + k], want.body_ipos[3 * b + k], 1e-15) << name;
      EXPECT_NEAR(got.body_pos[3 * g + k], want.body_pos[3 * b + k], 1e-15) << name;
    }
    for (int k = 0; k < 4; ++k) {
      EXPECT_NEAR(got.body_iquat[4 * g + k], want.body_iquat[4 * b + k], 1e-15) << name;
      EXPECT_NEAR(got.body_quat[4 * g + k], want.body_quat[4 * b + k], 1e-15) << name;
    }
  }
}

// Same joints: type, range and limits, armature, damping, friction loss.
inline void ExpectSameJoints(const mjModel& got, const mjModel& want) {
  ASSERT_EQ(got.njnt, want.njnt);
  for (int j = 0; j < want.njnt; ++j) {
    const std::string name = Label(want, mjOBJ_JOINT, j);
    const int g = Match(got, want, mjOBJ_JOINT, j);
    ASSERT_GE(g, 0) << name;
    EXPECT_EQ(got.jnt_type[g], want.jnt_type[j]) << name;
    EXPECT_EQ(got.jnt_limited[g], want.jnt_limited[j]) << name;
    EXPECT_EQ(got.jnt_qposadr[g], want.jnt_qposadr[j]) << name;
    EXPECT_DOUBLE_EQ(got.jnt_range[2 * g], want.jnt_range[2 * j]) << name;
    EXPECT_DOUBLE_EQ(got.jnt_range[2 * g + 1], want.jnt_range[2 * j + 1]) << name;
    const int gd = got.jnt_dofadr[g], wd = want.jnt_dofadr[j];
    EXPECT_DOUBLE_EQ(got.dof_armature[gd], want.dof_armature[wd]) << name;
    EXPECT_DOUBLE_EQ(got.dof_damping[gd], want.dof_damping[wd]) << name;
    EXPECT_DOUBLE_EQ(got.dof_frictionloss[gd], want.dof_frictionloss[wd]) << name;
  }
}

// A random pose: hinge and slide joints uniform within their range (or ±π), free and ball
// joints a random position and unit quaternion. [nq], MuJoCo qpos order.
inline std::vector<mjtNum> RandomPose(const mjModel& m, std::mt19937* random) {
  std::vector<mjtNum> qpos(m.qpos0, m.qpos0 + m.nq);
  std::uniform_real_distribution<double> unit(-1, 1);
  const auto quat = [&](mjtNum* q) {
    mjtNum norm = 0;
    for (int k = 0; k < 4; ++k) {
      q[k] = unit(*random);
      norm += q[k] * q[k];
    }
    for (int k = 0; k < 4; ++k) q[k] /= std::sqrt(norm);
  };
  for (int j = 0; j < m.njnt; ++j) {
    mjtNum* q = qpos.data() + m.jnt_qposadr[j];
    switch (m.jnt_type[j]) {
      case mjJNT_FREE:
        for (int k = 0; k < 3; ++k) q[k] = unit(*random);
        quat(q + 3);
        break;
      case mjJNT_BALL:
        quat(q);
        break;
      default: {
        const double lo = m.jnt_limited[j] ? m.jnt_range[2 * j] : -M_PI;
        const double hi = m.jnt_limited[j] ? m.jnt_range[2 * j + 1] : M_PI;
        q[0] = lo + (hi - lo) * (unit(*random) + 1) / 2;
      }
    }
  }
  return qpos;
}

// Every body's position and orientation at `poses` random poses (the same qpos in both models):
// positions within `tolerance` m, orientation quaternions (w x y z, sign-free) within `tolerance`.
inline void ExpectSameForwardKinematics(const mjModel& got, const mjModel& want, int poses,
                                        double tolerance) {
  ASSERT_EQ(got.nq, want.nq);
  mjData* dg = mj_makeData(&got);
  mjData* dw = mj_makeData(&want);
  std::mt19937 random(20240501);
  double worst = 0;
  for (int pose = 0; pose < poses; ++pose) {
    const std::vector<mjtNum> qpos = RandomPose(want, &random);
    std::copy(qpos.begin(), qpos.end(), dg->qpos);
    std::copy(qpos.begin(), qpos.end(), dw->qpos);
    mj_kinematics(&got, dg);
    mj_kinematics(&want, dw);
    for (int b = 1; b < want.nbody; ++b) {
      const int g = Match(got, want, mjOBJ_BODY, b);
      ASSERT_GE(g, 0);
      double dot = 0;
      for (int k = 0; k < 4; ++k) dot += dg->xquat[4 * g + k] * dw->xquat[4 * b + k];
      for (int k = 0; k < 3; ++k) {
        worst = std::max(worst, std::abs(dg->xpos[3 * g + k] - dw->xpos[3 * b + k]));
      }
      const double sign = dot < 0 ? -1 : 1;
      for (int k = 0; k < 4; ++k) {
        worst = std::max(worst, std::abs(dg->xquat[4 * g + k] - sign * dw->xquat[4 * b + k]));
      }
    }
  }
  EXPECT_LE(worst, tolerance) << "largest body position or orientation difference";
  mj_deleteData(dg);
  mj_deleteData(dw);
}

}  // namespace kinema::robot_import::import_testing
