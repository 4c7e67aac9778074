// Dependency self-checks for the messaging layer and the node runtime's helper libraries.
//
// `kinema_doctor` prints these (together with the other libraries' checks) so that a user can
// see, on their own machine, which versions were found and that each one actually works.
#pragma once

#include <chrono>
#include <string>
#include <vector>
#include <zmq.hpp>

namespace kinema::msgs {

// One line of the dependency report.
struct DependencyCheck {
  std::string name;     // library name, e.g. "ZeroMQ"
  std::string version;  // version the library reports at run time (or its header, if none)
  bool ok = false;      // true when the exercise described in `detail` succeeded
  std::string detail;   // what was exercised and what it measured, or why it failed
};

// Outcome of one publish/subscribe round trip (see RunPubSubRoundTrip).
struct PubSubResult {
  int sent = 0;                 // messages the publisher sent after the handshake
  int received = 0;             // messages the subscriber received and decoded
  bool in_order = false;        // every sequence number arrived exactly once, in order
  bool payload_intact = false;  // every decoded float array equals what was sent
  double seconds = 0.0;         // wall time from the handshake to the last message
  std::string error;            // empty on success; otherwise what went wrong
};

// Publishes `count` two-frame messages (topic, msgpack body holding a sequence number and a
// 272-float array) on `endpoint` and receives them with a SUB socket on another thread.
//
// Start-up is an explicit handshake, never a sleep: the publisher is an XPUB socket and sends
// nothing until it has received the subscriber's subscription, after which ZeroMQ delivers
// every message to that subscriber. Fails (error set) if the handshake or any message takes
// longer than `timeout`. `endpoint` is any bindable address (ipc://, tcp://127.0.0.1:port,
// inproc://). Thread-safe with respect to other calls; `context` is shared, as ZeroMQ allows.
PubSubResult RunPubSubRoundTrip(zmq::context_t& context, const std::string& endpoint, int count,
                                std::chrono::milliseconds timeout);

// ZeroMQ (PUB/SUB over ipc://), msgpack-cxx (encode/decode, truncated input rejected),
// yaml-cpp, CLI11, spdlog and nlohmann-json.
std::vector<DependencyCheck> CheckDependencies(zmq::context_t& context);

}  // namespace kinema::msgs
