# What every node and tool shares: configuration, command-line options, logging, the shutdown
# signal, the heartbeat, giving free memory back, and the dependency self-checks that kinema_doctor
# prints.
kinema_library(runtime
  SOURCES config.cc dependency_check.cc free_memory.cc heartbeat.cc logging.cc node_security.cc
          program.cc shutdown_signal.cc
  PUBLIC_DEPS kinema::msgs CLI11::CLI11 spdlog::spdlog
  PRIVATE_DEPS yaml-cpp)
target_compile_definitions(runtime PRIVATE KINEMA_YAML_CPP_VERSION="${yaml-cpp_VERSION}")
