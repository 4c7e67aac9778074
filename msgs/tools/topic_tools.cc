#include "msgs/tools/topic_tools.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iomanip>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "msgs/clock.h"
#include "msgs/decode_error.h"
#include "msgs/message_types.h"
#include "msgs/node_status.h"
#include "msgs/tools/topic_stats.h"
#include "msgs/topics.h"
#include "msgs/transport.h"
#include "msgs/wire/reader.h"

namespace kinema::msgs {
namespace {

using Clock = std::chrono::steady_clock;
constexpr std::chrono::milliseconds kPollSlice(100);  // how often stop() is checked
constexpr size_t kShortArray = 8;

Subscriber Listen(zmq::context_t& context, const std::vector<std::string>& endpoints,
                  std::vector<std::string> topics, int hwm) {
  SubscriberOptions options;
  options.endpoints = endpoints;
  options.topics = std::move(topics);
  options.receive_hwm = hwm;
  return Subscriber(context, options);
}

// Readable, YAML-like text of a JSON value; long arrays are elided unless `full`.
void PrintValue(std::ostream& out, const nlohmann::json& value, int indent, bool full) {
  const std::string pad(indent, ' ');
  if (value.is_object()) {
    for (const auto& [key, child] : value.items()) {
      out << pad << key << ":";
      if (child.is_object() && !child.empty()) {
        out << "\n";
        PrintValue(out, child, indent + 2, full);
      } else {
        out << " ";
        PrintValue(out, child, 0, full);
        out << "\n";
      }
    }
    return;
  }
  if (value.is_array()) {
    out << "[";
    const size_t shown = full ? value.size() : std::min(value.size(), kShortArray);
    for (size_t i = 0; i < shown; ++i) {
      if (i > 0) out << ", ";
      PrintValue(out, value[i], 0, full);
    }
    if (shown < value.size()) out << ", ... (" << value.size() << " values)";
    out << "]";
    return;
  }
  if (value.is_number_float()) {
    std::ostringstream number;
    number << std::setprecision(6) << value.get<double>();
    out << number.str();
    return;
  }
  out << value.dump();
}

}  // namespace

std::vector<std::string> DefaultToolEndpoints() {
  return {kGenerationPubEndpoint, kRetargetPubEndpoint, kSimPubEndpoint};
}

int RunTopicEcho(zmq::context_t& context, const EchoOptions& options, const StopRequested& stop,
                 std::ostream& out, std::ostream& err) {
  Subscriber sub = Listen(context, options.endpoints, {options.topic}, 10000);
  int64_t printed = 0;
  uint64_t bad = 0;
  auto last_message = Clock::now();
  while (!stop() && (options.count < 0 || printed < options.count)) {
    std::vector<ReceivedMessage> batch;
    if (options.latest) {
      batch = sub.ReceiveLatest(kPollSlice);
    } else if (std::optional<ReceivedMessage> m = sub.Receive(kPollSlice)) {
      batch.push_back(std::move(*m));
    }
    if (batch.empty()) {
      if (options.timeout_s > 0 &&
          std::chrono::duration<double>(Clock::now() - last_message).count() > options.timeout_s) {
        err << "no message on " << options.topic << " for " << options.timeout_s << " s\n";
        return 1;
      }
      continue;
    }
    last_message = Clock::now();
    for (const ReceivedMessage& m : batch) {
      if (m.topic != options.topic) continue;  // a longer topic with the same prefix
      if (const std::optional<std::string> problem = ValidateMessage(m.body)) {
        ++bad;
        err << "! " << m.topic << ": dropped a bad message (" << m.body.size()
            << " bytes): " << *problem << "\n";
        continue;
      }
      const nlohmann::json message = MessageToJson(m.body);
      if (options.json) {
        out << nlohmann::json{{"topic", m.topic},
                              {"receive_mono_ns", m.receive_mono_ns},
                              {"message", message}}
                   .dump()
            << "\n";
      } else {
        out << "--- " << m.topic << "\n";
        PrintValue(out, message, 0, options.full_arrays);
      }
      out.flush();
      if (options.count >= 0 && ++printed >= options.count) break;
    }
  }
  if (bad > 0) err << bad << " bad message(s) dropped\n";
  return 0;
}

int RunTopicHz(zmq::context_t& context, const HzOptions& options, const StopRequested& stop,
               std::ostream& out, std::ostream& err) {
  Subscriber sub = Listen(context, options.endpoints, {options.topic}, 100000);
  RateMeter meter(static_cast<int64_t>(options.window_s * 1e9));
  const auto start = Clock::now();
  auto next_report = start + std::chrono::seconds(1);
  uint64_t bad = 0;
  while (!stop()) {
    if (options.duration_s > 0 &&
        std::chrono::duration<double>(Clock::now() - start).count() >= options.duration_s) {
      break;
    }
    if (std::optional<ReceivedMessage> m = sub.Receive(kPollSlice)) {
      if (m->topic != options.topic) continue;
      try {
        const wire::Envelope envelope = wire::PeekEnvelope(m->body);
        meter.Add(m->receive_mono_ns, &envelope, m->topic);
      } catch (const DecodeError&) {
        ++bad;
        meter.Add(m->receive_mono_ns, nullptr, m->topic);
      }
    }
    if (Clock::now() >= next_report) {
      next_report += std::chrono::seconds(1);
      const RateStats s = meter.Compute(MonotonicNs());
      char line[256];
      std::snprintf(
          line, sizeof(line),
          "%s: %.2f Hz  interval %.2f ms (min %.2f, max %.2f, jitter %.2f)  window %llu"
          "  lost %llu  reordered %llu  restarts %llu  total %llu\n",
          options.topic.c_str(), s.rate_hz, s.mean_interval_ms, s.min_interval_ms,
          s.max_interval_ms, s.jitter_ms, static_cast<unsigned long long>(s.messages),
          static_cast<unsigned long long>(s.lost), static_cast<unsigned long long>(s.out_of_order),
          static_cast<unsigned long long>(s.restarts), static_cast<unsigned long long>(s.total));
      out << (s.total == 0 ? options.topic + ": no messages yet\n" : std::string(line));
      out.flush();
    }
  }
  if (bad > 0) err << bad << " message(s) without a readable envelope\n";
  return 0;
}

int RunTopicList(zmq::context_t& context, const ListOptions& options, const StopRequested& stop,
                 std::ostream& out, std::ostream& err) {
  Subscriber sub = Listen(context, options.endpoints, {}, 100000);
  struct Seen {
    std::string type = "?";
    uint64_t count = 0;
  };
  std::map<std::string, Seen> topics;
  std::map<std::string, NodeStatus> nodes;  // by node name, latest heartbeat
  const auto start = Clock::now();
  while (!stop() &&
         std::chrono::duration<double>(Clock::now() - start).count() < options.duration_s) {
    std::optional<ReceivedMessage> m = sub.Receive(kPollSlice);
    if (!m) continue;
    Seen& seen = topics[m->topic];
    ++seen.count;
    try {
      seen.type = wire::PeekEnvelope(m->body).type;
      if (seen.type == NodeStatus::kType) {
        NodeStatus status = DecodeNodeStatus(m->body);
        nodes[status.node] = std::move(status);
      }
    } catch (const DecodeError& e) {
      err << "! " << m->topic << ": " << e.what() << "\n";
    }
  }
  // Topics announced in heartbeats but silent during the listening time are listed too.
  std::map<std::string, const NodeStatus*> publisher;
  for (const auto& [name, status] : nodes) {
    for (const std::string& topic : status.topics) {
      publisher[topic] = &status;
      topics.try_emplace(topic);
    }
  }
  if (topics.empty()) {
    out << "no topics seen in " << options.duration_s << " s on:";
    for (const std::string& e : options.endpoints) out << " " << e;
    out << "\n";
    return 0;
  }
  char line[512];
  std::snprintf(line, sizeof(line), "%-24s %-18s %9s  %s\n", "TOPIC", "TYPE", "RATE", "PUBLISHER");
  out << line;
  for (const auto& [topic, seen] : topics) {
    const auto p = publisher.find(topic);
    const std::string who = p == publisher.end()
                                ? "?"
                                : p->second->node + " (pid " + std::to_string(p->second->pid) +
                                      ", " + NodeStateName(p->second->state) + ", " +
                                      p->second->endpoint + ")";
    char rate[32];
    std::snprintf(rate, sizeof(rate), "%.1f Hz",
                  static_cast<double>(seen.count) / options.duration_s);
    std::snprintf(line, sizeof(line), "%-24s %-18s %9s  %s\n", topic.c_str(), seen.type.c_str(),
                  rate, who.c_str());
    out << line;
  }
  return 0;
}

}  // namespace kinema::msgs
