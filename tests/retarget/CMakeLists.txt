# Retarget tests read the real clip (decoded by kinema::motion, as kinema_retarget does), the
# committed robot configs and the test robot in tests/testdata/.
foreach(test IN ITEMS mujoco_model_test robot_model_test mapping_test kinema_humanoid_test
                      clip_quality_test bad_input_test ik/box_qp_test ik/eigen_solve_test
                      ik/ik_test ik/alloc_test ik/self_collision_test
                      node/retarget_node_logic_test)
  kinema_test(retarget/${test} LIBS kinema::retarget kinema::motion LABELS unit)
endforeach()
# On motion made by the data set's generator (tests/support/synthesized_frames.h).
foreach(test IN ITEMS ik/foot_turn_and_swing_test ik/feet_apart_test ik/stream_retargeter_test)
  kinema_test(retarget/${test} LIBS kinema::retarget kinema::dataset LABELS unit)
endforeach()
kinema_test(retarget/node/node_test LIBS kinema::retarget kinema::motion LABELS integration
            BINS kinema_retarget)
