// The ZAP handler of a ZeroMQ context (ZeroMQ's authentication protocol, RFC 27): a server socket
// with CURVE admits a client only when the client's public key is listed for the socket's ZAP
// domain. Refusals are counted and reported with the key and the peer's address.
//
// One per context: it binds inproc://zeromq.zap.01, where libzmq sends every handshake of that
// context's CURVE servers. It answers on a thread of its own, which it owns.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <vector>
#include <zmq.hpp>

namespace kinema::msgs {

class ZapAuthenticator {
 public:
  struct Refusal {
    std::string domain;      // the server socket's (its endpoint, as the transport sets it)
    std::string client_key;  // Z85; "" for a client that offered none (not CURVE)
    std::string address;     // the peer's IP address
    std::string reason;      // "key not listed", ...
  };
  // Called on the authenticator's thread for each refused handshake.
  using OnRefusal = std::function<void(const Refusal&)>;

  // Binds inproc://zeromq.zap.01 on `context` (which must outlive it). Throws std::runtime_error
  // when the context has one already.
  explicit ZapAuthenticator(zmq::context_t& context, OnRefusal on_refusal = {});
  ~ZapAuthenticator();
  ZapAuthenticator(const ZapAuthenticator&) = delete;
  ZapAuthenticator& operator=(const ZapAuthenticator&) = delete;

  // The public keys (Z85) admitted to the server sockets of `domain`; replaces the list.
  void Allow(const std::string& domain, const std::vector<std::string>& client_keys);

  uint64_t admitted() const { return admitted_; }
  uint64_t refused() const { return refused_; }

 private:
  void Run();
  std::vector<std::string> Answer(const std::vector<std::string>& request);

  zmq::socket_t socket_;
  OnRefusal on_refusal_;
  std::mutex mutex_;  // guards allowed_
  std::map<std::string, std::set<std::string>> allowed_;
  std::atomic<bool> stop_{false};
  std::atomic<uint64_t> admitted_{0}, refused_{0};
  std::thread thread_;  // last: starts when the rest exists
};

}  // namespace kinema::msgs
