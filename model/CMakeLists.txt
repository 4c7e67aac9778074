# Everything from text to SMPL frames, one library per concern (README.md, "Layout"). Only the
# libraries here link LibTorch, and only the files under model/torch/ and the trainers include
# its headers (each such file costs ~20 s to compile).
add_subdirectory(motion)
add_subdirectory(reading)

# MotionStreamer inference: the model config, the samplers, the text encoders, checkpoint
# readers, the small-batch kernels and the LibTorch networks.
kinema_library(model
  SOURCES dependency_check.cc model_config.cc motion_generator.cc random_model.cc
          checkpoint/pickle.cc checkpoint/safetensors.cc checkpoint/state_dict.cc
          checkpoint/tensor_reader.cc checkpoint/torch_zip.cc checkpoint/weights.cc
          kernels/memory_bandwidth.cc kernels/packed_linear.cc kernels/packed_linear_avx512.cc
          sampling/ddpm.cc sampling/latent_sampler.cc sampling/noise.cc
          sampling/sampling_method.cc sampling/sampling_presets.cc
          text/hashing_text_encoder.cc text/random_sentence_t5.cc text/sentence_t5.cc text/synonym_lexicon.cc
          text/t5_encoder.cc text/t5_tokenizer.cc text/text_encoder.cc
          torch/ar_transformer.cc torch/blas_info.cc torch/causal_tae.cc
          torch/diffusion_head.cc torch/motionstreamer.cc torch/torch_runtime.cc
  PUBLIC_DEPS kinema::motion kinema::runtime kinema::prompt_reader
  PRIVATE_DEPS ${TORCH_LIBRARIES} OpenMP::OpenMP_CXX PkgConfig::LIBZIP
               nlohmann_json::nlohmann_json yaml-cpp ${KINEMA_WORDNET_LIBRARY} ${CMAKE_DL_LIBS})
target_include_directories(model SYSTEM PRIVATE ${KINEMA_WORDNET_INCLUDE_DIR})

# libsentencepiece behind a plugin that the tokenizer loads at run time, never linked into a
# program beside LibTorch (model/text/sentencepiece_plugin.h says why).
add_library(sentencepiece_plugin MODULE text/sentencepiece_plugin.cc)
set_target_properties(sentencepiece_plugin PROPERTIES
  OUTPUT_NAME kinema_sentencepiece PREFIX lib
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib/kinema
  CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_include_directories(sentencepiece_plugin PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(sentencepiece_plugin PRIVATE kinema_build_flags PkgConfig::SENTENCEPIECE)
install(TARGETS sentencepiece_plugin LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/kinema)
add_dependencies(model sentencepiece_plugin)
set_source_files_properties(text/t5_tokenizer.cc PROPERTIES COMPILE_DEFINITIONS
  "KINEMA_SENTENCEPIECE_PLUGIN_INSTALLED=\"${CMAKE_INSTALL_FULL_LIBDIR}/kinema/libkinema_sentencepiece.so\";KINEMA_SENTENCEPIECE_PLUGIN_BUILT=\"${PROJECT_BINARY_DIR}/lib/kinema/libkinema_sentencepiece.so\"")

add_subdirectory(dataset)
add_subdirectory(training)
add_subdirectory(evaluation)
add_subdirectory(generation)
