// What a node's main hands to the node: the process's ZeroMQ context, the SIGINT/SIGTERM
// signal it serves until, its logger, and its incarnation (carried by everything it publishes).
// Every node runs as
//   int RunXNode(const NodeContext& node, <what it serves>, const XNodeConfig& config);
// returning the process exit status; the main owns all three and outlives the call.
#pragma once

#include <spdlog/logger.h>

#include <memory>
#include <zmq.hpp>

#include "msgs/incarnation.h"
#include "msgs/runtime/shutdown_signal.h"

namespace kinema::msgs {

struct NodeContext {
  zmq::context_t& zmq;
  ShutdownSignal& shutdown;
  std::shared_ptr<spdlog::logger> log;
  uint64_t incarnation = NewIncarnation();
};

}  // namespace kinema::msgs
