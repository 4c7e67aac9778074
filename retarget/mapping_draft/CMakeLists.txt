# kinema_robot suggest: a robot's retarget.yaml and sim.yaml drafted from the structure and
# geometry of its MJCF (mapping_draft.h), checked with the retarget and sim config loaders.
kinema_library(mapping_draft
  SOURCES config_text.cc geometry.cc humanoid_structure.cc mapping_draft.cc
  PUBLIC_DEPS kinema::retarget
  PRIVATE_DEPS kinema::msgs kinema::runtime kinema::sim mujoco::mujoco Eigen3::Eigen)
