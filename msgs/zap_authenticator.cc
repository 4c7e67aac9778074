#include "msgs/zap_authenticator.h"

#include <stdexcept>

namespace kinema::msgs {
namespace {

constexpr char kZapEndpoint[] = "inproc://zeromq.zap.01";
constexpr size_t kCurveKeyBytes = 32;

std::string Z85(const std::string& binary_key) {
  char text[41] = {};
  zmq_z85_encode(text, reinterpret_cast<const uint8_t*>(binary_key.data()), binary_key.size());
  return text;
}

}  // namespace

ZapAuthenticator::ZapAuthenticator(zmq::context_t& context, OnRefusal on_refusal)
    : socket_(context, zmq::socket_type::rep), on_refusal_(std::move(on_refusal)) {
  socket_.set(zmq::sockopt::linger, 0);
  try {
    socket_.bind(kZapEndpoint);
  } catch (const zmq::error_t& e) {
    throw std::runtime_error(std::string("cannot bind ") + kZapEndpoint +
                             " (one authenticator per context): " + e.what());
  }
  thread_ = std::thread([this] { Run(); });
}

ZapAuthenticator::~ZapAuthenticator() {
  stop_ = true;
  thread_.join();
}

void ZapAuthenticator::Allow(const std::string& domain,
                             const std::vector<std::string>& client_keys) {
  std::lock_guard<std::mutex> lock(mutex_);
  allowed_[domain] = std::set<std::string>(client_keys.begin(), client_keys.end());
}

void ZapAuthenticator::Run() {
  while (!stop_) {
    zmq::pollitem_t item{socket_.handle(), 0, ZMQ_POLLIN, 0};
    if (zmq::poll(&item, 1, std::chrono::milliseconds(100)) <= 0) continue;
    std::vector<std::string> request;
    zmq::message_t frame;
    do {
      if (!socket_.recv(frame, zmq::recv_flags::dontwait)) break;
      request.emplace_back(static_cast<const char*>(frame.data()), frame.size());
    } while (frame.more());
    const std::vector<std::string> reply = Answer(request);
    for (size_t i = 0; i < reply.size(); ++i) {
      socket_.send(zmq::buffer(reply[i]),
                   i + 1 < reply.size() ? zmq::send_flags::sndmore : zmq::send_flags::none);
    }
  }
}

// RFC 27: version, request id, domain, address, routing id, mechanism, credentials...; the reply
// is version, request id, status code, status text, user id, metadata.
std::vector<std::string> ZapAuthenticator::Answer(const std::vector<std::string>& request) {
  const std::string id = request.size() > 1 ? request[1] : "";
  const auto answer = [&](const char* code, const std::string& text, const std::string& user) {
    return std::vector<std::string>{"1.0", id, code, text, user, ""};
  };
  Refusal refusal;
  if (request.size() < 6 || request[0] != "1.0") {
    refusal.reason = "a malformed ZAP request";
  } else {
    refusal.domain = request[2];
    refusal.address = request[3];
    const std::string& mechanism = request[5];
    if (mechanism != "CURVE" || request.size() < 7 || request[6].size() != kCurveKeyBytes) {
      refusal.reason = "not CURVE (" + mechanism + ")";
    } else {
      refusal.client_key = Z85(request[6]);
      bool listed = false;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        const auto it = allowed_.find(refusal.domain);
        listed = it != allowed_.end() && it->second.count(refusal.client_key) != 0;
      }
      if (listed) {
        ++admitted_;
        return answer("200", "OK", refusal.client_key);
      }
      refusal.reason = "key not listed";
    }
  }
  ++refused_;
  if (on_refusal_) on_refusal_(refusal);
  return answer("400", refusal.reason, "");
}

}  // namespace kinema::msgs
