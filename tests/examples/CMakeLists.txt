# The SDK from outside: this build installed with `cmake --install`, examples/cpp configured
# and built against the installed tree, and both example clients (robot_frames and
# examples/python/kinema_client.py) run against the real nodes.
kinema_test(examples/sdk_test LIBS kinema::msgs LABELS integration
            BINS kinema_launch kinema_generation kinema_retarget kinema_sim)

# `cmake --install` copies every library: building the test builds them all.
get_property(_kinema_libraries GLOBAL PROPERTY KINEMA_LIBRARIES)
foreach(_entry IN LISTS _kinema_libraries)
  string(REGEX REPLACE " .*" "" _library "${_entry}")
  add_dependencies(examples_sdk_test ${_library})
endforeach()

# The example is built with this build's compiler (and compiler launcher, e.g. ccache) by Ninja.
# A sanitizer build's libraries need the sanitizer runtime: the example links with the same
# flags (kinema_build_flags keeps them out of the installed targets).
if(CMAKE_GENERATOR STREQUAL "Ninja")
  set(_kinema_ninja "${CMAKE_MAKE_PROGRAM}")
else()
  find_program(KINEMA_NINJA_COMMAND NAMES ninja ninja-build)
  set(_kinema_ninja "${KINEMA_NINJA_COMMAND}")
endif()
get_target_property(_kinema_link_options kinema_build_flags INTERFACE_LINK_OPTIONS)
if(NOT _kinema_link_options)
  set(_kinema_link_options "")
endif()
list(JOIN _kinema_link_options " " _kinema_link_options)
set(_kinema_launcher "")
if(CMAKE_CXX_COMPILER_LAUNCHER)
  list(GET CMAKE_CXX_COMPILER_LAUNCHER 0 _kinema_launcher)  # the program, e.g. ccache
endif()
target_compile_definitions(examples_sdk_test PRIVATE
  KINEMA_CMAKE_COMMAND="${CMAKE_COMMAND}"
  KINEMA_NINJA_COMMAND="${_kinema_ninja}"
  KINEMA_CXX_COMPILER="${CMAKE_CXX_COMPILER}"
  KINEMA_CXX_COMPILER_LAUNCHER="${_kinema_launcher}"
  KINEMA_EXAMPLE_LINK_FLAGS="${_kinema_link_options}")
