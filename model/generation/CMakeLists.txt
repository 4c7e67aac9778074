# The generation node's library: streams, pacing and commands (GenerationService) and its
# sockets (RunGenerationNode).
kinema_library(generation
  SOURCES background_priority.cc generation_loop.cc generation_node.cc generation_service.cc node_model.cc round_costs.cc
  PUBLIC_DEPS kinema::model kinema::runtime)
