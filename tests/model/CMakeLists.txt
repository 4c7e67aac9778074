# kinema::motion: the 272-dim codec, the SMPL body and motion files.
foreach(test IN ITEMS amass_test bvh_test codec_bad_input_test decoder_alloc_test motion_codec_test
                      normalizer_test npy_test npz_test resample_test rotation_test smpl_body_test
                      smpl_frame_conversion_test)
  kinema_test(model/motion/${test} LIBS kinema::motion LABELS unit)
endforeach()

# kinema::model: config, checkpoints, text encoders, samplers, kernels and the LibTorch networks
# (the parity tests read the published implementation's outputs in ../shared/fixtures).
kinema_test(model/model_config_test LIBS kinema::model LABELS unit)
kinema_test(model/motion_generator_test LIBS kinema::model kinema::dataset LABELS model)
kinema_test(model/checkpoint/weights_test LIBS kinema::model LABELS unit)
kinema_test(model/checkpoint/pickle_test LIBS kinema::model LABELS unit)
kinema_test(model/text/text_encoder_test LIBS kinema::model LABELS unit)
kinema_test(model/text/hashing_text_encoder_test LIBS kinema::model LABELS unit)
kinema_test(model/text/synonym_lexicon_test LIBS kinema::model LABELS unit)
# Sentence-T5 against the reference implementation's outputs (ST5_FIXTURES, default
# ../shared/fixtures/sentence_t5).
kinema_test(model/text/sentence_t5_parity_test LIBS kinema::model nlohmann_json::nlohmann_json
            LABELS unit)
kinema_test(model/text/sentence_t5_folder_test LIBS kinema::model nlohmann_json::nlohmann_json
            LABELS unit)
kinema_test(model/reading/prompt_reader_test LIBS kinema::prompt_reader kinema::dataset LABELS unit)
kinema_test(model/kernels/packed_linear_test LIBS kinema::model LABELS unit)
kinema_test(model/sampling/latent_sampler_test LIBS kinema::model LABELS unit)
kinema_test(model/sampling/few_step_sampler_test LIBS kinema::model LABELS unit)
kinema_test(model/sampling/sampling_presets_test LIBS kinema::model nlohmann_json::nlohmann_json
            LABELS unit)
foreach(test IN ITEMS sampling/ddpm_parity_test sampling/sampling_parity_test
                      torch/tae_parity_test torch/transformer_parity_test torch/head_parity_test
                      torch/streaming_equivalence_test torch/motion_stream_test
                      torch/allocation_test)
  kinema_test(model/${test} LIBS kinema::model nlohmann_json::nlohmann_json LABELS model)
endforeach()
kinema_test(model/torch/torch_runtime_test LIBS kinema::model LABELS model)
kinema_test(model/torch/blas_info_test LIBS kinema::model LABELS model)

# kinema::dataset: the procedural data set.
foreach(test IN ITEMS portable_random_test clip_test captions_test motion_quality_test
                      stick_figure_test default_draws_test layered_clip_test
                      stated_amounts_test)
  kinema_test(model/dataset/${test} LIBS kinema::dataset LABELS unit)
endforeach()
kinema_test(model/dataset/dataset_writer_test LIBS kinema::dataset nlohmann_json::nlohmann_json
            LABELS unit)

# kinema::training: real LibTorch steps on a small generated data set.
kinema_test(model/training/tae_training_test LIBS kinema::training kinema::dataset LABELS model)
kinema_test(model/training/ar_training_test LIBS kinema::training kinema::dataset LABELS model)
kinema_test(model/training/training_window_test LIBS kinema::training LABELS unit)
kinema_test(model/training/real_clip_variants_test LIBS kinema::training LABELS model)

# kinema::evaluation: the evaluation and the quality guard.
kinema_test(model/evaluation/evaluation_test LIBS kinema::evaluation nlohmann_json::nlohmann_json
            LABELS model)
kinema_test(model/evaluation/quality_guard_test LIBS kinema::evaluation LABELS model)
kinema_test(model/evaluation/prompt_set_test LIBS kinema::evaluation LABELS unit)
kinema_test(model/evaluation/prompt_probes_test LIBS kinema::evaluation LABELS unit)
kinema_test(model/evaluation/demo_evaluation_test LIBS kinema::evaluation
            nlohmann_json::nlohmann_json LABELS model)
kinema_test(model/evaluation/heldout_evaluation_test LIBS kinema::evaluation
            nlohmann_json::nlohmann_json LABELS model)

# kinema::generation: the service in-process, and kinema_generation over real sockets.
kinema_test(model/generation/round_costs_test LIBS kinema::generation LABELS unit)
kinema_test(model/generation/generation_service_test LIBS kinema::generation LABELS model)
kinema_test(model/generation/generation_node_test LIBS kinema::generation LABELS integration
            BINS kinema_generation)
