// prompt_encoding_bench: whether encoding a prompt with sentence-T5 at sentence-t5-xxl's size
// holds up the frames of a running stream, in the real generation node.
//
// kinema_generation runs the published-size MotionStreamer (random weights) with the
// sentence-t5 text encoder on sentence_t5_bench's random sentence-t5-xxl folder (write it first:
// build/bench/sentence_t5_bench), the table of bench/random_bench_model.h as its cache, a preset
// and real-time pacing. Stream "a" plays a cached prompt throughout. Three phases of --phase-s
// seconds each: "a" alone; then every --every-s seconds a second client starts stream "b" with
// a prompt no table holds (so it is encoded) and stops it at once; then the same with cached
// prompts (nothing to encode), which isolates the encoding. Each phase starts "a" afresh and
// measures --phase-s seconds after a 2 s warm-up (a stream whose context is still short, which
// the published-size model at the preset serves in real time on two cores), --rounds times.
// Each phase reports the node's underruns and late publishes in the window (from its status,
// sent every 0.5 s; medians over the rounds), the frames of "a" received per second and the
// start replies' latency (the encoding is in it; one prompt at a time, the next --every-s after
// the last reply). Also the node's peak resident memory. Prints JSON.
//
//   cmake --build build --target prompt_encoding_bench
//   build/bench/prompt_encoding_bench > docs/benchmarks/prompt_encoding_bench.json
#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "bench/child_process.h"
#include "bench/median.h"
#include "bench/random_bench_model.h"
#include "model/model_config.h"
#include "model/random_model.h"
#include "msgs/motion_command.h"
#include "msgs/node_status.h"
#include "msgs/smpl_frame.h"
#include "msgs/transport.h"

namespace {

using namespace kinema;  // NOLINT: a benchmark main
using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

constexpr char kCached[] = "a person walks forward";

// Prompts no table holds, each different (a phase must encode every one).
std::string NovelPrompt(int i) {
  static const char* const kVerbs[] = {"hops", "strolls", "spins", "kneels", "waves", "sidesteps"};
  static const char* const kHow[] = {"slowly",         "twice",      "to the left",
                                     "with both arms", "cheerfully", "backwards"};
  return std::string("Someone ") + kVerbs[i % 6] + " " + kHow[(i / 6) % 6] + ", then pauses for " +
         std::to_string(i + 2) + " heartbeats.";
}

double PeakRssGiB(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("VmHWM:", 0) == 0) return std::stod(line.substr(6)) / (1024.0 * 1024.0);
  }
  return 0.0;
}

struct Counters {
  uint64_t underruns = 0, late_publishes = 0;
};

class Client {
 public:
  Client(zmq::context_t& context, const std::string& dir)
      : commands_(context, "ipc://" + dir + "/cmd"),
        topics_(context, {{"ipc://" + dir + "/pub"}, {"motion/smpl", "generation/status"}}) {}

  // Sends `command` once (a resent request would be encoded again) and waits for the reply as
  // long as an encoding may take; the reply and its latency in seconds.
  std::pair<msgs::CommandReply, double> Send(const msgs::MotionCommand& command) {
    const auto start = Clock::now();
    if (auto reply = commands_.Request(msgs::Encode(command), std::chrono::minutes(2))) {
      return {msgs::DecodeCommandReply(*reply),
              std::chrono::duration<double>(Clock::now() - start).count()};
    }
    throw std::runtime_error("the generation node does not answer");
  }
  // Receives for `duration`: counts frames of "a", keeps the newest status counters.
  void Pump(Clock::duration duration) {
    const auto end = Clock::now() + duration;
    while (Clock::now() < end) {
      auto message = topics_.Receive(milliseconds(10));
      if (!message) continue;
      if (message->topic == "generation/status") {
        const msgs::NodeStatus status = msgs::DecodeNodeStatus(message->body);
        const auto& extra = status.counters.extra;
        if (extra.count("underruns")) counters.underruns = extra.at("underruns");
        if (extra.count("late_publishes")) counters.late_publishes = extra.at("late_publishes");
        statuses_seen = true;
      } else if (msgs::DecodeSmplFrame(message->body).stream == "a") {
        ++frames_a;
      }
    }
  }

  Counters counters;
  uint64_t frames_a = 0;
  bool statuses_seen = false;

 private:
  msgs::CommandClient commands_;
  msgs::Subscriber topics_;
};

msgs::MotionCommand Command(const std::string& stream, msgs::CommandAction action,
                            const std::string& text) {
  msgs::MotionCommand c;
  c.stream = stream;
  c.action = action;
  c.text = text;
  return c;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"sentence-T5 prompts encoded while a stream plays: underruns in the real node"};
  std::string dir = (std::filesystem::temp_directory_path() / "kinema_bench").string();
  std::string preset = "ddpm25-bf16";
  double phase_s = 8.0, every_s = 2.0;
  int encoder_threads = 0, rounds = 3;
  app.add_option("--dir", dir, "where the random models are (sentence_t5_bench's --dir)");
  app.add_option("--preset", preset, "the sampling preset of the node");
  app.add_option("--phase-s", phase_s, "seconds per phase")->check(CLI::PositiveNumber);
  app.add_option("--every-s", every_s, "seconds between prompts")->check(CLI::PositiveNumber);
  app.add_option("--encoder-threads", encoder_threads, "text_encoder.threads (0 = all cores)");
  app.add_option("--rounds", rounds, "each phase this many times")->check(CLI::PositiveNumber);
  CLI11_PARSE(app, argc, argv);

  const std::string st5 = dir + "/sentence_t5_xxl_float16";
  if (!std::filesystem::exists(st5)) {
    std::fprintf(stderr, "no %s: run build/bench/sentence_t5_bench --dir %s first\n", st5.c_str(),
                 dir.c_str());
    return 1;
  }
  const std::string table_model = bench::RandomBenchModel("published", dir, kCached);
  model::ModelBundle bundle = model::LoadModelBundle(table_model);
  model::TextEncoderConfig encoder{"sentence-t5", st5, bundle.text_encoder.path, encoder_threads};
  const std::string run = dir + "/prompt_encoding_run";
  std::filesystem::create_directories(run);
  const std::string model_path = run + "/model.yaml";
  std::ofstream(model_path) << model::ModelConfigYaml(bundle.config, bundle.files, encoder);

  bench::ChildProcess node(
      {KINEMA_GENERATION_BIN, "--model", model_path, "--threads", "2", "--preset", preset, "--set",
       "node.pub_endpoint=ipc://" + run + "/pub", "--set",
       "node.command_endpoint=ipc://" + run + "/cmd", "--set", "node.heartbeat_period_s=0.5"},
      run + "/node.log");
  zmq::context_t context(1);
  Client client(context, run);
  const auto load_start = Clock::now();
  while (!client.statuses_seen && node.Running() &&
         Clock::now() - load_start < std::chrono::minutes(5)) {
    client.Pump(milliseconds(200));
  }
  if (!client.statuses_seen) {
    std::fprintf(stderr, "the node did not start; see %s/node.log\n", run.c_str());
    return 1;
  }
  nlohmann::ordered_json out;
  out["what"] = "sentence-t5-xxl prompts encoded while stream a plays, published-size model";
  out["preset"] = preset;
  out["encoder_threads"] = encoder_threads;
  out["node_start_s"] = std::chrono::duration<double>(Clock::now() - load_start).count();
  out["node_rss_GiB_after_load"] = PeakRssGiB(node.pid());

  msgs::MotionCommand start_a = Command("a", msgs::CommandAction::kStart, kCached);
  start_a.seed = 1;
  start_a.max_duration = static_cast<float>(phase_s + 10.0);
  int novel = 0;
  for (const std::string phase : {"alone", "novel_prompts", "cached_prompts"}) {
    std::vector<double> underruns, late, fps, latency;
    int accepted = 0;
    for (int round = 0; round < rounds; ++round) {
      if (!client.Send(start_a).first.accepted) return 1;  // a fresh "a" (it replaces the last)
      client.Pump(std::chrono::seconds(2));
      // The prompts go from a thread of their own (with its own socket), one after the other
      // from the window's start, while this one counts: the window is phase_s long however
      // long an encoding takes, and "a" stays young enough to be served in real time.
      std::atomic<bool> window_over{false};
      std::mutex latency_mutex;
      std::thread sender([&, first = novel] {
        if (phase == "alone") return;
        Client own(context, run);
        for (int i = first; !window_over; ++i) {
          const std::string text = phase == "novel_prompts" ? NovelPrompt(i) : kCached;
          // "a" takes the node's whole capacity, so "b" is refused at capacity after its
          // prompt was encoded: the phase measures the encoding, not a second stream.
          const auto [reply, seconds] = own.Send(Command("b", msgs::CommandAction::kStart, text));
          {
            const std::lock_guard<std::mutex> lock(latency_mutex);
            latency.push_back(seconds);
            if (reply.accepted) ++accepted;
          }
          if (reply.accepted) own.Send(Command("b", msgs::CommandAction::kStop, ""));
          const auto next = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                               std::chrono::duration<double>(every_s));
          while (!window_over && Clock::now() < next) std::this_thread::sleep_for(milliseconds(20));
        }
      });
      const Counters before = client.counters;
      const uint64_t frames_before = client.frames_a;
      client.Pump(
          std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(phase_s)));
      const Counters after = client.counters;
      fps.push_back((client.frames_a - frames_before) / phase_s);
      window_over = true;
      sender.join();
      novel += 100;  // the next round's prompts are new too
      underruns.push_back(static_cast<double>(after.underruns - before.underruns));
      late.push_back(static_cast<double>(after.late_publishes - before.late_publishes));
    }
    nlohmann::ordered_json p;
    p["seconds"] = phase_s;
    p["rounds"] = rounds;
    p["underruns_median"] = bench::Median(underruns);
    p["late_publishes_median"] = bench::Median(late);
    p["frames_a_per_s_median"] = bench::Median(fps);
    p["prompts"] = latency.size();
    p["prompts_accepted"] = accepted;
    p["start_reply_s_median"] = latency.empty() ? 0.0 : bench::Median(latency);
    out[phase] = p;
    std::fprintf(stderr, "%s: %s\n", phase.c_str(), p.dump().c_str());
  }
  out["node_peak_rss_GiB"] = PeakRssGiB(node.pid());
  out["node_peak_rss_GiB_target"] = 16;
  node.Stop();
  std::printf("%s\n", out.dump(2).c_str());
  return 0;
}
