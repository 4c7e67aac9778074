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
# kinema_robot import (retarget/robot_import/): hand-built MuJoCo 3.x models and bad input, then
# the shared Menagerie G1 and H1, and the program end to end.
foreach(test IN ITEMS robot_import/conversions_test robot_import/bad_input_test)
  kinema_test(retarget/${test} LIBS kinema::robot_import LABELS unit)
endforeach()
foreach(test IN ITEMS robot_import/import_g1_test robot_import/import_h1_test)
  kinema_test(retarget/${test} LIBS kinema::robot_import LABELS integration)
endforeach()
kinema_test(retarget/robot_import/program_test LIBS kinema::robot_import LABELS integration
            BINS kinema_robot)
# kinema_robot suggest (retarget/mapping_draft/): what it finds in kinema_humanoid, the G1 and the
# H1, that its drafts load, bad input; and the drafts' quality on the real clip against the
# hand-written configs.
foreach(test IN ITEMS mapping_draft/mapping_draft_test mapping_draft/draft_quality_test)
  kinema_test(retarget/${test} LIBS kinema::mapping_draft kinema::sim kinema::motion LABELS unit)
endforeach()
kinema_test(retarget/mapping_draft/suggest_program_test LIBS kinema::runtime LABELS integration
            BINS kinema_robot kinema_retarget)
