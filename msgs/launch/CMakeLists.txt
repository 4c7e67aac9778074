# Launch files and the launcher behind kinema_launch.
kinema_library(launch
  SOURCES launch_file.cc node_process.cc run_dir_lock.cc supervisor.cc
  PUBLIC_DEPS kinema::runtime)
