# Benchmarks are opt-in: `cmake --build build --target bench` builds them all. Each writes JSON
# (the Google Benchmark ones with --benchmark_format=json; medians via
# --benchmark_repetitions=N --benchmark_report_aggregates_only=true). README.md lists them.
find_package(benchmark 1.7 REQUIRED)
add_custom_target(bench)
if(NOT DEFINED KINEMA_SHARED_DIR)
  set(KINEMA_SHARED_DIR "${PROJECT_SOURCE_DIR}/../shared" CACHE PATH
      "The shared/ folder with real data, fixtures and robots used by tests")
endif()

# kinema_bench(<name> LIBS ... [PROGRAM]): bench/<name>.cc -> an executable excluded from `all`,
# built by `bench`. PROGRAM: a plain program writing JSON itself (each of its measurements is a
# whole multi-second run), not a Google Benchmark loop.
function(kinema_bench name)
  cmake_parse_arguments(ARG "PROGRAM" "" "LIBS" ${ARGN})
  add_executable(${name} EXCLUDE_FROM_ALL ${name}.cc)
  target_link_libraries(${name} PRIVATE kinema_build_flags ${ARG_LIBS})
  if(NOT ARG_PROGRAM)
    target_link_libraries(${name} PRIVATE benchmark::benchmark)
  endif()
  target_compile_definitions(${name} PRIVATE KINEMA_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                             KINEMA_SHARED_DIR="${KINEMA_SHARED_DIR}")
  add_dependencies(bench ${name})
endfunction()

# Messages and transport.
kinema_bench(msgs_bench LIBS kinema::msgs)
kinema_bench(transport_latency PROGRAM LIBS kinema::runtime)
# The codec and MotionStreamer inference (at the published sizes with random weights).
kinema_bench(codec_bench LIBS kinema::motion)
kinema_bench(torch_linear_bench LIBS kinema::model)
kinema_bench(packed_linear_bench LIBS kinema::model)
kinema_bench(motionstreamer_bench PROGRAM LIBS kinema::model)
kinema_bench(fast_sampling_bench PROGRAM LIBS kinema::model)
# The sentence-T5 text encoder at sentence-t5-xxl's size: load, memory, prompt encoding.
kinema_bench(sentence_t5_bench PROGRAM LIBS kinema::model CLI11::CLI11 nlohmann_json::nlohmann_json)
# ... and in the generation node: underruns of a stream while other prompts are encoded.
kinema_bench(prompt_encoding_bench PROGRAM LIBS kinema::model kinema::runtime CLI11::CLI11
             nlohmann_json::nlohmann_json)
target_compile_definitions(prompt_encoding_bench PRIVATE
                           KINEMA_GENERATION_BIN="$<TARGET_FILE:kinema_generation>")
add_dependencies(prompt_encoding_bench kinema_generation)
# Commands to frames in-process: first-frame latency, throughput at 1/4/8 streams, soak.
kinema_bench(generation_bench PROGRAM LIBS kinema::generation)
# The service's resident memory before, at the peak of and after N streams (JSON).
kinema_bench(generation_memory PROGRAM LIBS kinema::generation)
# Retargeting (frames/s per robot on the real clip) and validation.
kinema_bench(retarget_bench LIBS kinema::retarget kinema::motion)
kinema_bench(sim_bench LIBS kinema::sim)
# The whole pipeline under kinema_launch: prompt -> first robot frame applied in the sim, soak.
kinema_bench(pipeline_bench PROGRAM LIBS kinema::runtime)
target_compile_definitions(pipeline_bench PRIVATE KINEMA_NODES_DIR="${PROJECT_BINARY_DIR}/nodes")
add_dependencies(pipeline_bench kinema_launch kinema_generation kinema_retarget kinema_sim)
# The web console's bridge: robot/frame to WebSocket latency with one and ten pages.
kinema_bench(web_bench PROGRAM LIBS kinema::retarget kinema::runtime Boost::headers)
target_include_directories(web_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(web_bench PRIVATE KINEMA_WEB_BIN="$<TARGET_FILE:kinema_web>")
add_dependencies(web_bench kinema_web)
