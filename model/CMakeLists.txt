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
          checkpoint/torch_zip.cc checkpoint/weights.cc
          kernels/memory_bandwidth.cc kernels/packed_linear.cc kernels/packed_linear_avx512.cc
          sampling/ddpm.cc sampling/latent_sampler.cc sampling/noise.cc
          sampling/sampling_method.cc sampling/sampling_presets.cc
          text/hashing_text_encoder.cc text/synonym_lexicon.cc text/text_encoder.cc
          torch/ar_transformer.cc torch/blas_info.cc torch/causal_tae.cc
          torch/diffusion_head.cc torch/motionstreamer.cc torch/torch_runtime.cc
  PUBLIC_DEPS kinema::motion kinema::runtime kinema::prompt_reader
  PRIVATE_DEPS ${TORCH_LIBRARIES} OpenMP::OpenMP_CXX PkgConfig::LIBZIP
               nlohmann_json::nlohmann_json yaml-cpp ${KINEMA_WORDNET_LIBRARY} ${CMAKE_DL_LIBS})
target_include_directories(model SYSTEM PRIVATE ${KINEMA_WORDNET_INCLUDE_DIR})

add_subdirectory(dataset)
add_subdirectory(training)
add_subdirectory(evaluation)
add_subdirectory(generation)
