# kinema_robot import: robot models written for MuJoCo 3.x (MuJoCo Menagerie) converted to load
# in MuJoCo 2.2.2, with a report of every change (robot_import.h). MJCF is read and written with
# tinyxml2; MuJoCo compiles the intermediate and final models. Needs nothing of kinema::retarget.
kinema_library(robot_import
  SOURCES actuator_check.cc actuator_conversion.cc actuator_params.cc assets.cc change_log.cc
          compiled_order.cc default_classes.cc fallback.cc keyframes.cc mjcf_files.cc
          mjcf_values.cc model_selection.cc mujoco_loader.cc report.cc robot_import.cc
          syntax_conversions.cc
  PUBLIC_DEPS mujoco::mujoco tinyxml2::tinyxml2)
