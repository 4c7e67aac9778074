kinema_library(msgs
  SOURCES
    dependency_check.cc
    message_types.cc
    motion_command.cc
    node_status.cc
    recorded_streams.cc
    recording.cc
    robot_description.cc
    runtime/config.cc
    runtime/heartbeat.cc
    runtime/logging.cc
    runtime/shutdown_signal.cc
    smpl_frame.cc
    smpl_skeleton.cc
    wire/reader.cc
    tools/bag_tools.cc
    tools/prompt_tool.cc
    tools/topic_tools.cc
    topic_stats.cc
    launch/launch_file.cc
    launch/node_process.cc
    launch/supervisor.cc
    transport.cc
    wire/writer.cc
  PUBLIC_DEPS cppzmq msgpackc-cxx Threads::Threads CLI11::CLI11 spdlog::spdlog
              nlohmann_json::nlohmann_json
  PRIVATE_DEPS yaml-cpp ZLIB::ZLIB)
target_compile_definitions(msgs PUBLIC MSGPACK_NO_BOOST)
target_compile_definitions(msgs PRIVATE KINEMA_YAML_CPP_VERSION="${yaml-cpp_VERSION}")
