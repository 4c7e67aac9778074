# Robot frames to a verdict and pictures: MuJoCo playback, the kinematic, dynamic and physics
# checks (checks/), pictures (render/: headless EGL, plots, video), reports (report/) and the
# sim node (node/). Reuses retarget's MuJoCo model loading; never depends on the model.
kinema_library(sim
  SOURCES dependency_check.cc frame_input.cc motion_file.cc series.cc sim_robot.cc
          sim_settings.cc validation.cc
          checks/dynamics_checker.cc checks/kinematic_checker.cc checks/physics_tracker.cc
          node/sim_node.cc node/stream_player.cc
          render/egl_context.cc render/font.cc render/image.cc render/plot.cc
          render/renderer.cc render/video_writer.cc
          report/report.cc report/report_writer.cc
  PUBLIC_DEPS kinema::msgs kinema::runtime kinema::retarget mujoco::mujoco
  PRIVATE_DEPS PNG::PNG OpenGL::EGL OpenGL::OpenGL nlohmann_json::nlohmann_json
               Threads::Threads)
