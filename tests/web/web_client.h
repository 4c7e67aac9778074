// Test support: a small HTTP and WebSocket client for the web console's tests, on 127.0.0.1.
// Every call returns by its deadline (a test cannot hang on a server that does not answer).
// Boost.Beast stays in web_client.cc, so that the tests that use this compile quickly.
#pragma once

#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace kinema::web::testing {

using Headers = std::vector<std::pair<std::string, std::string>>;

struct HttpResponse {
  int status = 0;     // 0: no answer (error says why)
  std::string error;  // why there is no answer
  Headers headers;
  std::string body;
  // The value of the first header of that name (any case), "" when there is none.
  std::string Header(const std::string& name) const;
};

// One request on a new connection. `target` is sent exactly as given (not normalised: "/../x"
// reaches the server as it is). Host is "127.0.0.1:PORT" unless `headers` has one.
HttpResponse Http(int port, const std::string& method, const std::string& target,
                  const Headers& headers = {},
                  std::chrono::milliseconds timeout = std::chrono::seconds(5));

struct WsMessage {
  bool binary = false;
  std::string data;
};

struct WsOptions {
  std::string target = "/ws";
  Headers headers;               // sent with the handshake (Origin, Cookie, Host...)
  int receive_buffer_bytes = 0;  // SO_RCVBUF before connecting (0: the system's): a small one
                                 // makes a page that does not read fall behind soon
  std::chrono::milliseconds timeout = std::chrono::seconds(5);  // connect and handshake
};

// A WebSocket to the console.
class WsClient {
 public:
  // Connects and handshakes; ok() tells whether it worked, status() what the server answered.
  explicit WsClient(int port, WsOptions options = {});
  ~WsClient();
  WsClient(const WsClient&) = delete;
  WsClient& operator=(const WsClient&) = delete;

  bool ok() const;                   // connected, and not closed or failed since
  int status() const;                // the handshake's HTTP status: 101 when accepted, 0: none
  const std::string& error() const;  // why the handshake or the last call failed
  bool closed() const;               // the connection ended, not by a deadline of ours

  // The next message; nullopt when none came by `timeout` (the connection is then dropped), or
  // the connection ended or failed (error() says which).
  std::optional<WsMessage> Read(std::chrono::milliseconds timeout = std::chrono::seconds(5));
  bool SendText(const std::string& text);
  bool SendBinary(const std::string& bytes);
  // A close handshake (normal closure), waiting at most `timeout`.
  void Close(std::chrono::milliseconds timeout = std::chrono::seconds(2));

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace kinema::web::testing
