// Publish -> receive latency and throughput of SmplFrame streams over the ZeroMQ transport, on
// ipc and tcp loopback, as JSON (stdout, or --out FILE):
//
//  * latency: --streams streams at --rate Hz each (default 16 x 30 Hz = 480 frames/s) for
//    --seconds per run, --repetitions runs per transport, paced two ways: "interleaved" (one
//    frame every 1/480 s) and "burst" (all 16 streams' frames together every 1/30 s, the worst
//    case for queueing). The publisher stamps t_mono_ns with the steady clock, encodes and
//    publishes; latency is the subscriber's receive_mono_ns (taken as the message leaves the
//    socket, before decoding) minus the stamp. Target: p99 <= 1 ms.
//  * throughput: frames as fast as the subscriber takes them, for --throughput-seconds. The
//    publisher never runs more than --window frames ahead of the subscriber, so none is lost at
//    the high-water mark and the rate is sustainable (msgs/s, and MB/s of topic + body). Frames
//    are pre-encoded and not decoded: this is the transport alone.
//
// Publisher (main thread) and subscriber (a second thread) have a zmq::context_t each, as two
// nodes would. Start-up waits for the subscription (Publisher::WaitForSubscribers), never a
// sleep; the publisher processes subscription events in its loop so that ZeroMQ's view of the
// queues stays fresh (msgs/transport.h). Medians are over the repetitions; every run is listed.
//
//   build/bench/transport_latency --out latency.json [--seconds 10] [--repetitions 3]
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "bench/median.h"
#include "bench/sample_messages.h"
#include "msgs/clock.h"
#include "msgs/decode_error.h"
#include "msgs/topics.h"
#include "msgs/transport.h"

namespace kinema::bench {
namespace {

using Clock = std::chrono::steady_clock;
using json = nlohmann::json;

struct Options {
  double seconds = 10.0;            // duration of each latency run, s
  int repetitions = 3;              // runs per transport and pacing (medians over them)
  int streams = 16;                 // concurrent SmplFrame streams
  double rate_hz = 30.0;            // frames per second of each stream
  double throughput_seconds = 3.0;  // duration of each throughput run, s
  int window = 256;                 // frames the throughput publisher may run ahead
  std::vector<std::string> transports = {"ipc", "tcp"};
  std::vector<std::string> pacings = {"interleaved", "burst"};
  std::string out;  // JSON file; empty = stdout
};

constexpr auto kHandshakeTimeout = std::chrono::seconds(5);
constexpr auto kDrainTimeout = std::chrono::seconds(1);  // after the last publication
constexpr uint64_t kPoses = 64;                          // distinct walk frames cycled through
constexpr uint64_t kProcessEvery = 32;  // throughput run: frames between command processing

std::string IpcDirectory() { return "/tmp/kinema-bench-" + std::to_string(::getpid()); }

std::string BindEndpoint(const std::string& transport) {
  if (transport == "ipc") return "ipc://" + IpcDirectory() + "/latency.pub";
  if (transport == "tcp") return "tcp://127.0.0.1:*";
  throw std::invalid_argument("transport \"" + transport + "\": expected ipc or tcp");
}

// A publisher and a subscriber connected to it, the subscription confirmed.
struct Link {
  zmq::context_t publisher_context;
  zmq::context_t subscriber_context;
  msgs::Publisher publisher;
  msgs::Subscriber subscriber;

  explicit Link(const std::string& transport)
      : publisher(publisher_context, {BindEndpoint(transport)}),
        subscriber(subscriber_context,
                   {{publisher.endpoint()}, {std::string(msgs::kSmplFrameTopic)}}) {
    if (!publisher.WaitForSubscribers(msgs::kSmplFrameTopic, 1, kHandshakeTimeout)) {
      throw std::runtime_error("no subscription reached " + publisher.endpoint() + " in 5 s");
    }
  }
};

// Receives on `link` in a new thread until `done` is set and `expected` messages arrived, or
// until kDrainTimeout after `done` found the queue empty. `on_message` sees each message.
template <typename OnMessage>
std::thread StartReader(Link& link, const std::atomic<uint64_t>& expected,
                        const std::atomic<bool>& done, OnMessage on_message) {
  return std::thread([&link, &expected, &done, on_message]() mutable {
    uint64_t received = 0;
    std::optional<Clock::time_point> drain_deadline;
    while (!done.load() || received < expected.load()) {
      std::optional<msgs::ReceivedMessage> m =
          link.subscriber.Receive(std::chrono::milliseconds(50));
      if (m) {
        ++received;
        on_message(*m);
        continue;
      }
      if (!done.load()) continue;
      if (!drain_deadline) drain_deadline = Clock::now() + kDrainTimeout;
      if (Clock::now() > *drain_deadline) break;
    }
  });
}

double Percentile(const std::vector<int64_t>& sorted, double p) {
  if (sorted.empty()) return std::nan("");
  const size_t rank = static_cast<size_t>(std::ceil(p * static_cast<double>(sorted.size())));
  return static_cast<double>(sorted[std::clamp<size_t>(rank, 1, sorted.size()) - 1]);
}

// One latency run: `batch` frames (one per stream, round robin) every batch/(streams*rate) s.
json RunLatency(const std::string& transport, int batch, const Options& o) {
  Link link(transport);
  const auto total = static_cast<uint64_t>(std::llround(o.seconds * o.rate_hz * o.streams));
  std::atomic<uint64_t> expected{total};
  std::atomic<bool> done{false};
  std::vector<int64_t> latencies;
  latencies.reserve(total);
  uint64_t decode_errors = 0;
  std::thread reader = StartReader(link, expected, done, [&](const msgs::ReceivedMessage& m) {
    try {
      latencies.push_back(m.receive_mono_ns - msgs::DecodeSmplFrame(m.body).t_mono_ns);
    } catch (const msgs::DecodeError&) {
      ++decode_errors;
    }
  });

  std::vector<msgs::SmplFrame> poses;
  for (uint64_t i = 0; i < kPoses; ++i) poses.push_back(WalkFrame(i));
  std::vector<std::string> names;
  for (int s = 0; s < o.streams; ++s) names.push_back("stream-" + std::to_string(s));
  const auto period = std::chrono::nanoseconds(
      std::llround(1e9 * batch / (o.rate_hz * static_cast<double>(o.streams))));
  const Clock::time_point start = Clock::now();
  Clock::time_point next = start;
  uint64_t seq = 0;
  while (seq < total) {
    for (int b = 0; b < batch && seq < total; ++b, ++seq) {
      const uint64_t frame = seq / static_cast<uint64_t>(o.streams);
      msgs::SmplFrame f = poses[frame % kPoses];
      f.stream = names[seq % names.size()];
      f.seq = seq;
      f.frame = frame;
      f.t_mono_ns = msgs::MonotonicNs();
      link.publisher.Publish(msgs::kSmplFrameTopic, msgs::Encode(f));
    }
    link.publisher.ProcessSubscriptions();
    next += period;
    std::this_thread::sleep_until(next);
  }
  const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
  done = true;
  reader.join();

  std::sort(latencies.begin(), latencies.end());
  double sum = 0;
  for (int64_t l : latencies) sum += static_cast<double>(l);
  const auto us = [](double ns) { return ns / 1e3; };
  return {{"published", link.publisher.published()},
          {"received", link.subscriber.received()},
          {"lost", link.publisher.published() - link.subscriber.received()},
          {"decode_errors", decode_errors},
          {"seconds", elapsed},
          {"p50_us", us(Percentile(latencies, 0.50))},
          {"p90_us", us(Percentile(latencies, 0.90))},
          {"p99_us", us(Percentile(latencies, 0.99))},
          {"max_us", us(latencies.empty() ? std::nan("") : latencies.back())},
          {"mean_us", us(latencies.empty() ? std::nan("") : sum / latencies.size())}};
}

// One throughput run: pre-encoded frames, at most `window` in flight.
json RunThroughput(const std::string& transport, const Options& o) {
  Link link(transport);
  std::vector<std::string> bodies;
  for (uint64_t i = 0; i < kPoses; ++i) bodies.push_back(msgs::Encode(WalkFrame(i)));
  std::atomic<uint64_t> expected{UINT64_MAX};
  std::atomic<bool> done{false};
  std::atomic<uint64_t> received{0};
  uint64_t bytes = 0;
  int64_t last_ns = 0;
  std::thread reader = StartReader(link, expected, done, [&](const msgs::ReceivedMessage& m) {
    bytes += m.topic.size() + m.body.size();
    last_ns = m.receive_mono_ns;
    received.fetch_add(1, std::memory_order_release);
  });

  const int64_t start_ns = msgs::MonotonicNs();
  const auto deadline = Clock::now() + std::chrono::duration<double>(o.throughput_seconds);
  uint64_t published = 0;
  while (Clock::now() < deadline) {
    while (published - received.load(std::memory_order_acquire) >=
               static_cast<uint64_t>(o.window) &&
           Clock::now() < deadline + kDrainTimeout) {  // (a lost frame would stall the window)
      link.publisher.ProcessSubscriptions();           // keeps ZeroMQ's view of the queue current
      std::this_thread::yield();
    }
    link.publisher.Publish(msgs::kSmplFrameTopic, bodies[published % kPoses]);
    // ZeroMQ learns that the subscriber drained its queue only when this socket processes
    // commands; left to send() alone (about once a millisecond), its stale view overflows the
    // HWM at this rate and drops frames although the window holds fewer than the HWM.
    if (++published % kProcessEvery == 0) link.publisher.ProcessSubscriptions();
  }
  expected = published;
  done = true;
  reader.join();

  const double seconds = static_cast<double>(last_ns - start_ns) / 1e9;
  const uint64_t n = received.load();
  return {{"published", published},
          {"received", n},
          {"lost", published - n},
          {"seconds", seconds},
          {"msgs_per_s", static_cast<double>(n) / seconds},
          {"MB_per_s", static_cast<double>(bytes) / seconds / 1e6}};
}

// {"median": {key: median over runs}, "runs": [...]} for the given numeric keys.
json Summarize(const json& runs, const std::vector<std::string>& keys) {
  json median;
  for (const std::string& key : keys) {
    std::vector<double> values;
    for (const json& run : runs) values.push_back(run.at(key).get<double>());
    median[key] = kinema::bench::Median(values);
  }
  uint64_t lost = 0;
  for (const json& run : runs) lost += run.at("lost").get<uint64_t>();
  median["lost_total"] = lost;
  return {{"median", median}, {"runs", runs}};
}

json Run(const Options& o) {
  json report = {{"tool", "transport_latency"},
                 {"config",
                  {{"seconds", o.seconds},
                   {"repetitions", o.repetitions},
                   {"streams", o.streams},
                   {"rate_hz", o.rate_hz},
                   {"throughput_seconds", o.throughput_seconds},
                   {"window", o.window},
                   {"message_bytes", msgs::Encode(WalkFrame(0)).size()},
                   {"hardware_threads", std::thread::hardware_concurrency()}}},
                 {"latency", json::array()},
                 {"throughput", json::array()}};
  for (const std::string& transport : o.transports) {
    for (const std::string& pacing : o.pacings) {
      if (pacing != "interleaved" && pacing != "burst") {
        throw std::invalid_argument("pacing \"" + pacing + "\": expected interleaved or burst");
      }
      const int batch = pacing == "burst" ? o.streams : 1;
      json runs = json::array();
      for (int r = 0; r < o.repetitions; ++r) runs.push_back(RunLatency(transport, batch, o));
      json entry = Summarize(runs, {"p50_us", "p90_us", "p99_us", "max_us", "mean_us"});
      entry["transport"] = transport;
      entry["pacing"] = pacing;
      entry["msgs_per_s"] = o.rate_hz * o.streams;
      entry["target_p99_us"] = 1000.0;
      entry["meets_target"] = entry["median"]["p99_us"].get<double>() <= 1000.0 &&
                              entry["median"]["lost_total"].get<uint64_t>() == 0;
      report["latency"].push_back(entry);
    }
    json runs = json::array();
    for (int r = 0; r < o.repetitions; ++r) runs.push_back(RunThroughput(transport, o));
    json entry = Summarize(runs, {"msgs_per_s", "MB_per_s"});
    entry["transport"] = transport;
    report["throughput"].push_back(entry);
  }
  return report;
}

}  // namespace
}  // namespace kinema::bench

int main(int argc, char** argv) {
  kinema::bench::Options o;
  CLI::App app("Publish -> receive latency and throughput of SmplFrame streams (JSON)");
  app.add_option("--out", o.out, "write the JSON here instead of stdout");
  app.add_option("--seconds", o.seconds, "duration of each latency run, s")
      ->check(CLI::PositiveNumber);
  app.add_option("--repetitions", o.repetitions, "runs per case (medians over them)")
      ->check(CLI::PositiveNumber);
  app.add_option("--streams", o.streams, "concurrent streams")->check(CLI::PositiveNumber);
  app.add_option("--rate", o.rate_hz, "frames per second per stream")->check(CLI::PositiveNumber);
  app.add_option("--throughput-seconds", o.throughput_seconds, "duration of a throughput run, s")
      ->check(CLI::PositiveNumber);
  app.add_option("--window", o.window, "frames in flight in the throughput run")
      ->check(CLI::PositiveNumber);
  app.add_option("--transports", o.transports, "ipc, tcp")->delimiter(',');
  app.add_option("--pacing", o.pacings, "interleaved, burst")->delimiter(',');
  CLI11_PARSE(app, argc, argv);
  int status = 0;
  try {
    const std::string text = kinema::bench::Run(o).dump(2) + "\n";
    if (o.out.empty()) {
      std::cout << text;
    } else {
      std::ofstream(o.out) << text;
    }
  } catch (const std::exception& e) {
    std::cerr << "transport_latency: error: " << e.what() << "\n";
    status = 1;
  }
  std::filesystem::remove_all(kinema::bench::IpcDirectory());
  return status;
}
