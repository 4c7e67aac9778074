# The evaluation of a trained model (kinema_evaluate) and the quality guard of the sampling
# presets (kinema_quality_guard).
kinema_library(evaluation
  SOURCES demo_evaluation.cc evaluation.cc heldout_evaluation.cc heldout_report.cc
          motion_measures.cc parts.cc
          probes.cc prompt_probes.cc prompt_set.cc quality_guard.cc report.cc
  PUBLIC_DEPS kinema::model kinema::dataset
  PRIVATE_DEPS kinema::training nlohmann_json::nlohmann_json)
