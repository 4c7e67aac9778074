#include "msgs/transport.h"

#include <cerrno>
#include <filesystem>
#include <stdexcept>

#include "msgs/clock.h"
#include "msgs/endpoint_lock.h"
#include "msgs/strings.h"
#include "msgs/zap_authenticator.h"

namespace kinema::msgs {
namespace {

using Clock = std::chrono::steady_clock;

// For "ipc:///tmp/kinema/x.pub" creates /tmp/kinema, so a fresh machine needs no setup.
void CreateIpcDirectory(const std::string& endpoint) {
  constexpr std::string_view kIpc = "ipc://";
  if (!StartsWith(endpoint, kIpc) || StartsWith(endpoint.substr(kIpc.size()), "@")) return;
  const std::filesystem::path dir =
      std::filesystem::path(endpoint.substr(kIpc.size())).parent_path();
  if (!dir.empty()) std::filesystem::create_directories(dir);
}

// Creates an ipc endpoint's folder, takes the endpoint's lock and binds. Throws
// std::runtime_error naming the endpoint, and its holder when another process has it.
EndpointLock Bind(zmq::socket_t& socket, const std::string& endpoint) {
  try {
    CreateIpcDirectory(endpoint);
    EndpointLock lock(endpoint);
    socket.bind(endpoint);
    return lock;
  } catch (const zmq::error_t& e) {
    if (e.num() == EADDRINUSE) {
      throw std::runtime_error(endpoint + " is in use by " + DescribeEndpointHolder(endpoint) +
                               ": " + e.what());
    }
    throw std::runtime_error("cannot bind " + endpoint + ": " + e.what());
  } catch (const std::filesystem::filesystem_error& e) {
    throw std::runtime_error("cannot bind " + endpoint + ": " + e.what());
  }
}

// Makes `socket` a CURVE server admitting the listed clients, before it binds `endpoint`.
void ApplyCurveServer(zmq::socket_t& socket, const std::string& endpoint, const CurveServer& c) {
  if (c.authenticator == nullptr) {
    throw std::invalid_argument(endpoint + ": CURVE needs the context's ZAP authenticator");
  }
  if (!IsCurveKey(c.keys.secret_key) || !IsCurveKey(c.keys.public_key)) {
    throw std::invalid_argument(endpoint + ": the CURVE key pair is not two Z85 keys");
  }
  for (const std::string& key : c.allowed_clients) {
    if (!IsCurveKey(key)) {
      throw std::invalid_argument(endpoint + ": \"" + key + "\" is not a Z85 CURVE public key");
    }
  }
  c.authenticator->Allow(endpoint, c.allowed_clients);
  socket.set(zmq::sockopt::zap_domain, endpoint);
  socket.set(zmq::sockopt::curve_server, true);
  socket.set(zmq::sockopt::curve_secretkey, c.keys.secret_key);
}

// Makes the next connect of `socket` a CURVE client of the server with `c.server_key`.
void ApplyCurveClient(zmq::socket_t& socket, const std::string& endpoint, const CurveClient& c) {
  if (!IsCurveKey(c.server_key) || !IsCurveKey(c.keys.public_key) ||
      !IsCurveKey(c.keys.secret_key)) {
    throw std::invalid_argument(endpoint + ": CURVE needs the server's key and a key pair (Z85)");
  }
  socket.set(zmq::sockopt::curve_serverkey, c.server_key);
  socket.set(zmq::sockopt::curve_publickey, c.keys.public_key);
  socket.set(zmq::sockopt::curve_secretkey, c.keys.secret_key);
}

std::string WithEndpoint(const std::string& what, const std::string& endpoint,
                         const zmq::error_t& e) {
  return what + " " + endpoint + ": " + e.what();
}

}  // namespace

bool IsLoopbackHost(std::string_view host) {
  if (StartsWith(host, "127.")) return host.find_first_not_of("0123456789.") == std::string::npos;
  return host == "localhost" || host == "[::1]" || host == "::1";
}

bool IsRemoteEndpoint(const std::string& endpoint) {
  if (!StartsWith(endpoint, "tcp://")) return false;
  const std::string address = endpoint.substr(6);
  const size_t colon = address.rfind(':');
  return !IsLoopbackHost(colon == std::string::npos ? address : address.substr(0, colon));
}

void CheckEndpoint(const std::string& endpoint, bool allow_remote) {
  if (StartsWith(endpoint, "ipc://") || StartsWith(endpoint, "inproc://")) return;
  if (!StartsWith(endpoint, "tcp://")) {
    throw std::invalid_argument("endpoint \"" + endpoint +
                                "\": expected ipc://PATH, inproc://NAME or tcp://HOST:PORT");
  }
  const std::string address = endpoint.substr(6);
  const size_t colon = address.rfind(':');
  if (colon == std::string::npos || colon + 1 == address.size()) {
    throw std::invalid_argument("endpoint \"" + endpoint + "\": expected tcp://HOST:PORT");
  }
  if (IsRemoteEndpoint(endpoint) && !allow_remote) {
    throw std::invalid_argument(
        "endpoint \"" + endpoint +
        "\" would expose this node beyond this machine; use tcp://127.0.0.1:PORT or ipc://, or "
        "allow it explicitly (allow_remote: true)");
  }
}

// ---- Publisher ------------------------------------------------------------------------------

Publisher::Publisher(zmq::context_t& context, const PublisherOptions& options)
    : socket_(context, zmq::socket_type::xpub) {
  CheckEndpoint(options.endpoint, options.allow_remote);
  socket_.set(zmq::sockopt::sndhwm, options.send_hwm);
  socket_.set(zmq::sockopt::linger, options.linger_ms);
  // Report every subscribe and unsubscribe, also repeated ones from further subscribers, so
  // each late subscriber gets the latched messages and Subscribers() counts them all.
  socket_.set(zmq::sockopt::xpub_verboser, 1);
  if (options.curve) ApplyCurveServer(socket_, options.endpoint, *options.curve);
  lock_ = Bind(socket_, options.endpoint);
  endpoint_ = socket_.get(zmq::sockopt::last_endpoint);
}

bool Publisher::Publish(std::string_view topic, std::string_view body) {
  if (!socket_.send(zmq::buffer(topic), zmq::send_flags::sndmore | zmq::send_flags::dontwait)) {
    return false;
  }
  socket_.send(zmq::buffer(body), zmq::send_flags::dontwait);
  ++published_;
  return true;
}

bool Publisher::PublishLatched(std::string_view topic, std::string body) {
  const bool sent = Publish(topic, body);
  latched_[std::string(topic)] = std::move(body);
  return sent;
}

void Publisher::RepublishLatched() {
  for (const auto& [topic, body] : latched_) Publish(topic, body);
}

int Publisher::ProcessSubscriptions() {
  int added = 0;
  zmq::message_t event;
  while (socket_.recv(event, zmq::recv_flags::dontwait)) {
    if (event.size() == 0) continue;
    const auto* data = static_cast<const char*>(event.data());
    const std::string prefix(data + 1, event.size() - 1);
    if (data[0] == 1) {
      ++subscriptions_[prefix];
      ++added;
      for (const auto& [topic, body] : latched_) {
        if (StartsWith(topic, prefix)) Publish(topic, body);
      }
    } else if (data[0] == 0) {
      auto it = subscriptions_.find(prefix);
      if (it != subscriptions_.end() && --it->second <= 0) subscriptions_.erase(it);
    }
  }
  return added;
}

bool Publisher::WaitForSubscribers(std::string_view topic, int count,
                                   std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  while (true) {
    ProcessSubscriptions();
    if (Subscribers(topic) >= count) return true;
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
    if (left.count() <= 0) return false;
    zmq::pollitem_t item{socket_.handle(), 0, ZMQ_POLLIN, 0};
    zmq::poll(&item, 1, left);
  }
}

int Publisher::Subscribers(std::string_view topic) const {
  int count = 0;
  for (const auto& [prefix, n] : subscriptions_) {
    if (StartsWith(topic, prefix)) count += n;
  }
  return count;
}

// ---- Subscriber -----------------------------------------------------------------------------

Subscriber::Subscriber(zmq::context_t& context, const SubscriberOptions& options)
    : socket_(context, zmq::socket_type::sub) {
  socket_.set(zmq::sockopt::rcvhwm, options.receive_hwm);
  socket_.set(zmq::sockopt::maxmsgsize, options.max_message_bytes);
  socket_.set(zmq::sockopt::linger, 0);
  if (options.socket_buffer_bytes > 0)
    socket_.set(zmq::sockopt::rcvbuf, options.socket_buffer_bytes);
  if (options.topics.empty()) {
    socket_.set(zmq::sockopt::subscribe, "");
  } else {
    for (const std::string& topic : options.topics) socket_.set(zmq::sockopt::subscribe, topic);
  }
  // A socket's security options apply to the connections made after they are set: the
  // plaintext endpoints are connected first, then each CURVE one with its server's key.
  for (const bool with_curve : {false, true}) {
    for (const std::string& endpoint : options.endpoints) {
      const auto curve = options.curve.find(endpoint);
      if ((curve != options.curve.end()) != with_curve) continue;
      if (with_curve) ApplyCurveClient(socket_, endpoint, curve->second);
      try {
        socket_.connect(endpoint);
      } catch (const zmq::error_t& e) {
        throw std::invalid_argument(WithEndpoint("cannot connect to", endpoint, e));
      }
    }
  }
}

std::optional<ReceivedMessage> Subscriber::TakeOne() {
  while (true) {
    zmq::message_t topic;
    if (!socket_.recv(topic, zmq::recv_flags::dontwait)) return std::nullopt;
    ReceivedMessage message;
    message.receive_mono_ns = MonotonicNs();
    message.topic.assign(static_cast<const char*>(topic.data()), topic.size());
    int parts = 1;
    bool more = topic.more();
    zmq::message_t part;
    while (more) {
      // The remaining frames of a message arrive together with its first one.
      if (!socket_.recv(part, zmq::recv_flags::none)) break;
      ++parts;
      if (parts == 2) message.body.assign(static_cast<const char*>(part.data()), part.size());
      more = part.more();
    }
    if (parts != 2) {
      ++malformed_;
      continue;
    }
    ++received_;
    return message;
  }
}

std::optional<ReceivedMessage> Subscriber::Receive(std::chrono::milliseconds timeout) {
  if (auto message = TakeOne()) return message;
  zmq::pollitem_t item{socket_.handle(), 0, ZMQ_POLLIN, 0};
  const auto deadline = Clock::now() + timeout;
  while (true) {
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
    if (left.count() <= 0) return TakeOne();
    zmq::poll(&item, 1, left);
    if (auto message = TakeOne()) return message;
  }
}

std::vector<ReceivedMessage> Subscriber::ReceiveLatest(std::chrono::milliseconds timeout) {
  std::vector<ReceivedMessage> newest;
  std::optional<ReceivedMessage> message = Receive(timeout);
  while (message) {
    bool replaced = false;
    for (ReceivedMessage& kept : newest) {
      if (kept.topic == message->topic) {
        kept = std::move(*message);
        ++superseded_;
        replaced = true;
        break;
      }
    }
    if (!replaced) newest.push_back(std::move(*message));
    message = TakeOne();
  }
  return newest;
}

// ---- Command server and client --------------------------------------------------------------

CommandServer::CommandServer(zmq::context_t& context, const std::string& endpoint,
                             bool allow_remote, int64_t max_message_bytes,
                             const std::optional<CurveServer>& curve)
    : socket_(context, zmq::socket_type::rep) {
  CheckEndpoint(endpoint, allow_remote);
  socket_.set(zmq::sockopt::maxmsgsize, max_message_bytes);
  socket_.set(zmq::sockopt::linger, 200);
  if (curve) ApplyCurveServer(socket_, endpoint, *curve);
  lock_ = Bind(socket_, endpoint);
  endpoint_ = socket_.get(zmq::sockopt::last_endpoint);
}

std::optional<CommandServer::Request> CommandServer::ReceiveRequest(
    std::chrono::milliseconds timeout) {
  zmq::pollitem_t item{socket_.handle(), 0, ZMQ_POLLIN, 0};
  if (zmq::poll(&item, 1, timeout) <= 0) return std::nullopt;
  zmq::message_t first;
  if (!socket_.recv(first, zmq::recv_flags::dontwait)) return std::nullopt;
  Request request;
  request.bytes = first.size();
  request.frames = 1;
  if (first.size() <= kMaxRequestBytes) {
    request.body.assign(static_cast<const char*>(first.data()), first.size());
  }
  bool more = first.more();
  zmq::message_t extra;
  while (more) {  // a request is one frame: further frames are counted and dropped
    if (!socket_.recv(extra, zmq::recv_flags::none)) break;
    ++request.frames;
    more = extra.more();
  }
  return request;
}

void CommandServer::SendReply(const std::string& reply) {
  socket_.send(zmq::buffer(reply), zmq::send_flags::none);
}

CommandClient::CommandClient(zmq::context_t& context, const std::string& endpoint,
                             std::optional<CurveClient> curve)
    : context_(&context), endpoint_(endpoint), curve_(std::move(curve)) {
  Connect();
}

void CommandClient::Connect() {
  socket_ = zmq::socket_t(*context_, zmq::socket_type::req);
  socket_.set(zmq::sockopt::linger, 0);
  if (curve_) ApplyCurveClient(socket_, endpoint_, *curve_);
  try {
    socket_.connect(endpoint_);
  } catch (const zmq::error_t& e) {
    throw std::invalid_argument(WithEndpoint("cannot connect to", endpoint_, e));
  }
}

std::optional<std::string> CommandClient::Request(std::string_view request,
                                                  std::chrono::milliseconds timeout) {
  if (request.size() > kMaxRequestFrameBytes) {
    throw std::length_error("a request of " + std::to_string(request.size()) +
                            " bytes exceeds the transport's limit of " +
                            std::to_string(kMaxRequestFrameBytes) + " bytes (" + endpoint_ +
                            " would drop the connection without a reply); nothing was sent");
  }
  if (awaiting_reply_) Connect();
  const auto deadline = Clock::now() + timeout;
  const auto left = [&] {
    return std::max(std::chrono::milliseconds(0),
                    std::chrono::ceil<std::chrono::milliseconds>(deadline - Clock::now()));
  };
  // A REQ socket with no connection to send on (the server is not there yet, or refused the
  // CURVE handshake) would block in send: wait for one within the timeout instead.
  awaiting_reply_ = true;
  zmq::pollitem_t writable{socket_.handle(), 0, ZMQ_POLLOUT, 0};
  if (zmq::poll(&writable, 1, left()) <= 0) return std::nullopt;
  if (!socket_.send(zmq::buffer(request), zmq::send_flags::dontwait)) return std::nullopt;
  zmq::pollitem_t item{socket_.handle(), 0, ZMQ_POLLIN, 0};
  if (zmq::poll(&item, 1, left()) <= 0) return std::nullopt;
  zmq::message_t reply;
  if (!socket_.recv(reply, zmq::recv_flags::dontwait)) return std::nullopt;
  awaiting_reply_ = false;
  return std::string(static_cast<const char*>(reply.data()), reply.size());
}

}  // namespace kinema::msgs
