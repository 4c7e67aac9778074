# The command-line tools' logic: topic list/echo/hz, bag record/play/info, prompts.
kinema_library(tools
  SOURCES bag_tools.cc prompt_tool.cc topic_stats.cc topic_tools.cc
  PUBLIC_DEPS kinema::msgs)
