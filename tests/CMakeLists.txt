# The test suites, one folder per library folder (tests/<folder>/... tests <folder>/...), plus
# the launch scripts (launch/), the programs of nodes/ (nodes/), the fuzz targets' corpus (fuzz/)
# and the lint checks below.
find_package(GTest 1.12 REQUIRED)
include(GoogleTest)

# Real data and reference outputs live beside the repository, never inside it.
set(KINEMA_SHARED_DIR "${PROJECT_SOURCE_DIR}/../shared" CACHE PATH
    "The shared/ folder with real data, fixtures and robots used by tests")

# kinema_test(<folder>/<name> LIBS ... LABELS ... [BINS program ...]): builds tests/<folder>/
# <name>.cc into the binary <folder>_<name> and registers each of its GoogleTest cases with ctest
# under the given labels (unit: pure code, fast; integration: sockets, processes, files; model:
# LibTorch). Every test knows KINEMA_SHARED_DIR, KINEMA_SOURCE_DIR and KINEMA_BUILD_DIR; each
# program of BINS (e.g. kinema_sim) is built first and its path is KINEMA_<NAME>_BIN (SIM).
function(kinema_test path)
  cmake_parse_arguments(ARG "" "" "LIBS;LABELS;BINS" ${ARGN})
  string(REPLACE "/" "_" name ${path})
  add_executable(${name} ${PROJECT_SOURCE_DIR}/tests/${path}.cc)
  target_link_libraries(${name} PRIVATE kinema_build_flags ${ARG_LIBS} GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE KINEMA_SHARED_DIR="${KINEMA_SHARED_DIR}"
                                             KINEMA_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                             KINEMA_BUILD_DIR="${PROJECT_BINARY_DIR}")
  foreach(bin IN LISTS ARG_BINS)
    string(REGEX REPLACE "^kinema_" "" short ${bin})
    string(TOUPPER ${short} short)
    target_compile_definitions(${name} PRIVATE KINEMA_${short}_BIN="$<TARGET_FILE:${bin}>")
    add_dependencies(${name} ${bin})
  endforeach()
  gtest_discover_tests(${name} PROPERTIES LABELS "${ARG_LABELS}" DISCOVERY_TIMEOUT 60)
endfunction()

add_subdirectory(msgs)
add_subdirectory(fuzz)
add_subdirectory(model)
add_subdirectory(retarget)
add_subdirectory(sim)
add_subdirectory(web)
add_subdirectory(nodes)
add_subdirectory(launch)
add_subdirectory(examples)
add_subdirectory(faults)

# The whole tree is clang-formatted (the committed .clang-format).
add_test(NAME format COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_format.sh ${PROJECT_SOURCE_DIR})
# Each library includes only its own headers and those of the libraries it declares.
add_test(NAME dependencies COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_dependencies.py
                                   ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}/kinema_libraries.txt)
# docs/results.md is what bench/write_results.py makes of the committed JSON.
add_test(NAME results COMMAND python3 ${PROJECT_SOURCE_DIR}/bench/write_results.py --check)
set_tests_properties(format dependencies results PROPERTIES LABELS lint)
