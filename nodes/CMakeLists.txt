# Thin mains only: options, configuration, wiring, signals. Algorithms live in the libraries.

# The three nodes.
kinema_executable(kinema_generation SOURCES generation_main.cc DEPS kinema::generation)
target_compile_definitions(kinema_generation PRIVATE
  KINEMA_DEFAULT_MODEL_CONFIG="${PROJECT_SOURCE_DIR}/assets/models/default/model.yaml")
kinema_executable(kinema_retarget SOURCES retarget_main.cc DEPS kinema::retarget kinema::motion)
target_compile_definitions(kinema_retarget PRIVATE
  KINEMA_DEFAULT_RETARGET_CONFIG="${PROJECT_SOURCE_DIR}/assets/robots/kinema_humanoid/retarget.yaml")
kinema_executable(kinema_sim SOURCES sim_main.cc DEPS kinema::sim)

# Running and watching them.
kinema_executable(kinema_launch SOURCES launch_main.cc DEPS kinema::launch)
kinema_executable(kinema_topic SOURCES topic_main.cc DEPS kinema::tools kinema::runtime)
kinema_executable(kinema_bag SOURCES bag_main.cc DEPS kinema::tools kinema::runtime)
kinema_executable(kinema_prompt SOURCES prompt_main.cc DEPS kinema::tools kinema::runtime)
kinema_executable(kinema_keys SOURCES keys_main.cc DEPS kinema::runtime)
kinema_executable(kinema_convert SOURCES convert_main.cc DEPS kinema::motion kinema::retarget)
kinema_executable(kinema_doctor SOURCES doctor_main.cc
  DEPS kinema::model kinema::runtime kinema::retarget kinema::sim nlohmann_json::nlohmann_json)
target_compile_definitions(kinema_doctor PRIVATE KINEMA_VERSION="${PROJECT_VERSION}")

# The default model: its data set, its trainers, its evaluation.
kinema_executable(kinema_dataset SOURCES dataset_main.cc
  DEPS kinema::dataset kinema::model kinema::training)
kinema_executable(kinema_train SOURCES train_main.cc DEPS kinema::training)
kinema_executable(kinema_evaluate SOURCES evaluate_main.cc DEPS kinema::evaluation)
kinema_executable(kinema_quality_guard SOURCES quality_guard_main.cc DEPS kinema::evaluation)

# Robot models: kinema_robot import converts a MuJoCo 3.x robot for MuJoCo 2.2.2, suggest drafts
# its configs.
kinema_executable(kinema_robot SOURCES robot_main.cc
  DEPS kinema::robot_import kinema::mapping_draft kinema::runtime)

# The web console: the page served, the topics bridged to it, its prompts sent on.
kinema_executable(kinema_web SOURCES web_main.cc DEPS kinema::web)
add_dependencies(kinema_web web_page)
