find_package(GTest 1.12 REQUIRED)
include(GoogleTest)

# Real data and reference outputs live beside the repository, never inside it.
set(KINEMA_SHARED_DIR "${PROJECT_SOURCE_DIR}/../shared" CACHE PATH
    "The shared/ folder with real data, fixtures and robots used by tests")

# kinema_test(<folder>/<name> LIBS ... LABELS ...): builds tests/<folder>/<name>.cc into the binary
# <folder>_<name> and registers each of its GoogleTest cases with ctest under the given labels
# (unit: pure code, fast; integration: sockets, processes, files; model: LibTorch).
function(kinema_test path)
  cmake_parse_arguments(ARG "" "" "LIBS;LABELS" ${ARGN})
  string(REPLACE "/" "_" name ${path})
  add_executable(${name} ${path}.cc)
  target_link_libraries(${name} PRIVATE kinema_build_flags ${ARG_LIBS} GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE KINEMA_SHARED_DIR="${KINEMA_SHARED_DIR}")
  gtest_discover_tests(${name} PROPERTIES LABELS "${ARG_LABELS}" DISCOVERY_TIMEOUT 60)
endfunction()

kinema_test(msgs/dependency_check_test LIBS kinema::msgs LABELS integration)
kinema_test(msgs/msgpack_round_trip_test LIBS kinema::msgs LABELS unit)
kinema_test(msgs/smpl_skeleton_test LIBS kinema::msgs LABELS unit)
kinema_test(msgs/messages_test LIBS kinema::msgs LABELS unit)
kinema_test(msgs/transport_test LIBS kinema::msgs LABELS integration)
kinema_test(msgs/node_runtime_test LIBS kinema::msgs LABELS unit)
kinema_test(msgs/recording_test LIBS kinema::msgs LABELS unit)
kinema_test(msgs/tools_test LIBS kinema::msgs LABELS integration)
target_compile_definitions(msgs_tools_test PRIVATE KINEMA_BAG_BIN="$<TARGET_FILE:kinema_bag>"
                                                   KINEMA_TOPIC_BIN="$<TARGET_FILE:kinema_topic>")
add_dependencies(msgs_tools_test kinema_bag kinema_topic)
kinema_test(msgs/python_client_test LIBS kinema::msgs LABELS integration)
target_compile_definitions(msgs_python_client_test PRIVATE KINEMA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# The decoders' fuzz seed corpus is current (the fuzz build adds tests/fuzz on its own).
add_subdirectory(fuzz)
kinema_test(model/npy_test LIBS kinema::model LABELS unit)
kinema_test(model/torch_runtime_test LIBS kinema::model LABELS model)
kinema_test(model/blas_info_test LIBS kinema::model LABELS model)
kinema_test(retarget/mujoco_model_test LIBS kinema::retarget LABELS unit)
kinema_test(retarget/eigen_solve_test LIBS kinema::retarget LABELS unit)
kinema_test(retarget/robot_model_test LIBS kinema::retarget LABELS unit)
kinema_test(sim/dependency_check_test LIBS kinema::sim LABELS unit)

# --- 272-dim codec (issue 4) ---
kinema_test(model/rotation_test LIBS kinema::model LABELS unit)
kinema_test(model/smpl_body_test LIBS kinema::model LABELS unit)
kinema_test(model/motion_codec_test LIBS kinema::model LABELS unit)
kinema_test(model/codec_bad_input_test LIBS kinema::model LABELS unit)
kinema_test(model/normalizer_test LIBS kinema::model LABELS unit)
kinema_test(model/resample_test LIBS kinema::model LABELS unit)
kinema_test(model/npz_test LIBS kinema::model LABELS unit)
kinema_test(model/amass_test LIBS kinema::model LABELS unit)
kinema_test(model/bvh_test LIBS kinema::model LABELS unit)
kinema_test(model/decoder_alloc_test LIBS kinema::model LABELS unit)
# kinema_convert end to end on the real files, and a bad input giving a message and exit status 1.
add_test(NAME convert_bvh COMMAND kinema_convert bvh ${KINEMA_SHARED_DIR}/data/clip_000000_272.npy
         ${CMAKE_CURRENT_BINARY_DIR}/convert_clip.bvh --fps-in 60 --fps-out 30)
add_test(NAME convert_amass COMMAND kinema_convert amass
         ${KINEMA_SHARED_DIR}/data/amass_sample_smplh.npz ${CMAKE_CURRENT_BINARY_DIR}/convert_272.npy)
add_test(NAME convert_rejects_bad_input COMMAND sh -c
         "out=$(\"$0\" bvh \"$1\" /dev/null 2>&1); rc=$?; echo \"$out\"; [ $rc -eq 1 ] && echo \"$out\" | grep -q 'kinema_convert: error: .*not a .npy file'"
         $<TARGET_FILE:kinema_convert> ${KINEMA_SHARED_DIR}/data/amass_sample_smplh.npz)
set_tests_properties(convert_bvh convert_amass convert_rejects_bad_input PROPERTIES LABELS integration)
# --- MotionStreamer inference (issue 5) ---
kinema_test(model/weights_test LIBS kinema::model LABELS unit)
kinema_test(model/pickle_test LIBS kinema::model LABELS unit)
kinema_test(model/model_config_test LIBS kinema::model LABELS unit)
target_compile_definitions(model_model_config_test PRIVATE KINEMA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
kinema_test(model/ddpm_parity_test LIBS kinema::model nlohmann_json::nlohmann_json LABELS model)
kinema_test(model/tae_parity_test LIBS kinema::model nlohmann_json::nlohmann_json LABELS model)
kinema_test(model/transformer_parity_test LIBS kinema::model nlohmann_json::nlohmann_json LABELS model)
kinema_test(model/head_parity_test LIBS kinema::model nlohmann_json::nlohmann_json LABELS model)
kinema_test(model/sampling_parity_test LIBS kinema::model nlohmann_json::nlohmann_json LABELS model)
kinema_test(model/streaming_equivalence_test LIBS kinema::model nlohmann_json::nlohmann_json LABELS model)
kinema_test(model/motion_stream_test LIBS kinema::model nlohmann_json::nlohmann_json LABELS model)
kinema_test(model/motion_generator_test LIBS kinema::model LABELS model)
kinema_test(model/latent_sampler_test LIBS kinema::model LABELS unit)
kinema_test(model/few_step_sampler_test LIBS kinema::model LABELS unit)
kinema_test(model/allocation_test LIBS kinema::model nlohmann_json::nlohmann_json LABELS model)
kinema_test(model/text_encoder_test LIBS kinema::model LABELS unit)
kinema_test(model/hashing_text_encoder_test LIBS kinema::model LABELS unit)
kinema_test(model/synonym_lexicon_test LIBS kinema::model LABELS unit)
# Training (issue 7): real LibTorch steps on a small generated data set.
kinema_test(model/tae_training_test LIBS kinema::model LABELS model)
kinema_test(model/ar_training_test LIBS kinema::model LABELS model)
kinema_test(model/training_window_test LIBS kinema::model LABELS unit)
kinema_test(model/real_clip_variants_test LIBS kinema::model LABELS model)
kinema_test(model/evaluation_test LIBS kinema::model nlohmann_json::nlohmann_json LABELS model)
# --- Fast sampling (issue 12) ---
kinema_test(model/packed_linear_test LIBS kinema::model LABELS unit)
kinema_test(model/sampling_presets_test LIBS kinema::model nlohmann_json::nlohmann_json LABELS unit)
target_compile_definitions(model_sampling_presets_test PRIVATE KINEMA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
kinema_test(model/quality_guard_test LIBS kinema::model LABELS model)
target_compile_definitions(model_quality_guard_test PRIVATE KINEMA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# kinema_generation --preset: an offered preset loads (sampler, steps and weights as it says);
# an unknown one and one the quality guard failed exit 1 naming it and the offered ones.
add_test(NAME generation_preset_offered COMMAND sh -c
         "out=$(\"$0\" --preset ddpm25-bf16 --check-model 2>&1); echo \"$out\"; echo \"$out\" | grep -q 'sampler ddpm, 25 steps' && echo \"$out\" | grep -q 'weights: transformer bfloat16, head bfloat16, head modulation bfloat16'"
         $<TARGET_FILE:kinema_generation>)
add_test(NAME generation_preset_rejected COMMAND sh -c
         "a=$(\"$0\" --preset turbo --check-model 2>&1); ra=$?; b=$(\"$0\" --preset dpm10 --check-model 2>&1); rb=$?; echo \"$a\"; echo \"$b\"; [ $ra -eq 1 ] && [ $rb -eq 1 ] && echo \"$a\" | grep -q \"'turbo' is unknown; offered: exact\" && echo \"$b\" | grep -q \"'dpm10' is not offered: it did not pass the quality guard\""
         $<TARGET_FILE:kinema_generation>)
set_tests_properties(generation_preset_offered generation_preset_rejected PROPERTIES LABELS model)

# --- procedural data set (issue 6) ---
kinema_test(model/portable_random_test LIBS kinema::model LABELS unit)
kinema_test(model/motion_synthesis_test LIBS kinema::model LABELS unit)
kinema_test(model/motion_captions_test LIBS kinema::model LABELS unit)
kinema_test(model/motion_quality_test LIBS kinema::model LABELS unit)
kinema_test(model/dataset_writer_test LIBS kinema::model nlohmann_json::nlohmann_json LABELS unit)
kinema_test(model/stick_figure_test LIBS kinema::model LABELS unit)
# kinema_dataset end to end: a small data set, its stats, and a bad family name (status 1).
add_test(NAME dataset_generate COMMAND sh -c
         "rm -rf \"$1\" && \"$0\" generate \"$1\" --count 40 --seed 5 && \"$0\" stats \"$1\" | grep -q 'clips 40'"
         $<TARGET_FILE:kinema_dataset> ${CMAKE_CURRENT_BINARY_DIR}/dataset_cli)
add_test(NAME dataset_rejects_bad_family COMMAND sh -c
         "out=$(\"$0\" generate /tmp/kinema_dataset_unused --count 2 --families walk,fly 2>&1); rc=$?; echo \"$out\"; [ $rc -eq 1 ] && echo \"$out\" | grep -q \"unknown motion family 'walk'\""
         $<TARGET_FILE:kinema_dataset>)
# The command is deterministic: two runs with one seed (1 and 2 threads) give identical trees,
# and a run with another seed does not.
add_test(NAME dataset_generate_is_deterministic COMMAND sh -c
         "rm -rf \"$1\" && mkdir -p \"$1\" && \"$0\" generate \"$1/a\" -n 30 -s 9 -j 1 && \"$0\" generate \"$1/b\" -n 30 -s 9 -j 2 && \"$0\" generate \"$1/c\" -n 30 -s 10 && diff -r \"$1/a\" \"$1/b\" && ! diff -rq \"$1/a\" \"$1/c\" >/dev/null"
         $<TARGET_FILE:kinema_dataset> ${CMAKE_CURRENT_BINARY_DIR}/dataset_determinism)
# A bad command line exits 2 naming the option; a non-empty folder that is no data set exits 1.
add_test(NAME dataset_rejects_bad_arguments COMMAND sh -c
         "out=$(\"$0\" generate /tmp/kinema_dataset_unused --count 0 2>&1); [ $? -eq 2 ] && echo \"$out\" | grep -q -- '--count' && out=$(\"$0\" generate /tmp/kinema_dataset_unused --max-seconds 30 2>&1); [ $? -eq 2 ] && echo \"$out\" | grep -q -- '--max-seconds' && rm -rf \"$1\" && mkdir -p \"$1\" && touch \"$1/keep\" && out=$(\"$0\" generate \"$1\" --count 2 2>&1); [ $? -eq 1 ] && echo \"$out\" | grep -q 'holds no data set' && [ ! -e \"$1/motions\" ]"
         $<TARGET_FILE:kinema_dataset> ${CMAKE_CURRENT_BINARY_DIR}/dataset_foreign)
# A family weight must be NAME=FACTOR with FACTOR > 0 (status 2, naming the option) and name a
# family of the registry (status 1, naming it).
add_test(NAME dataset_rejects_bad_family_weight COMMAND sh -c
         "out=$(\"$0\" generate /tmp/kinema_dataset_unused --count 2 --family-weight spin=0 2>&1); [ $? -eq 2 ] && echo \"$out\" | grep -q -- '--family-weight' && out=$(\"$0\" generate /tmp/kinema_dataset_unused --count 2 --family-weight spin 2>&1); [ $? -eq 2 ] && echo \"$out\" | grep -q 'NAME=FACTOR' && out=$(\"$0\" generate /tmp/kinema_dataset_unused --count 2 --family-weight moonwalk=2 2>&1); [ $? -eq 1 ] && echo \"$out\" | grep -q \"unknown motion family 'moonwalk'\""
         $<TARGET_FILE:kinema_dataset>)
set_tests_properties(dataset_generate dataset_rejects_bad_family dataset_generate_is_deterministic
                     dataset_rejects_bad_arguments dataset_rejects_bad_family_weight
                     PROPERTIES LABELS integration)

# The whole tree is clang-formatted (the committed .clang-format).
add_test(NAME format COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_format.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(format PROPERTIES LABELS lint)

# The doctor runs end to end and finds every dependency working.
add_test(NAME doctor COMMAND kinema_doctor --threads 2)
set_tests_properties(doctor PROPERTIES LABELS integration)

# --- Generation node (issue 8) ---
kinema_test(model/generation_service_test LIBS kinema::model LABELS model)
kinema_test(model/generation_node_test LIBS kinema::model LABELS integration)
target_compile_definitions(model_generation_node_test PRIVATE
                           KINEMA_GENERATION_BIN="$<TARGET_FILE:kinema_generation>")
add_dependencies(model_generation_node_test kinema_generation)
# --- retarget node (issue 9) ---
set(KINEMA_RETARGET_TESTDATA "${CMAKE_CURRENT_SOURCE_DIR}/testdata")
kinema_test(msgs/config_lists_test LIBS kinema::msgs LABELS unit)
kinema_test(retarget/box_qp_test LIBS kinema::retarget LABELS unit)
kinema_test(retarget/kinema_humanoid_test LIBS kinema::retarget LABELS unit)
target_compile_definitions(retarget_kinema_humanoid_test PRIVATE KINEMA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# retarget_test(<name>): a retarget test that may read the real clip (decoded by the tool's
# adapter, which links the model library) and the committed configs.
function(retarget_test name)
  cmake_parse_arguments(ARG "" "" "LABELS" ${ARGN})
  kinema_test(retarget/${name} LIBS kinema::retarget kinema::model LABELS ${ARG_LABELS})
  target_compile_definitions(retarget_${name} PRIVATE KINEMA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endfunction()
retarget_test(mapping_test LABELS unit)
retarget_test(ik_test LABELS unit)
retarget_test(clip_quality_test LABELS unit)
retarget_test(foot_turn_and_swing_test LABELS unit)
retarget_test(feet_apart_test LABELS unit)
retarget_test(stream_retargeter_test LABELS unit)
retarget_test(bad_input_test LABELS unit)
retarget_test(alloc_test LABELS unit)
retarget_test(node_test LABELS integration)
target_compile_definitions(retarget_node_test PRIVATE KINEMA_RETARGET_BIN="$<TARGET_FILE:kinema_retarget>")
add_dependencies(retarget_node_test kinema_retarget)
retarget_test(retarget_node_logic_test LABELS unit)
# kinema_retarget's batch tools end to end on the real clip, and a bad file -> message, status 1.
add_test(NAME retarget_batch_csv COMMAND kinema_retarget batch
         ${KINEMA_SHARED_DIR}/data/clip_000000_272.npy ${CMAKE_CURRENT_BINARY_DIR}/retarget_clip.csv)
add_test(NAME retarget_batch_g1_npz COMMAND kinema_retarget
         --config ${PROJECT_SOURCE_DIR}/assets/robots/unitree_g1/retarget.yaml
         --robot ${KINEMA_SHARED_DIR}/robots/unitree_g1/g1_mj222.xml
         batch ${KINEMA_SHARED_DIR}/data/amass_sample_smplh.npz ${CMAKE_CURRENT_BINARY_DIR}/retarget_g1.npz)
add_test(NAME retarget_metrics_json COMMAND kinema_retarget metrics --json --mirror
         ${KINEMA_SHARED_DIR}/data/clip_000000_272.npy)
set_tests_properties(retarget_metrics_json PROPERTIES
                     PASS_REGULAR_EXPRESSION "\"joint_limit_violations\": 0,")
add_test(NAME retarget_rejects_bad_input COMMAND sh -c
         "out=$(\"$0\" batch \"$1\" /tmp/x.csv 2>&1); rc=$?; echo \"$out\"; [ $rc -eq 1 ] && echo \"$out\" | grep -q 'kinema_retarget: error: .*unknown motion format'"
         $<TARGET_FILE:kinema_retarget> ${KINEMA_SHARED_DIR}/data/clip_000000.bvh)
set_tests_properties(retarget_batch_csv retarget_batch_g1_npz retarget_metrics_json
                     retarget_rejects_bad_input PROPERTIES LABELS integration)
# sim: tests read the shared G1 and the committed G1 config (assets/robots/unitree_g1/sim.yaml);
# tests/sim/g1_motions.h builds the motions (also for bench/sim_bench and the example report).
function(kinema_sim_test path)
  cmake_parse_arguments(ARG "" "" "LABELS" ${ARGN})
  kinema_test(${path} LIBS kinema::sim LABELS ${ARG_LABELS})
  string(REPLACE "/" "_" name ${path})
  target_compile_definitions(${name} PRIVATE KINEMA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endfunction()
kinema_sim_test(sim/series_test LABELS unit)
kinema_sim_test(sim/sim_settings_test LABELS unit)
kinema_sim_test(sim/sim_robot_test LABELS unit)
kinema_sim_test(sim/frame_input_test LABELS unit)
kinema_sim_test(sim/kinematic_checker_test LABELS unit)
kinema_sim_test(sim/dynamics_checker_test LABELS unit)
kinema_sim_test(sim/balance_zmp_test LABELS unit)
target_link_libraries(sim_balance_zmp_test PRIVATE kinema::retarget kinema::model)
kinema_sim_test(sim/physics_tracker_test LABELS unit)
kinema_sim_test(sim/validation_test LABELS unit)
kinema_sim_test(sim/report_test LABELS unit)
kinema_sim_test(sim/motion_file_test LABELS unit)
# The example report's motion (docs/examples/sim_report/README.md): not a test.
add_executable(sim_example_motion sim/example_motion_main.cc)
target_link_libraries(sim_example_motion PRIVATE kinema_build_flags kinema::sim)
target_compile_definitions(sim_example_motion PRIVATE KINEMA_SHARED_DIR="${KINEMA_SHARED_DIR}"
                                                      KINEMA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# Pictures: rendering needs EGL at run time (no X), video tests need ffmpeg (launch/setup.sh).
kinema_sim_test(sim/image_test LABELS unit)
kinema_sim_test(sim/plot_test LABELS unit)
kinema_sim_test(sim/video_writer_test LABELS integration)
kinema_sim_test(sim/renderer_test LABELS integration)
kinema_sim_test(sim/report_writer_test LABELS integration)
# The node: in-process playout logic, and kinema_sim as a process over real sockets.
kinema_sim_test(sim/stream_player_test LABELS unit)
kinema_sim_test(sim/sim_node_test LABELS integration)
target_compile_definitions(sim_sim_node_test PRIVATE KINEMA_SIM_BIN="$<TARGET_FILE:kinema_sim>"
                                                 KINEMA_RETARGET_BIN="$<TARGET_FILE:kinema_retarget>")
add_dependencies(sim_sim_node_test kinema_sim kinema_retarget)
# --- launcher (issue 11): launch files in-process; kinema_launch as a process on real programs ---
kinema_test(msgs/launcher_test LIBS kinema::msgs LABELS integration)
target_compile_definitions(msgs_launcher_test PRIVATE KINEMA_LAUNCH_BIN="$<TARGET_FILE:kinema_launch>"
                                                      KINEMA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(msgs_launcher_test kinema_launch kinema_topic)
# The shipped launch file with the three real nodes (needs the node binaries, not their libraries).
kinema_test(launch/pipeline_test LIBS kinema::msgs LABELS integration)
target_compile_definitions(launch_pipeline_test PRIVATE KINEMA_LAUNCH_BIN="$<TARGET_FILE:kinema_launch>"
                                                        KINEMA_GENERATION_BIN="$<TARGET_FILE:kinema_generation>"
                                                        KINEMA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(launch_pipeline_test kinema_launch kinema_generation kinema_retarget kinema_sim)
# --- the demo (issue 11): kinema_prompt, exports from recordings, launch/run.sh ---
kinema_test(msgs/prompt_tool_test LIBS kinema::msgs LABELS integration)
target_compile_definitions(msgs_prompt_tool_test PRIVATE
                           KINEMA_PROMPT_BIN="$<TARGET_FILE:kinema_prompt>"
                           KINEMA_GENERATION_BIN="$<TARGET_FILE:kinema_generation>")
add_dependencies(msgs_prompt_tool_test kinema_prompt kinema_generation)
kinema_test(msgs/recorded_streams_test LIBS kinema::msgs LABELS unit)
kinema_test(model/convert_recording_test LIBS kinema::model kinema::retarget LABELS integration)
target_compile_definitions(model_convert_recording_test PRIVATE
                           KINEMA_CONVERT_BIN="$<TARGET_FILE:kinema_convert>"
                           KINEMA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(model_convert_recording_test kinema_convert)
# launch/run.sh from this build tree (--no-setup): all the binaries it runs.
kinema_test(launch/run_script_test LIBS kinema::model LABELS integration)
target_compile_definitions(launch_run_script_test PRIVATE
                           KINEMA_GENERATION_BIN="$<TARGET_FILE:kinema_generation>"
                           KINEMA_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           KINEMA_BUILD_DIR="${PROJECT_BINARY_DIR}")
add_dependencies(launch_run_script_test kinema_launch kinema_bag kinema_prompt kinema_convert
                 kinema_generation kinema_retarget kinema_sim)
# launch/use_published_weights.sh on a release folder made of the parity fixtures' checkpoints.
kinema_test(launch/published_weights_test LIBS kinema::model LABELS integration)
target_compile_definitions(launch_published_weights_test PRIVATE
                           KINEMA_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           KINEMA_BUILD_DIR="${PROJECT_BINARY_DIR}")
add_dependencies(launch_published_weights_test kinema_generation)
