// ZeroMQ transport: publish/subscribe with topics, and request/reply for commands.
//
// Wire: every published message is two ZeroMQ frames, [topic, msgpack body]; a request or a
// reply is one frame, the msgpack body (see msgs/README.md). All classes here own one socket,
// are move-only, and must be used from one thread at a time (ZeroMQ sockets are not
// thread-safe); the zmq::context_t they are created with must outlive them.
//
// Bind endpoints are exclusive (msgs/endpoint_lock.h): a Publisher or CommandServer refuses an
// endpoint another live process holds, naming that process, instead of binding over it.
//
// Loss and back-pressure, as ZeroMQ behaves (the transport tests show each):
//  * A publisher never blocks: when a subscriber's queue (send HWM + receive HWM, plus kernel
//    buffers on tcp) is full, that subscriber loses messages; others are unaffected. Losses are
//    counted by the subscriber from sequence numbers (msgs/loss_tracker.h).
//  * The HWM does not bound latency over tcp for a slow reader (kernel buffers hold seconds of
//    frames), and ZMQ_CONFLATE does not work with two-frame messages: a real-time consumer uses
//    Subscriber::ReceiveLatest, which drains the queue and keeps the newest message per topic.
//  * The first messages after a connect are lost (slow joiner): start-up waits for the
//    subscription explicitly (Publisher::WaitForSubscribers), never a sleep.
//  * ZeroMQ learns that a subscriber has drained its queue only when the publishing socket
//    processes commands, which it does when polled or used after about a millisecond. A
//    publisher that sends a burst and then waits without touching its socket keeps a stale
//    view of the queues and drops at the HWM even towards subscribers that keep up: publish from
//    a loop that also calls ProcessSubscriptions (or polls the socket).
#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>
#include <zmq.hpp>

#include "msgs/curve_keys.h"
#include "msgs/endpoint_lock.h"
#include "msgs/limits.h"

namespace kinema::msgs {

// Whether `host` names this machine's loopback: "localhost", "[::1]" or "::1", or an IPv4 address
// 127.x.x.x (digits and dots only: "127.0.0.1.example.org" is a name anyone can own).
bool IsLoopbackHost(std::string_view host);

// Whether `endpoint` is tcp:// on an address other than this machine's loopback.
bool IsRemoteEndpoint(const std::string& endpoint);

// Throws std::invalid_argument unless `endpoint` is ipc://, inproc:// or tcp:// on a loopback
// address (127.x.x.x, localhost, [::1]) -- or `allow_remote` is true. Exposing a node on a
// network is an explicit choice.
void CheckEndpoint(const std::string& endpoint, bool allow_remote);

class ZapAuthenticator;

// CURVE on a bound socket (a Publisher or CommandServer): the server's key pair, and the client
// public keys it admits, checked by `authenticator` (the context's ZAP handler, with the bound
// endpoint as the socket's ZAP domain). Clients without CURVE, with another server key or with a
// key not listed get nothing: no message, no reply.
struct CurveServer {
  CurveKeyPair keys;
  std::vector<std::string> allowed_clients;   // Z85 public keys
  ZapAuthenticator* authenticator = nullptr;  // required; must outlive the socket
};

// CURVE on a connecting socket: the server's public key and this client's own key pair.
struct CurveClient {
  std::string server_key;  // Z85
  CurveKeyPair keys;
};

struct PublisherOptions {
  std::string endpoint;       // bind address, e.g. "ipc:///tmp/kinema/generation.pub"
  bool allow_remote = false;  // permit binding a non-loopback tcp address
  int send_hwm = 1000;        // messages queued per subscriber before it starts losing them
  int linger_ms = 200;        // how long close() may flush pending messages, ms
  std::optional<CurveServer> curve = std::nullopt;  // CURVE security; none: plaintext
};

// An XPUB socket: publishes [topic, body] and sees subscriptions, which it uses for the start-up
// handshake and to re-send latched messages to late subscribers.
class Publisher {
 public:
  // Binds; for ipc:// creates the socket's directory. Endpoints are exclusive
  // (msgs/endpoint_lock.h): one another live process holds is refused. Throws
  // std::runtime_error naming the endpoint when it cannot bind ("... is in use by pid 1234
  // (kinema_sim)..." when another process has it), std::invalid_argument when it may not (see
  // CheckEndpoint).
  Publisher(zmq::context_t& context, const PublisherOptions& options);
  Publisher(Publisher&&) = default;
  Publisher& operator=(Publisher&&) = default;

  // The bound endpoint, with a tcp wildcard port resolved ("tcp://127.0.0.1:41233").
  const std::string& endpoint() const { return endpoint_; }

  // Sends one message; never blocks. Returns false only if ZeroMQ refused it outright.
  bool Publish(std::string_view topic, std::string_view body);
  // Publishes and keeps the message: it is sent again to each new subscription that matches
  // `topic` (ProcessSubscriptions) and by RepublishLatched.
  bool PublishLatched(std::string_view topic, std::string body);
  // Sends every latched message again (e.g. periodically).
  void RepublishLatched();

  // Reads pending subscription events without blocking, answers new ones with the latched
  // messages they match, and returns how many new subscriptions arrived. Call it often (every
  // loop iteration, or when the socket polls readable).
  int ProcessSubscriptions();
  // Processes subscriptions until at least `count` active subscriptions match `topic`, or
  // `timeout` passes; returns whether they did.
  bool WaitForSubscribers(std::string_view topic, int count, std::chrono::milliseconds timeout);
  // Active subscriptions whose prefix matches `topic` ("" matches everything).
  int Subscribers(std::string_view topic) const;

  uint64_t published() const { return published_; }  // messages sent
  zmq::socket_t& socket() { return socket_; }        // for zmq::poll (readable: subscriptions)

 private:
  EndpointLock lock_;  // before socket_: released after the socket is closed
  zmq::socket_t socket_;
  std::string endpoint_;
  std::map<std::string, int> subscriptions_;    // prefix -> active count
  std::map<std::string, std::string> latched_;  // topic -> last latched body
  uint64_t published_ = 0;
};

struct SubscriberOptions {
  std::vector<std::string> endpoints;  // connect to each (publishers may start later)
  std::vector<std::string> topics;     // topic prefixes; empty = every topic
  int receive_hwm = 1000;              // messages queued before newer ones are lost
  // ZMQ_MAXMSGSIZE: ZeroMQ refuses larger frames (and drops that connection) before we see them.
  int64_t max_message_bytes = kMaxPublishedMessageBytes;
  int socket_buffer_bytes = 0;  // kernel SO_RCVBUF on tcp; 0 = OS default. Small values bound
                                // the tcp backlog (and so the latency) of a slow reader
  std::map<std::string, CurveClient> curve = {};  // endpoint -> its CURVE keys; others: plaintext
};

// One received message; `receive_mono_ns` is the steady clock when it was taken off the socket.
struct ReceivedMessage {
  std::string topic;
  std::string body;
  int64_t receive_mono_ns = 0;
};

class Subscriber {
 public:
  // Connects to every endpoint. Throws std::invalid_argument naming a malformed endpoint.
  Subscriber(zmq::context_t& context, const SubscriberOptions& options);
  Subscriber(Subscriber&&) = default;
  Subscriber& operator=(Subscriber&&) = default;

  // Reliable mode: the next message in arrival order, waiting up to `timeout` (0 = poll).
  // nullopt when none arrived. Messages that are not exactly two frames are counted in
  // malformed() and skipped.
  std::optional<ReceivedMessage> Receive(std::chrono::milliseconds timeout);

  // Real-time mode: waits up to `timeout` for a first message, then drains everything queued
  // and returns only the newest message of each topic, in arrival order of those newest ones.
  // The skipped older ones are counted in superseded().
  std::vector<ReceivedMessage> ReceiveLatest(std::chrono::milliseconds timeout);

  uint64_t received() const { return received_; }
  uint64_t malformed() const { return malformed_; }
  uint64_t superseded() const { return superseded_; }
  zmq::socket_t& socket() { return socket_; }

 private:
  std::optional<ReceivedMessage> TakeOne();

  zmq::socket_t socket_;
  uint64_t received_ = 0;
  uint64_t malformed_ = 0;
  uint64_t superseded_ = 0;
};

// What one CommandServer::ServeOne call did.
enum class ServeOutcome {
  kIdle,       // no request arrived within the timeout
  kServed,     // the handler's reply was sent
  kOversized,  // the request exceeded kMaxRequestBytes: answered with a rejection
  kMalformed,  // the request was not one frame: answered with a rejection
  kFailed,     // the handler threw: answered with a rejection ("internal error: ...")
};

// Request/reply server (a REP socket): one reply per request, in order. Every request that
// reaches the node gets a reply (msgs/README.md): one over kMaxRequestBytes (msgs/limits.h) or
// of more than one frame is answered by `reject` without reaching the handler, and counted.
// ZeroMQ itself drops the connection of a client whose request exceeds max_message_bytes
// (kMaxRequestFrameBytes), before anything arrives here: such a request gets no reply.
class CommandServer {
 public:
  // Binds like Publisher (same errors).
  CommandServer(zmq::context_t& context, const std::string& endpoint, bool allow_remote = false,
                int64_t max_message_bytes = kMaxRequestFrameBytes,
                const std::optional<CurveServer>& curve = std::nullopt);
  CommandServer(CommandServer&&) = default;
  CommandServer& operator=(CommandServer&&) = default;

  const std::string& endpoint() const { return endpoint_; }
  // Waits up to `timeout` for one request; if one arrives, replies with handler(request) (a
  // std::string_view of one frame of at most kMaxRequestBytes). `reject(reason)` makes the reply
  // for a request the handler does not see: "request of N bytes exceeds the limit of M bytes",
  // "expected one frame, found N", or "internal error: ..." when the handler threw (the reply is
  // mandatory on a REP socket).
  template <typename Handler, typename Reject>
  ServeOutcome ServeOne(std::chrono::milliseconds timeout, Handler&& handler, Reject&& reject);
  zmq::socket_t& socket() { return socket_; }

  // Requests answered by `reject` because they were too large, or not one frame.
  uint64_t requests_oversized() const { return requests_oversized_; }
  uint64_t requests_malformed() const { return requests_malformed_; }

 private:
  // One received request: its first frame (unless oversized), its size and its frame count.
  struct Request {
    std::string body;
    size_t bytes = 0;
    size_t frames = 0;
  };
  std::optional<Request> ReceiveRequest(std::chrono::milliseconds timeout);
  void SendReply(const std::string& reply);

  EndpointLock lock_;  // before socket_: released after the socket is closed
  zmq::socket_t socket_;
  std::string endpoint_;
  uint64_t requests_oversized_ = 0;
  uint64_t requests_malformed_ = 0;
};

// Request/reply client (a REQ socket). After a timed-out request the socket is replaced by a new
// one before the next request (ZeroMQ's "lazy pirate" pattern): reusing it, even set to relaxed
// + correlated, loses the next request now and then (it goes into the pipe that
// ZeroMQ tears down for the unanswered one), and a late reply to the old request dies with the
// old socket.
class CommandClient {
 public:
  // Throws std::invalid_argument naming the endpoint if it cannot be connected to. With `curve`,
  // the connection is CURVE-encrypted and authenticated.
  CommandClient(zmq::context_t& context, const std::string& endpoint,
                std::optional<CurveClient> curve = std::nullopt);
  CommandClient(CommandClient&&) = default;
  CommandClient& operator=(CommandClient&&) = default;
  // Sends `request` and waits up to `timeout` for the reply; nullopt on timeout. Throws
  // std::length_error, sending nothing, for a request over kMaxRequestFrameBytes (a server
  // would drop the connection without a reply).
  std::optional<std::string> Request(std::string_view request, std::chrono::milliseconds timeout);

 private:
  void Connect();

  zmq::context_t* context_;
  std::string endpoint_;
  std::optional<CurveClient> curve_;
  zmq::socket_t socket_;
  bool awaiting_reply_ = false;  // the last request timed out: replace the socket first
};

// ---- implementation of the template -------------------------------------------------------

template <typename Handler, typename Reject>
ServeOutcome CommandServer::ServeOne(std::chrono::milliseconds timeout, Handler&& handler,
                                     Reject&& reject) {
  std::optional<Request> request = ReceiveRequest(timeout);
  if (!request) return ServeOutcome::kIdle;
  if (request->frames != 1) {
    ++requests_malformed_;
    SendReply(reject("expected one frame, found " + std::to_string(request->frames)));
    return ServeOutcome::kMalformed;
  }
  if (request->bytes > kMaxRequestBytes) {
    ++requests_oversized_;
    SendReply(reject("request of " + std::to_string(request->bytes) +
                     " bytes exceeds the limit of " + std::to_string(kMaxRequestBytes) + " bytes"));
    return ServeOutcome::kOversized;
  }
  std::string reply;
  ServeOutcome outcome = ServeOutcome::kServed;
  try {
    reply = handler(std::string_view(request->body));
  } catch (const std::exception& e) {
    reply = reject(std::string("internal error: ") + e.what());
    outcome = ServeOutcome::kFailed;
  }
  SendReply(reply);
  return outcome;
}

}  // namespace kinema::msgs
