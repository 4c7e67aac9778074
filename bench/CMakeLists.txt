# Benchmarks are opt-in: `cmake --build build --target bench` builds them all. Each writes JSON
# with --benchmark_format=json (medians via --benchmark_repetitions=N
# --benchmark_report_aggregates_only=true).
find_package(benchmark 1.7 REQUIRED)
add_custom_target(bench)

# kinema_bench(<name> LIBS ...): bench/<name>.cc -> an executable excluded from `all`.
function(kinema_bench name)
  cmake_parse_arguments(ARG "" "" "LIBS" ${ARGN})
  add_executable(${name} EXCLUDE_FROM_ALL ${name}.cc)
  target_link_libraries(${name} PRIVATE kinema_build_flags ${ARG_LIBS} benchmark::benchmark)
  add_dependencies(bench ${name})
endfunction()

kinema_bench(torch_linear_bench LIBS kinema::model)
kinema_bench(codec_bench LIBS kinema::model)
kinema_bench(msgs_bench LIBS kinema::msgs)

# transport_latency: a plain program rather than a Google Benchmark loop, since each of its
# measurements is a whole multi-second run of two threads. Writes JSON itself.
add_executable(transport_latency EXCLUDE_FROM_ALL transport_latency.cc sample_messages.h)
target_link_libraries(transport_latency PRIVATE kinema_build_flags kinema::msgs
                                                nlohmann_json::nlohmann_json)
add_dependencies(bench transport_latency)

# --- MotionStreamer inference (issue 5) ---
# End to end at the published sizes with random weights; prints JSON (see the file comment).
kinema_bench(motionstreamer_bench LIBS kinema::model CLI11::CLI11 nlohmann_json::nlohmann_json)
target_compile_definitions(motionstreamer_bench PRIVATE KINEMA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# --- Generation node (issue 8) ---
# Commands to frames in-process: first-frame latency, throughput at 1/4/8 streams, real-time soak.
kinema_bench(generation_bench LIBS kinema::model CLI11::CLI11 nlohmann_json::nlohmann_json)
target_compile_definitions(generation_bench PRIVATE KINEMA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
kinema_bench(retarget_bench LIBS kinema::retarget kinema::model)
# retarget_bench: frames/s per robot on the real clip (from ../shared/, like the tests).
if(NOT DEFINED KINEMA_SHARED_DIR)
  set(KINEMA_SHARED_DIR "${PROJECT_SOURCE_DIR}/../shared")
endif()
target_compile_definitions(retarget_bench PRIVATE KINEMA_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                  KINEMA_SHARED_DIR="${KINEMA_SHARED_DIR}")
# The sim benchmark uses the shared G1 and the tests' G1 motions (tests/sim/g1_motions.h).
set(KINEMA_SHARED_DIR "${PROJECT_SOURCE_DIR}/../shared" CACHE PATH
    "The shared/ folder with real data, fixtures and robots used by tests")
kinema_bench(sim_bench LIBS kinema::sim)
target_compile_definitions(sim_bench PRIVATE KINEMA_SHARED_DIR="${KINEMA_SHARED_DIR}"
                                             KINEMA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# --- The whole pipeline (issue 11) ---
# kinema_launch with launch/pipeline.yaml, driven like a user: prompt -> first robot frame
# applied in the sim, and a 30 fps soak. A plain program (each measurement is minutes of real
# time); writes JSON itself.
add_executable(pipeline_bench EXCLUDE_FROM_ALL pipeline_bench.cc)
target_link_libraries(pipeline_bench PRIVATE kinema_build_flags kinema::msgs CLI11::CLI11
                                             nlohmann_json::nlohmann_json)
target_compile_definitions(pipeline_bench PRIVATE KINEMA_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                  KINEMA_NODES_DIR="${PROJECT_BINARY_DIR}/nodes")
add_dependencies(pipeline_bench kinema_launch kinema_generation kinema_retarget kinema_sim)
add_dependencies(bench pipeline_bench)

# --- Fast sampling (issue 12) ---
# PackedLinear vs LibTorch/OpenBLAS at the head's 1792x1792 and the modulation GEMM; memory GB/s.
kinema_bench(packed_linear_bench LIBS kinema::model)
# Exact mode and every sampling preset at the published sizes: ms per latent, real-time factor,
# GB/s of weights against the machine's bandwidth (1 and 2 threads, 1 and 4 streams).
kinema_bench(fast_sampling_bench LIBS kinema::model CLI11::CLI11 nlohmann_json::nlohmann_json)
target_compile_definitions(fast_sampling_bench PRIVATE KINEMA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
