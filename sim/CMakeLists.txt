# sim reuses retarget's robot-model handling (MuJoCo loading); it never depends on model.
# Rendering: MuJoCo's renderer in a headless EGL context (GLVND's libEGL and libOpenGL).
kinema_library(sim
  SOURCES
    dependency_check.cc
    checks/dynamics_checker.cc
    checks/kinematic_checker.cc
    config/sim_settings.cc
    image/font.cc
    image/image.cc
    image/plot.cc
    image/video_writer.cc
    input/frame_input.cc
    input/motion_file.cc
    model/sim_robot.cc
    node/sim_node.cc
    node/stream_player.cc
    physics/physics_tracker.cc
    pipeline/validation.cc
    render/egl_context.cc
    render/renderer.cc
    report/report.cc
    report/report_writer.cc
    report/series.cc
  PUBLIC_DEPS kinema::msgs kinema::retarget mujoco::mujoco
  PRIVATE_DEPS PNG::PNG OpenGL::EGL OpenGL::OpenGL yaml-cpp nlohmann_json::nlohmann_json
               Threads::Threads)
