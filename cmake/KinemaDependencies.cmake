# Every third-party dependency, found in one place. All come from Debian 12 packages (installed
# by launch/setup.sh); nothing is downloaded at build time. Minimum versions are Debian 12's.

# What msgs needs.
find_package(Threads REQUIRED)
find_package(cppzmq 4.9 REQUIRED)                      # cppzmq-dev (+ libzmq3-dev)
find_package(msgpack 4.1 REQUIRED)                     # libmsgpack-cxx-dev; target msgpackc-cxx
find_package(yaml-cpp 0.7 REQUIRED)                    # libyaml-cpp-dev
find_package(CLI11 2.1 REQUIRED)                       # libcli11-dev
find_package(spdlog 1.10 REQUIRED)                     # libspdlog-dev
find_package(nlohmann_json 3.11 REQUIRED)              # nlohmann-json3-dev
find_package(ZLIB 1.2 REQUIRED)                        # zlib1g-dev: CRC-32 of recorded records

# msgpack-cxx: header-only use, without Boost-based adaptors. (Its config still requires the
# Boost headers to be installed, which libboost-dev provides.)
if(NOT TARGET msgpackc-cxx)
  message(FATAL_ERROR "msgpack-cxx was found but does not define the target msgpackc-cxx")
endif()

# The fuzz build compiles msgs only (CMakeLists.txt): it needs nothing below.
if(KINEMA_BUILD_FUZZERS)
  message(STATUS "kinema: fuzz build (msgs only), cppzmq ${cppzmq_VERSION}, msgpack ${msgpack_VERSION}")
  return()
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)            # libeigen3-dev
find_package(mujoco 2.2.2 REQUIRED)                    # libmujoco-dev (+ libqhull-dev)
# MJCF read and written as XML by kinema_robot import (retarget/robot_import/); target
# tinyxml2::tinyxml2.
# The web console's HTTP and WebSocket server: Boost.Beast (header-only, libboost-dev).
find_package(Boost 1.74 REQUIRED)
find_package(tinyxml2 9.0 REQUIRED)                    # libtinyxml2-dev
find_package(PkgConfig REQUIRED)
# libzip-dev: through pkg-config, because Debian 12's libzip CMake config fails unless the
# unrelated zipcmp, zipmerge and ziptool programs are installed too.
pkg_check_modules(LIBZIP REQUIRED IMPORTED_TARGET libzip>=1.7)
find_package(PNG 1.6 REQUIRED)                         # libpng-dev
# SentencePiece (libsentencepiece-dev), the sentence-T5 text encoder's tokeniser; it ships a
# pkg-config file and no CMake package.
pkg_check_modules(SENTENCEPIECE REQUIRED IMPORTED_TARGET sentencepiece>=0.1.97)
# WordNet's C library (wordnet-dev; its data: wordnet-base), for the text encoder's synonym
# lexicon (model/text/synonym_lexicon.h). No CMake or pkg-config file ships with it.
# model links the library file itself (an absolute path), so an installed kinema::model links it
# the same way.
find_library(KINEMA_WORDNET_LIBRARY NAMES wordnet REQUIRED)
find_path(KINEMA_WORDNET_INCLUDE_DIR wn.h REQUIRED)
# Headless rendering (sim): GLVND's libEGL and libOpenGL, never libGL/GLX (no X server).
find_package(OpenGL REQUIRED COMPONENTS OpenGL EGL)    # libegl-dev, libopengl-dev

# LibTorch (libtorch-dev, CPU, 1.13, OpenMP parallel backend). at::parallel_for is a header
# template around `#pragma omp parallel`: code of ours that calls it must be compiled with
# OpenMP, or it silently runs on one thread whatever torch::set_num_threads says.
find_package(Torch 1.13 REQUIRED)
find_package(OpenMP REQUIRED)

# MuJoCo's imported target lists /usr/include/libqhull_r, which only libqhull-dev installs;
# without it every consumer fails with a confusing "non-existent path" error.
get_target_property(_kinema_mujoco_includes mujoco::mujoco INTERFACE_INCLUDE_DIRECTORIES)
foreach(_dir IN LISTS _kinema_mujoco_includes)
  if(NOT EXISTS "${_dir}")
    message(FATAL_ERROR "MuJoCo's CMake target needs ${_dir}; install libqhull-dev (launch/setup.sh does)")
  endif()
endforeach()

message(STATUS "kinema: Torch ${Torch_VERSION}, MuJoCo ${mujoco_VERSION}, cppzmq ${cppzmq_VERSION}, "
               "msgpack ${msgpack_VERSION}, Eigen ${Eigen3_VERSION}")
