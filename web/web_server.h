// The console's HTTP and WebSocket server (Boost.Beast, on one thread of its own): serves the
// page's files from a folder and keeps one outbox per connected page.
//
// Why Beast: it is Boost's (libboost-dev, already a dependency), header-only, does HTTP/1.1 and
// WebSocket on one port with the same asio event loop, and leaves the queueing to us, which the
// "newest pose per stream" rule of slow pages needs.
//
// Access: with a token, every request needs it (?token=..., which sets the kinema_token cookie,
// or the cookie); without one the node listens on loopback only, and a request whose Host is not
// a loopback name is refused (a DNS-rebinding page cannot reach it). A WebSocket whose Origin is
// another site than the page's is refused either way: a page on another site the user visits
// cannot drive the robot.
#pragma once

#include <spdlog/logger.h>

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "web/topic_bridge.h"

namespace kinema::web {

struct WebServerOptions {
  std::string bind = "127.0.0.1";
  int port = 0;
  std::string token;  // "" = none
  std::string root;   // the page's files
  int max_clients = 32;
  size_t client_queue_bytes = size_t{32} << 20;
};

struct WebServerCounters {
  uint64_t clients = 0;           // pages connected now
  uint64_t connections = 0;       // WebSockets accepted since the start
  uint64_t http_requests = 0;     // requests read (file requests and upgrades)
  uint64_t refused = 0;           // requests answered with an error status
  uint64_t poses_sent = 0;        // pose messages written to pages
  uint64_t poses_skipped = 0;     // pose messages a page skipped for a newer one
  uint64_t slow_disconnects = 0;  // pages disconnected for falling too far behind
};

class WebServer {
 public:
  using SessionId = uint64_t;
  // Called on the server thread: what a page that has just connected is sent first.
  using WelcomeFn = std::function<std::vector<PageMessage>()>;
  // Called on the server thread with each text message a page sends.
  using TextFn = std::function<void(SessionId, const std::string&)>;

  WebServer(WebServerOptions options, WelcomeFn welcome, TextFn on_text,
            std::shared_ptr<spdlog::logger> log);
  ~WebServer();  // stops
  WebServer(const WebServer&) = delete;
  WebServer& operator=(const WebServer&) = delete;

  // Binds and starts serving on the server thread. Throws std::runtime_error naming the address
  // when it cannot listen there.
  void Start();
  void Stop();
  int port() const;  // the bound port (after Start)

  // Thread-safe: to every connected page, and to one.
  void Broadcast(std::vector<PageMessage> messages);
  void Send(SessionId session, PageMessage message);

  WebServerCounters counters() const;  // thread-safe

  struct Impl;  // web_server.cc's: the sessions share it

 private:
  std::shared_ptr<Impl> impl_;
};

}  // namespace kinema::web
