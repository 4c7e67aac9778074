// The web console's bridge: how long a robot/frame takes to reach the pages, with one page and
// with ten (one of them slow), as JSON (stdout, or --out FILE).
//
// A real kinema_web process (the G1: 30 bodies per pose) is fed by this program, which publishes
// the robot description and robot frames at 30 fps on the retarget endpoint, stamping each
// frame's publication time (steady clock). Pages are WebSocket clients here (Boost.Beast): the
// latency of a pose is its arrival at a page minus its frame's publication, so it holds the
// ZeroMQ hop and the bridge (decode, forward kinematics, encode, the page's outbox, the socket).
// In the ten-page runs, nine pages read everything and one reads ten messages a second (a third
// of the frames) through a small receive window: the bridge must skip poses for it (newer ones
// replace those it has not taken), not queue them, and the others must not wait for it. (How
// old the poses it gets are depends on the client's own buffering, not measured here.) Each
// figure is the median over --repetitions runs of --seconds each.
//
//   build/bench/web_bench --out docs/benchmarks/web_bench.json
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <random>
#include <thread>
#include <vector>

#include "msgs/clock.h"
#include "msgs/robot_description.h"
#include "msgs/topics.h"
#include "msgs/transport.h"
#include "retarget/robot_model.h"
#include "tests/support/child_process.h"

namespace kinema::bench {
namespace {

namespace beast = boost::beast;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;
using Clock = std::chrono::steady_clock;
using json = nlohmann::json;

struct Options {
  double seconds = 10.0;
  int repetitions = 3;
  int pages = 10;
  double slow_page_period_s = 0.1;  // the slow page reads one message per period
  std::string out;
};

int64_t Now() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch())
      .count();
}

double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const size_t i = std::min(v.size() - 1, static_cast<size_t>(p * static_cast<double>(v.size())));
  return v[i];
}

double Median(std::vector<double> v) { return Percentile(std::move(v), 0.5); }

// One page: reads every message; for each robot_pose, records its latency from the frame's
// publication (`sent_ns[frame]`).
class Page {
 public:
  Page(int port, const std::vector<std::atomic<int64_t>>& sent_ns, double read_period_s)
      : sent_ns_(sent_ns), read_period_s_(read_period_s), ws_(ioc_) {
    tcp::resolver resolver(ioc_);
    if (read_period_s_ > 0) {
      // A slow page on a slow link: a small receive window, so that what it does not read
      // backs up into the bridge rather than into this machine's large loopback buffers.
      ws_.next_layer().open(tcp::v4());
      ws_.next_layer().set_option(net::socket_base::receive_buffer_size(4096));
    }
    net::connect(ws_.next_layer(), resolver.resolve("127.0.0.1", std::to_string(port)));
    ws_.handshake("127.0.0.1:" + std::to_string(port), "/ws");
    thread_ = std::thread([this] { Run(); });
  }
  ~Page() {
    stop_ = true;
    beast::error_code ec;
    ws_.next_layer().shutdown(tcp::socket::shutdown_both, ec);
    ws_.next_layer().close(ec);
    thread_.join();
  }
  std::vector<double> latencies_ms() const { return latencies_ms_; }
  uint64_t poses() const { return poses_; }

 private:
  void Run() {
    beast::flat_buffer buffer;
    auto next_read = Clock::now();
    while (!stop_) {
      if (read_period_s_ > 0) {
        std::this_thread::sleep_until(next_read);
        next_read += std::chrono::duration_cast<Clock::duration>(
            std::chrono::duration<double>(read_period_s_));
      }
      {
        beast::error_code ec;
        ws_.read(buffer, ec);
        if (ec) {
          if (!stop_) std::cerr << "web_bench: a page's read ended: " << ec.message() << "\n";
          return;
        }
        const int64_t now = Now();
        const std::string bytes = beast::buffers_to_string(buffer.data());
        buffer.consume(buffer.size());
        uint32_t kind = 0, frame = 0;
        if (ws_.got_binary() && bytes.size() >= 12) {
          std::memcpy(&kind, bytes.data(), 4);
          std::memcpy(&frame, bytes.data() + 8, 4);
        }
        if (kind != 1 || frame == 0 || frame >= sent_ns_.size()) continue;  // frame 0: rest pose
        const int64_t sent = sent_ns_[frame].load();
        if (sent == 0) continue;
        ++poses_;
        latencies_ms_.push_back(1e-6 * static_cast<double>(now - sent));
      }
    }
  }

  const std::vector<std::atomic<int64_t>>& sent_ns_;
  double read_period_s_;
  net::io_context ioc_;
  websocket::stream<tcp::socket> ws_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::vector<double> latencies_ms_;
  std::atomic<uint64_t> poses_{0};
};

struct RunResult {
  double p50_ms = NAN, p95_ms = NAN, max_ms = NAN;  // over the pages that read everything
  double fast_pages_received_fraction = NAN;        // poses received / frames published
  double slow_page_received_fraction = NAN;
  uint64_t frames = 0;
};

// The port kinema_web logged ("serving http://127.0.0.1:PORT/"), or 0 when it did not in time.
int WaitForPort(testing::ChildProcess& web) {
  const std::string marker = "serving http://127.0.0.1:";
  const auto deadline = Clock::now() + std::chrono::seconds(20);
  while (Clock::now() < deadline && web.running()) {
    web.Drain();
    for (const std::string* text : {&web.stdout_text(), &web.stderr_text()}) {
      const size_t at = text->find(marker);
      if (at != std::string::npos) return std::atoi(text->c_str() + at + marker.size());
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return 0;
}

// Robot frames of a slow walk-like motion: every joint swings within its range.
msgs::RobotFrame Frame(const retarget::RobotModel& robot, uint64_t index) {
  msgs::RobotFrame f;
  f.stream = "bench";
  f.seq = index;
  f.frame = index;
  f.model_hash = robot.hash();
  f.root_position = {0.01f * static_cast<float>(index % 300), 0.0f, 0.8f};
  for (const retarget::RobotJoint& j : robot.joints()) {
    const double lo = j.limited ? j.lower : -1.0, hi = j.limited ? j.upper : 1.0;
    const double phase = 0.2 * static_cast<double>(index) + 0.1 * j.qpos_address;
    f.joint_positions.push_back(static_cast<float>(lo + (hi - lo) * (0.5 + 0.4 * std::sin(phase))));
    f.joint_velocities.push_back(0.0f);
  }
  return f;
}

RunResult RunOnce(const retarget::RobotModel& robot, const std::string& robot_path,
                  const std::string& web_bin, int pages, const Options& options, int repetition) {
  const std::string dir =
      "/tmp/kinema-web-bench-" + std::to_string(getpid()) + "-" + std::to_string(repetition);
  std::filesystem::create_directories(dir);
  zmq::context_t context;
  msgs::PublisherOptions pub_options;
  pub_options.endpoint = "ipc://" + dir + "/retarget.pub";
  msgs::Publisher publisher(context, pub_options);
  msgs::RobotDescription description = robot.Describe();
  publisher.PublishLatched(msgs::kRobotDescriptionTopic, msgs::Encode(description));

  testing::ChildProcess web({web_bin, "--robot", robot_path, "--set", "web.port=0", "--set",
                             "network.retarget_endpoint=" + pub_options.endpoint, "--set",
                             "network.generation_endpoint=ipc://" + dir + "/generation.pub",
                             "--set", "network.sim_endpoint=ipc://" + dir + "/sim.pub", "--set",
                             "network.command_endpoint=ipc://" + dir + "/generation.cmd", "--set",
                             "network.pub_endpoint=ipc://" + dir + "/web.pub"});
  const int port = WaitForPort(web);
  if (port == 0) throw std::runtime_error("kinema_web did not start: " + web.stderr_text());
  if (!publisher.WaitForSubscribers(msgs::kRobotFrameTopic, 1, std::chrono::seconds(10))) {
    throw std::runtime_error("kinema_web did not subscribe to robot/frame");
  }

  const uint64_t frames = static_cast<uint64_t>(options.seconds * 30.0);
  std::vector<std::atomic<int64_t>> sent_ns(frames + 1);
  std::vector<std::unique_ptr<Page>> readers;
  for (int i = 0; i < pages; ++i) {
    const bool slow = pages > 1 && i == pages - 1;
    readers.push_back(
        std::make_unique<Page>(port, sent_ns, slow ? options.slow_page_period_s : 0.0));
  }
  std::this_thread::sleep_for(std::chrono::seconds(1));  // the pages take in the scene first

  const auto period = std::chrono::microseconds(33333);
  auto next = Clock::now();
  for (uint64_t k = 1; k <= frames; ++k) {
    std::this_thread::sleep_until(next);
    next += period;
    msgs::RobotFrame f = Frame(robot, k);
    const std::string body = [&] {
      f.t_mono_ns = Now();
      return msgs::Encode(f);
    }();
    sent_ns[k] = Now();
    publisher.Publish(msgs::kRobotFrameTopic, body);
    publisher.ProcessSubscriptions();
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(500));  // the last ones arrive

  RunResult r;
  r.frames = frames;
  std::vector<double> latencies;
  uint64_t fast_poses = 0;
  const int fast = pages > 1 ? pages - 1 : 1;
  for (int i = 0; i < fast; ++i) {
    const std::vector<double> l = readers[i]->latencies_ms();
    latencies.insert(latencies.end(), l.begin(), l.end());
    fast_poses += readers[i]->poses();
  }
  r.p50_ms = Percentile(latencies, 0.5);
  r.p95_ms = Percentile(latencies, 0.95);
  r.max_ms = latencies.empty() ? NAN : *std::max_element(latencies.begin(), latencies.end());
  r.fast_pages_received_fraction =
      static_cast<double>(fast_poses) / static_cast<double>(fast * frames);
  if (pages > 1) {
    const Page& slow = *readers.back();
    r.slow_page_received_fraction = static_cast<double>(slow.poses()) / static_cast<double>(frames);
  }
  readers.clear();
  web.Signal(SIGTERM);
  web.Wait(std::chrono::seconds(10));
  std::filesystem::remove_all(dir);
  return r;
}

json Summarise(const std::vector<RunResult>& runs) {
  const auto median = [&](double RunResult::*field) {
    std::vector<double> v;
    for (const RunResult& r : runs) v.push_back(r.*field);
    return Median(v);
  };
  json j = {{"latency_p50_ms", median(&RunResult::p50_ms)},
            {"latency_p95_ms", median(&RunResult::p95_ms)},
            {"latency_max_ms", median(&RunResult::max_ms)},
            {"pages_received_fraction", median(&RunResult::fast_pages_received_fraction)}};
  if (!std::isnan(runs.front().slow_page_received_fraction)) {
    j["slow_page_received_fraction"] = median(&RunResult::slow_page_received_fraction);
  }
  return j;
}

}  // namespace
}  // namespace kinema::bench

int main(int argc, char** argv) {
  using namespace kinema;  // NOLINT: a main
  bench::Options options;
  CLI::App app("The web console's bridge latency with one and with ten pages (JSON).");
  app.add_option("--seconds", options.seconds, "duration of each run, s");
  app.add_option("--repetitions", options.repetitions, "runs per case (medians over them)");
  app.add_option("--pages", options.pages, "pages of the many-pages case (one of them slow)");
  app.add_option("--out", options.out, "JSON file (default: stdout)");
  CLI11_PARSE(app, argc, argv);
  try {
    const std::string robot_path =
        std::string(KINEMA_SOURCE_DIR) + "/assets/robots/unitree_g1/g1.xml";
    const retarget::RobotModel robot = retarget::RobotModel::Load(robot_path);
    std::vector<bench::RunResult> one, many;
    for (int r = 0; r < options.repetitions; ++r) {
      one.push_back(bench::RunOnce(robot, robot_path, KINEMA_WEB_BIN, 1, options, 2 * r));
      many.push_back(
          bench::RunOnce(robot, robot_path, KINEMA_WEB_BIN, options.pages, options, 2 * r + 1));
    }
    bench::json out = {{"benchmark", "web_bench"},
                       {"robot", robot.name()},
                       {"seconds_per_run", options.seconds},
                       {"repetitions", options.repetitions},
                       {"one_page", bench::Summarise(one)},
                       {"pages", options.pages},
                       {"many_pages", bench::Summarise(many)}};
    if (options.out.empty()) {
      std::cout << out.dump(2) << "\n";
    } else {
      std::ofstream(options.out) << out.dump(2) << "\n";
    }
  } catch (const std::exception& e) {
    std::cerr << "web_bench: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
