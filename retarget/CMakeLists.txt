kinema_library(retarget
  SOURCES mujoco_model.cc dependency_check.cc robot_model.cc mapping.cc
          batch.cc metrics.cc node/retarget_node.cc ik/box_qp.cc ik/retarget_model.cc ik/retarget.cc
          ik/stream_retargeter.cc
  PUBLIC_DEPS kinema::msgs mujoco::mujoco Eigen3::Eigen)
