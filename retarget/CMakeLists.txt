# SMPL frames to robot joint positions: robot models and mapping configs, the IK (ik/), quality
# metrics, batch retargeting and the retarget node (node/). Links MuJoCo; never the model.
kinema_library(retarget
  SOURCES batch.cc dependency_check.cc mapping.cc metrics.cc mujoco_model.cc robot_model.cc
          self_collision_pairs.cc
          ik/box_qp.cc ik/retarget.cc ik/retarget_model.cc ik/self_collision.cc
          ik/stream_retargeter.cc
          node/retarget_node.cc
  PUBLIC_DEPS kinema::msgs kinema::runtime mujoco::mujoco Eigen3::Eigen)
# MuJoCo 3.x models converted for MuJoCo 2.2.2 (kinema_robot import): a library of its own.
add_subdirectory(robot_import)
# kinema_robot suggest: retarget.yaml and sim.yaml drafted from a humanoid's structure.
add_subdirectory(mapping_draft)
