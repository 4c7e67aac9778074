kinema_test(msgs/msgpack_round_trip_test LIBS kinema::msgs LABELS unit)
kinema_test(msgs/smpl_skeleton_test LIBS kinema::msgs LABELS unit)
kinema_test(msgs/smpl_kinematics_test LIBS kinema::msgs LABELS unit)
kinema_test(msgs/messages_test LIBS kinema::msgs LABELS unit)
kinema_test(msgs/transport_test LIBS kinema::msgs LABELS integration)
kinema_test(msgs/curve_test LIBS kinema::msgs LABELS integration)
kinema_test(msgs/recording_test LIBS kinema::msgs LABELS unit)
kinema_test(msgs/recorded_streams_test LIBS kinema::msgs LABELS unit)
kinema_test(msgs/loss_tracker_test LIBS kinema::msgs LABELS unit)
# The Python client of msgs/README.md against our transport.
kinema_test(msgs/python_client_test LIBS kinema::msgs LABELS integration)

kinema_test(msgs/runtime/dependency_check_test LIBS kinema::runtime LABELS integration)
kinema_test(msgs/runtime/runtime_test LIBS kinema::runtime LABELS unit)
kinema_test(msgs/runtime/config_lists_test LIBS kinema::runtime LABELS unit)
kinema_test(msgs/runtime/free_memory_test LIBS kinema::runtime LABELS unit)
kinema_test(msgs/runtime/node_security_test LIBS kinema::runtime LABELS unit)

# Launch files in-process; kinema_launch as a process on real programs.
kinema_test(msgs/launch/launcher_test LIBS kinema::launch LABELS integration
            BINS kinema_launch kinema_topic)

kinema_test(msgs/tools/tools_test LIBS kinema::tools kinema::runtime LABELS integration
            BINS kinema_bag kinema_topic)
kinema_test(msgs/tools/prompt_tool_test LIBS kinema::tools LABELS integration
            BINS kinema_prompt kinema_generation)
