# The model library is the only one that links LibTorch. Torch headers are included only by
# the files under model/torch/ (each such file costs ~20 s to compile).
kinema_library(model
  SOURCES blas_info.cc dependency_check.cc npy.cc torch/torch_runtime.cc
  PUBLIC_DEPS kinema::msgs
  PRIVATE_DEPS ${TORCH_LIBRARIES} OpenMP::OpenMP_CXX PkgConfig::LIBZIP ${CMAKE_DL_LIBS})
# The 272-dim motion codec, the SMPL body, resampling and motion file formats (plain C++ with
# Eigen and libzip; no torch).
target_sources(model PRIVATE amass.cc bvh.cc features.cc motion_codec.cc normalizer.cc npz.cc
                             resample.cc rotation.cc smpl_body.cc)
target_link_libraries(model PUBLIC Eigen3::Eigen)

# --- MotionStreamer inference (issue 5) ---
# Plain C++ (no torch headers): weights I/O, config, schedule, noise, text encoders.
target_sources(model PRIVATE
  ddpm.cc latent_sampler.cc model_config.cc sampling_presets.cc motion_generator.cc noise.cc random_model.cc
  state_dict.cc text_encoder.cc hashing_text_encoder.cc synonym_lexicon.cc
  checkpoint/pickle.cc checkpoint/torch_zip.cc checkpoint/safetensors.cc
  checkpoint/weights_format.cc)
target_link_libraries(model PRIVATE nlohmann_json::nlohmann_json yaml-cpp kinema_wordnet)
# The generation service and node (issue 8): streams, pacing, commands, sockets.
target_sources(model PRIVATE
  motion_input.cc smpl_frame_conversion.cc generation/generation_loop.cc generation/generation_service.cc
  generation/generation_node.cc)
# The LibTorch implementation: keep this list short (each file costs ~20 s to compile).
target_sources(model PRIVATE
  torch/ar_transformer.cc torch/causal_tae.cc torch/diffusion_head.cc torch/motionstreamer.cc)
# Training (issue 7): the data set reader, checkpoints and initial weights (plain C++), and the
# trainers with the differentiable AR model (three more LibTorch files).
target_sources(model PRIVATE training/checkpoint.cc training/initial_weights.cc
                             training/progress.cc training/real_clip_variants.cc
                             training/training_data.cc)
target_sources(model PRIVATE torch/ar_training.cc torch/tae_training.cc torch/trainable_ar.cc)
# The procedural, captioned motion data set (issue 6): motion families, gait and leg IK,
# captions, clip assembly, the data-set writer, quality metrics and a stick-figure renderer
# (plain C++ with Eigen; no torch).
target_sources(model PRIVATE synthesis/actions.cc synthesis/body_plan.cc synthesis/captions.cc
                             synthesis/clip.cc synthesis/dataset_writer.cc synthesis/families.cc
                             synthesis/jump.cc synthesis/locomotion.cc
                             synthesis/portable_random.cc synthesis/quality.cc
                             synthesis/realism.cc synthesis/stick_figure.cc
                             synthesis/upper_body.cc)
target_link_libraries(model PRIVATE PNG::PNG nlohmann_json::nlohmann_json)
# The evaluation of a trained model (issue 7, kinema_evaluate): probes, runner, report (no torch).
target_sources(model PRIVATE evaluation/evaluate.cc evaluation/probes.cc evaluation/report.cc
                             evaluation/quality_guard.cc)
# Small-batch linear layers on packed float32/bfloat16/int8 weights (issue 12; no torch).
target_sources(model PRIVATE kernels/memory_bandwidth.cc kernels/packed_linear.cc
                             kernels/packed_linear_avx512.cc)
