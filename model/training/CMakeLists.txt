# The trainers of the project's own model (LibTorch): the Causal TAE, latent extraction, the AR
# model, the decoder tuning, their data reader, resumable checkpoints and kinema_train's options,
# and the text encoder's synonym lexicon from a data set's captions.
kinema_library(training
  SOURCES ar_training.cc caption_lexicon.cc checkpoint.cc initial_weights.cc progress.cc
          real_clip_variants.cc tae_training.cc train_options.cc trainable_ar.cc training_data.cc
  PUBLIC_DEPS kinema::model
  PRIVATE_DEPS ${TORCH_LIBRARIES} OpenMP::OpenMP_CXX nlohmann_json::nlohmann_json)
