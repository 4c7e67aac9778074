# The wire contract: message types, their msgpack schemas, topic names, recordings and the
# ZeroMQ transport. This is the library outside projects link (examples/). Beside it, libraries
# of their own: the node runtime (runtime/), the launcher (launch/), the topic and bag tools
# (tools/).
kinema_library(msgs
  SOURCES curve_keys.cc endpoint_lock.cc incarnation.cc lock_file.cc loss_tracker.cc
          message_types.cc motion_command.cc node_status.cc recorded_streams.cc recording.cc
          robot_description.cc smpl_frame.cc smpl_kinematics.cc smpl_skeleton.cc strings.cc
          text_rules.cc transport.cc wire/reader.cc wire/writer.cc zap_authenticator.cc
  PUBLIC_DEPS cppzmq msgpackc-cxx Threads::Threads nlohmann_json::nlohmann_json
  PRIVATE_DEPS ZLIB::ZLIB)
target_compile_definitions(msgs PUBLIC MSGPACK_NO_BOOST)

# The fuzz build is msgs and its decoders' fuzz targets only.
if(NOT KINEMA_BUILD_FUZZERS)
  add_subdirectory(runtime)
  add_subdirectory(launch)
  add_subdirectory(tools)
endif()
