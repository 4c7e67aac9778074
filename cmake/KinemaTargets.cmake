# Helpers that keep every target's CMake to one line each.
include(GNUInstallDirs)

# kinema_library(<name> SOURCES ... [PUBLIC_DEPS ...] [PRIVATE_DEPS ...])
# One library of one concern, in the calling folder (and its sub-folders), with the alias
# kinema::<name> and the file libkinema_<name>.a. Headers are included from the project root as
# "<folder>/<file>.h"; installed under include/kinema/, the same includes work in an outside
# project (cmake/KinemaConfig.cmake.in). Every library is recorded with its folder and its
# kinema:: dependencies, which the dependency check (tests/check_dependencies.py) compares with
# what its files include.
function(kinema_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(${name} ${ARG_SOURCES})
  add_library(kinema::${name} ALIAS ${name})
  set_target_properties(${name} PROPERTIES OUTPUT_NAME kinema_${name} EXPORT_NAME ${name}
                                           POSITION_INDEPENDENT_CODE ON)
  target_include_directories(${name} PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
                                            $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/kinema>)
  target_compile_features(${name} PUBLIC cxx_std_17)
  target_link_libraries(${name} PUBLIC ${ARG_PUBLIC_DEPS}
                        PRIVATE $<BUILD_INTERFACE:kinema_build_flags> ${ARG_PRIVATE_DEPS})
  install(TARGETS ${name} EXPORT kinema_${name} ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(EXPORT kinema_${name} NAMESPACE kinema:: FILE Kinema_${name}.cmake
          DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/Kinema)

  file(RELATIVE_PATH folder ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR})
  set(deps "")
  foreach(dep IN LISTS ARG_PUBLIC_DEPS ARG_PRIVATE_DEPS)
    if(dep MATCHES "^kinema::(.+)$")
      list(APPEND deps ${CMAKE_MATCH_1})
    endif()
  endforeach()
  list(JOIN deps "," deps)
  set_property(GLOBAL APPEND PROPERTY KINEMA_LIBRARIES "${name} ${folder} ${deps}")
endfunction()

# kinema_write_library_list(<file>): every kinema_library of the build, one line each:
# "<name> <folder> <dep>,<dep>,...", for the dependency check.
function(kinema_write_library_list file)
  get_property(libraries GLOBAL PROPERTY KINEMA_LIBRARIES)
  list(JOIN libraries "\n" text)
  file(WRITE ${file} "${text}\n")
endfunction()

# kinema_executable(<name> SOURCES ... DEPS ...): a program of nodes/ (run from the build tree:
# its default configs are the source tree's assets/).
function(kinema_executable name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_compile_features(${name} PRIVATE cxx_std_17)
  target_link_libraries(${name} PRIVATE kinema_build_flags ${ARG_DEPS})
endfunction()
