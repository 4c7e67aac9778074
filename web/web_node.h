// The web node: the console's server (web_server.h) fed by the topics (topic_bridge.h), the
// pages' commands sent on (command_forwarder.h), and its own web/status heartbeat.
//
//   generation, retarget, sim PUB ──▶ [topics thread: TopicBridge] ──▶ WebServer ◀═ws═▶ pages
//                                                                         │ commands
//   generation command endpoint ◀── [CommandForwarder thread] ◀───────────┘
//
// Threads: the caller's runs the sockets of the topics and the heartbeat; the server has its
// own, and so has the forwarder. The bridge's state is shared under one mutex (the server reads
// it when a page connects).
#pragma once

#include "msgs/runtime/node_context.h"
#include "retarget/robot_model.h"
#include "web/web_config.h"

namespace kinema::web {

// Serves until the shutdown signal; returns the exit status. Throws std::runtime_error when an
// endpoint cannot be bound or the port cannot be listened on.
int RunWebNode(const msgs::NodeContext& node, const retarget::RobotModel& robot,
               const WebConfig& config);

}  // namespace kinema::web
