# An outside project that uses Kinema from an installed tree (README.md):
#   cmake --install build --prefix /tmp/kinema-sdk
#   cmake -S examples/cpp -B /tmp/kinema-example -DCMAKE_PREFIX_PATH=/tmp/kinema-sdk
#   cmake --build /tmp/kinema-example
# It needs Kinema's msgs component only (and the Debian packages that one finds: cppzmq,
# msgpack-cxx, nlohmann-json, zlib), neither LibTorch nor MuJoCo.
cmake_minimum_required(VERSION 3.25)
project(kinema_examples LANGUAGES CXX)

find_package(Kinema 0.2 REQUIRED COMPONENTS msgs)

add_executable(robot_frames robot_frames.cc)
target_compile_features(robot_frames PRIVATE cxx_std_17)
target_compile_options(robot_frames PRIVATE $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra>)
target_link_libraries(robot_frames PRIVATE kinema::msgs)
