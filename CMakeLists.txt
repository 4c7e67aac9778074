# Kinema: text to humanoid robot motion, streamed. See README.md.
cmake_minimum_required(VERSION 3.25)  # Debian 12's cmake
project(kinema VERSION 0.2.0 LANGUAGES C CXX)

set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

include(cmake/KinemaOptions.cmake)
include(cmake/KinemaDependencies.cmake)
include(cmake/KinemaTargets.cmake)

# Libraries, in dependency order (README.md, "Layout"): msgs <- runtime <- model, retarget <- sim.
add_subdirectory(msgs)

# The fuzz build (clang, instrumented) is msgs and its decoders' fuzz targets only.
if(KINEMA_BUILD_FUZZERS)
  enable_testing()
  add_subdirectory(tests/fuzz)
  return()
endif()

add_subdirectory(model)
add_subdirectory(retarget)
add_subdirectory(sim)
add_subdirectory(web)
add_subdirectory(nodes)
kinema_write_library_list(${PROJECT_BINARY_DIR}/kinema_libraries.txt)
include(cmake/KinemaInstall.cmake)

if(KINEMA_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(KINEMA_BUILD_BENCH)
  add_subdirectory(bench)
endif()
