# Sim tests read the shared G1 and the committed G1 config (assets/robots/unitree_g1/sim.yaml);
# tests/sim/g1_motions.h builds the motions (also for bench/sim_bench and the example report).
foreach(test IN ITEMS dependency_check_test series_test sim_settings_test sim_robot_test
                      frame_input_test motion_file_test validation_test checks/kinematic_checker_test
                      checks/dynamics_checker_test checks/physics_tracker_test report/report_test
                      render/image_test render/plot_test node/stream_player_test)
  kinema_test(sim/${test} LIBS kinema::sim LABELS unit)
endforeach()
kinema_test(sim/checks/balance_zmp_test LIBS kinema::sim kinema::dataset LABELS unit)
# Pictures: rendering needs EGL at run time (no X), video tests need ffmpeg (launch/setup.sh).
foreach(test IN ITEMS render/video_writer_test render/renderer_test report/report_writer_test)
  kinema_test(sim/${test} LIBS kinema::sim LABELS integration)
endforeach()
# The shipped robots retargeted from the real motions, judged.
kinema_test(sim/retargeted_motion_test LIBS kinema::sim kinema::retarget kinema::motion
            LABELS integration)
# kinema_sim as a process over real sockets, fed by kinema_retarget.
kinema_test(sim/node/sim_node_test LIBS kinema::sim LABELS integration
            BINS kinema_sim kinema_retarget)

# The example report's motion (docs/examples/sim_report/README.md): not a test.
add_executable(sim_example_motion example_motion_main.cc)
target_link_libraries(sim_example_motion PRIVATE kinema_build_flags kinema::sim)
target_compile_definitions(sim_example_motion PRIVATE KINEMA_SHARED_DIR="${KINEMA_SHARED_DIR}"
                                                      KINEMA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
