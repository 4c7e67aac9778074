# The procedural, captioned motion data set the default model trains on: motion families, gait
# and leg IK, captions, clip assembly, the data-set writer, quality and realism measures and a
# stick-figure renderer (plain C++ with Eigen).
kinema_library(dataset
  SOURCES arm_layer.cc body_plan.cc captions.cc clip.cc clip_sampler.cc dataset_options.cc
          dataset_writer.cc families.cc jump.cc locomotion.cc motion_quality.cc portable_random.cc
          realism_report.cc segments.cc stick_figure.cc upper_body.cc
  PUBLIC_DEPS kinema::motion CLI11::CLI11
  PRIVATE_DEPS kinema::prompt_reader PNG::PNG nlohmann_json::nlohmann_json)
