#include "web/web_node.h"

#include <mutex>
#include <optional>

#include "msgs/runtime/heartbeat.h"
#include "msgs/transport.h"
#include "web/command_forwarder.h"
#include "web/page_messages.h"
#include "web/topic_bridge.h"
#include "web/web_server.h"

namespace kinema::web {
namespace {

using Clock = std::chrono::steady_clock;

constexpr int kMaxMessagesPerPoll = 1024;  // then broadcast, heartbeat, and come back

std::chrono::milliseconds Milliseconds(double seconds) {
  return std::chrono::milliseconds(static_cast<int64_t>(seconds * 1000.0 + 0.5));
}

}  // namespace

int RunWebNode(const msgs::NodeContext& node, const retarget::RobotModel& robot,
               const WebConfig& config) {
  const std::shared_ptr<spdlog::logger>& log = node.log;
  msgs::PublisherOptions pub_options;
  pub_options.endpoint = config.pub_endpoint;
  pub_options.allow_remote = config.allow_remote;
  msgs::Publisher publisher(node.zmq, pub_options);
  msgs::SubscriberOptions sub_options;
  sub_options.endpoints = {config.generation_endpoint, config.retarget_endpoint,
                           config.sim_endpoint};
  msgs::Subscriber subscriber(node.zmq, sub_options);

  std::mutex mutex;  // guards bridge
  TopicBridge bridge(robot, config.read_only, config.node_timeout_s);
  // Ended before the server is (its answers go to the server), after the server stopped.
  std::optional<CommandForwarder> forwarder;
  forwarder.emplace(node.zmq, config.command_endpoint, Milliseconds(config.command_timeout_s));

  WebServerOptions server_options;
  server_options.bind = config.bind;
  server_options.port = config.port;
  server_options.token = config.token;
  server_options.root = config.root;
  server_options.max_clients = config.max_clients;
  server_options.client_queue_bytes = config.client_queue_bytes;
  WebServer* server_ptr = nullptr;  // the handlers run only while the server does
  const auto on_text = [&](WebServer::SessionId session, const std::string& text) {
    PageRequest request;
    try {
      request = ParsePageRequest(text);
    } catch (const PageRequestError& e) {
      server_ptr->Send(session, Text(ErrorJson(e.id(), e.what())));
      return;
    }
    if (request.kind == PageRequest::Kind::kPing) {
      server_ptr->Send(session, Text(PongJson(request.id)));
      return;
    }
    if (config.read_only) {
      msgs::CommandReply refusal;
      refusal.stream = request.command.stream;
      refusal.reason = "this console is read-only (web.read_only): it sends no commands";
      server_ptr->Send(session, Text(ReplyJson(request.id, refusal)));
      return;
    }
    {
      std::lock_guard<std::mutex> lock(mutex);
      bridge.NotePrompt(request.command);
    }
    log->info("page {}: {} \"{}\" {}", session, msgs::CommandActionName(request.command.action),
              request.command.stream, request.command.text);
    forwarder->Submit(request.command, [&, session, id = request.id,
                                        command = request.command](const msgs::CommandReply& r) {
      if (!r.accepted) {
        std::lock_guard<std::mutex> lock(mutex);
        bridge.ForgetPrompt(command);
      }
      server_ptr->Send(session, Text(ReplyJson(id, r)));
    });
  };
  WebServer server(
      server_options,
      [&] {
        std::lock_guard<std::mutex> lock(mutex);
        return bridge.Welcome(Clock::now());
      },
      on_text, log);
  server_ptr = &server;
  server.Start();
  log->info(
      "serving http://{}:{}/ for robot {} (model {}); topics from {}, {}, {}; commands to {}{}",
      config.bind.find(':') != std::string::npos ? "[" + config.bind + "]" : config.bind,
      server.port(), robot.name(), robot.hash(), config.generation_endpoint,
      config.retarget_endpoint, config.sim_endpoint, config.command_endpoint,
      config.read_only ? " (read-only)" : "");

  msgs::Heartbeat heartbeat("web", {}, node.incarnation, Milliseconds(config.heartbeat_period_s));
  const auto health = [&] {
    msgs::NodeHealth h;
    {
      std::lock_guard<std::mutex> lock(mutex);
      h = bridge.health();
    }
    h.counters.decode_errors += subscriber.malformed();
    h.counters.dropped += subscriber.malformed();
    const WebServerCounters c = server.counters();
    h.counters.extra["clients"] = c.clients;
    h.counters.extra["connections"] = c.connections;
    h.counters.extra["http_requests"] = c.http_requests;
    h.counters.extra["refused"] = c.refused;
    h.counters.extra["poses_sent"] = c.poses_sent;
    h.counters.extra["poses_skipped"] = c.poses_skipped;
    h.counters.extra["slow_disconnects"] = c.slow_disconnects;
    h.counters.extra["commands_forwarded"] = forwarder->forwarded();
    h.counters.extra["commands_unanswered"] = forwarder->unanswered();
    h.counters.published = c.poses_sent;
    return h;
  };
  // The pages see this node as they see the others: its status as last published.
  const auto own_status = [&] { return Text(StatusJson(heartbeat.status(), true, 0.0, 0)); };

  std::vector<PageMessage> out;
  while (!node.shutdown.Requested()) {
    zmq::pollitem_t items[] = {{subscriber.socket().handle(), 0, ZMQ_POLLIN, 0},
                               {publisher.socket().handle(), 0, ZMQ_POLLIN, 0},
                               {nullptr, node.shutdown.fd(), ZMQ_POLLIN, 0}};
    zmq::poll(items, 3, std::chrono::milliseconds(50));
    publisher.ProcessSubscriptions();
    out.clear();
    {
      std::lock_guard<std::mutex> lock(mutex);
      for (int i = 0; i < kMaxMessagesPerPoll; ++i) {
        std::optional<msgs::ReceivedMessage> message =
            subscriber.Receive(std::chrono::milliseconds(0));
        if (!message) break;
        bridge.Handle(*message, Clock::now(), &out);
      }
      bridge.Tick(Clock::now(), &out);
    }
    if (heartbeat.Due()) {  // the health is gathered only then: it copies and locks
      heartbeat.PublishNow(publisher, msgs::NodeState::kRunning, health());
      out.push_back(own_status());
    }
    server.Broadcast(std::move(out));
    out = {};
  }
  heartbeat.PublishNow(publisher, msgs::NodeState::kStopping, health());
  server.Broadcast({own_status()});
  server.Stop();
  forwarder.reset();
  log->info("stopping: {} pages served, {} poses sent, {} skipped for slow pages",
            server.counters().connections, server.counters().poses_sent,
            server.counters().poses_skipped);
  return 0;
}

}  // namespace kinema::web
