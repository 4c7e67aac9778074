#include "msgs/runtime/dependency_check.h"

#include <spdlog/sinks/ostream_sink.h>
#include <spdlog/spdlog.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <CLI/CLI.hpp>
#include <array>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <msgpack.hpp>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

namespace kinema::msgs {
namespace {

constexpr int kFloatsPerMessage = 272;  // one motion frame's worth of features
constexpr char kTopic[] = "selfcheck";

float PayloadValue(int seq, int i) {
  return static_cast<float>(seq) * 0.5f + static_cast<float>(i);
}

std::string EncodeFrame(int seq) {
  msgpack::sbuffer buffer;
  msgpack::packer<msgpack::sbuffer> packer(buffer);
  packer.pack_map(2);
  packer.pack("seq");
  packer.pack(seq);
  packer.pack("data");
  packer.pack_array(kFloatsPerMessage);
  for (int i = 0; i < kFloatsPerMessage; ++i) packer.pack_float(PayloadValue(seq, i));
  return std::string(buffer.data(), buffer.size());
}

// Returns the sequence number, or -1 when the body is not what EncodeFrame wrote.
int DecodeFrame(const zmq::message_t& body, bool* payload_intact) {
  msgpack::object_handle handle =
      msgpack::unpack(static_cast<const char*>(body.data()), body.size());
  const msgpack::object& root = handle.get();
  if (root.type != msgpack::type::MAP || root.via.map.size != 2) return -1;
  int seq = -1;
  const msgpack::object* data = nullptr;
  for (uint32_t k = 0; k < root.via.map.size; ++k) {
    const msgpack::object_kv& kv = root.via.map.ptr[k];
    const std::string key = kv.key.as<std::string>();
    if (key == "seq") seq = kv.val.as<int>();
    if (key == "data") data = &kv.val;
  }
  if (seq < 0 || data == nullptr || data->type != msgpack::type::ARRAY ||
      data->via.array.size != kFloatsPerMessage) {
    return -1;
  }
  for (int i = 0; i < kFloatsPerMessage; ++i) {
    if (data->via.array.ptr[i].as<float>() != PayloadValue(seq, i)) *payload_intact = false;
  }
  return seq;
}

void Subscribe(zmq::context_t& context, const std::string& endpoint, int count,
               std::chrono::milliseconds timeout, PubSubResult* result) {
  try {
    zmq::socket_t sub(context, zmq::socket_type::sub);
    sub.set(zmq::sockopt::linger, 0);
    sub.set(zmq::sockopt::rcvtimeo, static_cast<int>(timeout.count()));
    sub.set(zmq::sockopt::subscribe, kTopic);
    sub.connect(endpoint);
    result->in_order = true;
    result->payload_intact = true;
    for (int expected = 0; expected < count; ++expected) {
      zmq::message_t topic;
      zmq::message_t body;
      if (!sub.recv(topic) || !topic.more() || !sub.recv(body)) {
        result->error = "subscriber timed out after " + std::to_string(result->received) + " of " +
                        std::to_string(count) + " messages";
        return;
      }
      const int seq = DecodeFrame(body, &result->payload_intact);
      if (seq != expected) result->in_order = false;
      ++result->received;
    }
  } catch (const std::exception& e) {
    result->error = std::string("subscriber: ") + e.what();
  }
}

}  // namespace

PubSubResult RunPubSubRoundTrip(zmq::context_t& context, const std::string& endpoint, int count,
                                std::chrono::milliseconds timeout) {
  PubSubResult result;
  try {
    zmq::socket_t pub(context, zmq::socket_type::xpub);
    pub.set(zmq::sockopt::linger, 0);
    pub.set(zmq::sockopt::xpub_nodrop, 1);  // block instead of dropping: this check counts all
    pub.set(zmq::sockopt::sndtimeo, static_cast<int>(timeout.count()));
    pub.bind(endpoint);
    const std::string bound = pub.get(zmq::sockopt::last_endpoint);

    PubSubResult received;
    std::thread subscriber(Subscribe, std::ref(context), bound, count, timeout, &received);

    // Handshake: the subscription message proves the subscriber is attached.
    zmq::pollitem_t item{pub.handle(), 0, ZMQ_POLLIN, 0};
    bool subscribed = false;
    if (zmq::poll(&item, 1, timeout) > 0) {
      zmq::message_t subscription;
      subscribed = pub.recv(subscription).has_value() && subscription.size() > 0 &&
                   static_cast<const uint8_t*>(subscription.data())[0] == 1;
    }
    const auto start = std::chrono::steady_clock::now();
    if (subscribed) {
      for (int seq = 0; seq < count; ++seq) {
        const std::string body = EncodeFrame(seq);
        if (!pub.send(zmq::buffer(std::string_view(kTopic)), zmq::send_flags::sndmore) ||
            !pub.send(zmq::buffer(body), zmq::send_flags::none)) {
          break;
        }
        ++result.sent;
      }
    }
    subscriber.join();
    result.seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    result.received = received.received;
    result.in_order = received.in_order;
    result.payload_intact = received.payload_intact;
    if (!subscribed) {
      result.error = "no subscription arrived within " + std::to_string(timeout.count()) + " ms";
    } else if (result.sent != count) {
      result.error = "publisher could send only " + std::to_string(result.sent) + " of " +
                     std::to_string(count) + " messages";
    } else {
      result.error = received.error;
    }
  } catch (const std::exception& e) {
    result.error = std::string("publisher: ") + e.what();
  }
  return result;
}

namespace {

DependencyCheck CheckZeroMq(zmq::context_t& context) {
  DependencyCheck check;
  const auto [major, minor, patch] = zmq::version();
  check.name = "ZeroMQ";
  check.version = std::to_string(major) + "." + std::to_string(minor) + "." +
                  std::to_string(patch) + " (cppzmq " + std::to_string(CPPZMQ_VERSION_MAJOR) + "." +
                  std::to_string(CPPZMQ_VERSION_MINOR) + "." +
                  std::to_string(CPPZMQ_VERSION_PATCH) + ")";
  const std::string endpoint = "ipc:///tmp/kinema-doctor-" + std::to_string(::getpid());
  constexpr int kCount = 1000;
  const PubSubResult r = RunPubSubRoundTrip(context, endpoint, kCount, std::chrono::seconds(5));
  check.ok = r.error.empty() && r.received == kCount && r.in_order && r.payload_intact;
  std::ostringstream detail;
  if (r.error.empty()) {
    detail << "XPUB/SUB over ipc:// after a subscription handshake: " << r.received << "/" << kCount
           << " messages in order in " << r.seconds * 1e3 << " ms";
  } else {
    detail << r.error;
  }
  check.detail = detail.str();
  return check;
}

DependencyCheck CheckMsgpack() {
  DependencyCheck check{"msgpack-cxx", msgpack_version(), false, ""};
  const std::string encoded = EncodeFrame(7);
  bool intact = true;
  zmq::message_t body(encoded.data(), encoded.size());
  const bool decoded = DecodeFrame(body, &intact) == 7 && intact;
  bool truncated_rejected = false;
  try {
    msgpack::unpack(encoded.data(), encoded.size() / 2);
  } catch (const msgpack::insufficient_bytes&) {
    truncated_rejected = true;
  }
  check.ok = decoded && truncated_rejected;
  check.detail = "272-float map of " + std::to_string(encoded.size()) + " bytes round-trips" +
                 (decoded ? "" : " [FAILED]") + "; truncated input " +
                 (truncated_rejected ? "rejected" : "NOT rejected");
  return check;
}

DependencyCheck CheckYaml() {
  DependencyCheck check{"yaml-cpp", KINEMA_YAML_CPP_VERSION, false, ""};
  try {
    const YAML::Node node = YAML::Load("torch:\n  threads: 2\nendpoints: [ipc:///tmp/a]\n");
    check.ok = node["torch"]["threads"].as<int>() == 2 && node["endpoints"].size() == 1;
    check.detail = "parsed a nested config";
  } catch (const std::exception& e) {
    check.detail = e.what();
  }
  return check;
}

DependencyCheck CheckCli11() {
  DependencyCheck check{"CLI11", CLI11_VERSION, false, ""};
  CLI::App app("selfcheck");
  int threads = 0;
  app.add_option("--threads", threads);
  try {
    app.parse("--threads 2", /*program_name_included=*/false);
    check.ok = threads == 2;
    check.detail = "parsed --threads 2";
  } catch (const CLI::ParseError& e) {
    check.detail = e.what();
  }
  return check;
}

DependencyCheck CheckSpdlog() {
  DependencyCheck check{"spdlog",
                        std::to_string(SPDLOG_VER_MAJOR) + "." + std::to_string(SPDLOG_VER_MINOR) +
                            "." + std::to_string(SPDLOG_VER_PATCH),
                        false, ""};
  std::ostringstream out;
  auto sink = std::make_shared<spdlog::sinks::ostream_sink_mt>(out);
  spdlog::logger logger("selfcheck", sink);  // a local logger: no global registry
  logger.set_pattern("[%n] %v");
  logger.info("hello {}", 42);
  logger.flush();
  check.ok = out.str() == "[selfcheck] hello 42\n";
  check.detail = "formatted a log line to a local sink";
  return check;
}

DependencyCheck CheckJson() {
  DependencyCheck check{"nlohmann-json",
                        std::to_string(NLOHMANN_JSON_VERSION_MAJOR) + "." +
                            std::to_string(NLOHMANN_JSON_VERSION_MINOR) + "." +
                            std::to_string(NLOHMANN_JSON_VERSION_PATCH),
                        false, ""};
  const nlohmann::json j = {{"fps", 30}, {"joints", std::array<int, 3>{0, 1, 2}}};
  const nlohmann::json back = nlohmann::json::parse(j.dump());
  check.ok = back == j;
  check.detail = "dumped and parsed " + j.dump();
  return check;
}

}  // namespace

std::vector<DependencyCheck> CheckDependencies(zmq::context_t& context) {
  return {CheckZeroMq(context), CheckMsgpack(), CheckYaml(),
          CheckCli11(),         CheckSpdlog(),  CheckJson()};
}

}  // namespace kinema::msgs
