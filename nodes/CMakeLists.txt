# Thin mains only: configuration, wiring, signals. Algorithms live in the libraries.
kinema_executable(kinema_doctor
  SOURCES doctor_main.cc
  DEPS kinema::model kinema::msgs kinema::retarget kinema::sim CLI11::CLI11
       nlohmann_json::nlohmann_json)
target_compile_definitions(kinema_doctor PRIVATE KINEMA_VERSION="${PROJECT_VERSION}")
kinema_executable(kinema_topic SOURCES topic_main.cc DEPS kinema::msgs)
kinema_executable(kinema_bag SOURCES bag_main.cc DEPS kinema::msgs)
kinema_executable(kinema_prompt SOURCES prompt_main.cc DEPS kinema::msgs)
kinema_executable(kinema_convert SOURCES convert_main.cc
  DEPS kinema::model kinema::retarget CLI11::CLI11)
kinema_executable(kinema_generation SOURCES generation_main.cc DEPS kinema::model CLI11::CLI11)
target_compile_definitions(kinema_generation PRIVATE
  KINEMA_DEFAULT_MODEL_CONFIG="${PROJECT_SOURCE_DIR}/assets/models/default/model.yaml")
kinema_executable(kinema_dataset SOURCES dataset_main.cc DEPS kinema::model CLI11::CLI11)

kinema_executable(kinema_retarget SOURCES retarget_main.cc
  DEPS kinema::retarget kinema::model CLI11::CLI11)
target_compile_definitions(kinema_retarget PRIVATE
  KINEMA_DEFAULT_RETARGET_CONFIG="${PROJECT_SOURCE_DIR}/assets/robots/kinema_humanoid/retarget.yaml")
kinema_executable(kinema_sim SOURCES sim_main.cc DEPS kinema::sim kinema::msgs)
kinema_executable(kinema_train SOURCES train_main.cc DEPS kinema::model CLI11::CLI11)
kinema_executable(kinema_evaluate SOURCES evaluate_main.cc DEPS kinema::model CLI11::CLI11)
kinema_executable(kinema_quality_guard SOURCES quality_guard_main.cc DEPS kinema::model CLI11::CLI11)
kinema_executable(kinema_launch SOURCES launch_main.cc DEPS kinema::msgs)
