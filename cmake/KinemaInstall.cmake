# The SDK: `cmake --install build --prefix DIR` installs every library (lib/libkinema_*.a), the
# headers (include/kinema/<folder>/..., included as "msgs/transport.h" as inside the project)
# and the CMake package (lib/cmake/Kinema), so that an outside project can write
#   find_package(Kinema 0.2 REQUIRED COMPONENTS msgs)
#   target_link_libraries(app PRIVATE kinema::msgs)
# (examples/cpp). Each component finds the Debian packages it needs and the components it
# depends on; without COMPONENTS every library is imported.
include(CMakePackageConfigHelpers)

install(DIRECTORY msgs model retarget sim DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/kinema
        FILES_MATCHING PATTERN "*.h")

# Each component's kinema:: dependencies, from the libraries' own declarations.
get_property(_kinema_libraries GLOBAL PROPERTY KINEMA_LIBRARIES)
set(KINEMA_COMPONENT_LIST "")
set(KINEMA_COMPONENT_DEPS "")
foreach(_entry IN LISTS _kinema_libraries)
  string(REPLACE " " ";" _fields "${_entry}")
  list(GET _fields 0 _name)
  list(LENGTH _fields _count)
  set(_deps "")
  if(_count GREATER 2)
    list(GET _fields 2 _deps)
    string(REPLACE "," " " _deps "${_deps}")
  endif()
  string(APPEND KINEMA_COMPONENT_LIST " ${_name}")
  string(APPEND KINEMA_COMPONENT_DEPS "set(_kinema_deps_${_name} ${_deps})\n")
endforeach()

configure_package_config_file(cmake/KinemaConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/KinemaConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/Kinema)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/KinemaConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/KinemaConfig.cmake
              ${PROJECT_BINARY_DIR}/KinemaConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/Kinema)
