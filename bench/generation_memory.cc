// generation_memory: the generation service's resident memory around streams, in-process.
//
// Loads a model, builds the service as the node does (in real time, with its calibration), and
// measures the process's resident set size (VmRSS) before any stream, at the peak while
// --streams streams run for --seconds, and after they were stopped and have ended (once the
// generation thread, idle, has given the memory back), for --cycles cycles; and the anonymous
// part of it (RssAnon: heap and stacks, without the library code first run by the streams).
// Writes JSON.
//
//   cmake --build build --target generation_memory
//   build/bench/generation_memory --model assets/models/default/model.yaml --streams 8
//   build/bench/generation_memory --random small --pacing realtime
#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "bench/random_bench_model.h"
#include "model/generation/generation_service.h"
#include "model/random_model.h"
#include "model/torch/motionstreamer.h"
#include "msgs/runtime/program.h"

namespace {

using namespace kinema::model;  // NOLINT: a benchmark main
namespace msgs = kinema::msgs;
using Clock = std::chrono::steady_clock;

const char kPrompt[] = "a person walks forward";

// A field of /proc/self/status in kB (VmRSS: resident; RssAnon: its anonymous part, the heap
// and stacks; RssFile: mapped files, e.g. library code as it is first run), in MiB.
double StatusMiB(const std::string& field) {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(field + ":", 0) == 0) return std::stod(line.substr(field.size() + 1)) / 1024.0;
  }
  throw std::runtime_error("no " + field + " in /proc/self/status");
}

double ResidentMiB() { return StatusMiB("VmRSS"); }

msgs::MotionCommand Command(const std::string& id, msgs::CommandAction action, uint64_t seed) {
  msgs::MotionCommand c;
  c.stream = id;
  c.action = action;
  if (action == msgs::CommandAction::kStart) {
    c.text = kPrompt;
    c.seed = seed;
  }
  return c;
}

// Pumps `service` as a node's loop does for `seconds`, or until `done`; the largest RSS seen.
template <typename Done>
double PumpFor(GenerationService& service, double seconds, Done done, int64_t* frames) {
  double peak = ResidentMiB();
  const auto end = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                      std::chrono::duration<double>(seconds));
  auto next_sample = Clock::now();
  while (Clock::now() < end && !done()) {
    const auto next = service.PumpFrames(Clock::now(), [&](msgs::SmplFrame&) { ++*frames; });
    if (Clock::now() >= next_sample) {
      peak = std::max(peak, ResidentMiB());
      next_sample = Clock::now() + std::chrono::milliseconds(20);
    }
    std::this_thread::sleep_until(std::min(next, Clock::now() + std::chrono::milliseconds(1)));
  }
  return std::max(peak, ResidentMiB());
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("The generation service's resident memory before, during and after streams (JSON).");
  std::string model_path, random = "small", dir = "/tmp/kinema-generation-bench", pacing = "batch";
  int threads = 2, streams = 8, cycles = 3;
  double seconds = 10, settle = 1;
  app.add_option("--model", model_path, "model config file (instead of --random)");
  app.add_option("--random", random, "random weights at these sizes: small or default")
      ->check(CLI::IsMember({"small", "default"}));
  app.add_option("--dir", dir, "where random weights are written");
  app.add_option("--threads", threads, "LibTorch intra-op threads")->check(CLI::PositiveNumber);
  app.add_option("--streams", streams, "concurrent streams per cycle")->check(CLI::PositiveNumber);
  app.add_option("--seconds", seconds, "how long they run, s")->check(CLI::PositiveNumber);
  app.add_option("--cycles", cycles, "cycles of start, run, stop")->check(CLI::PositiveNumber);
  app.add_option("--settle", settle, "idle time before each measurement of the baseline, s")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--pacing", pacing,
                 "batch (as fast as generated: every stream admitted) or realtime (as the node)")
      ->check(CLI::IsMember({"batch", "realtime"}));
  return msgs::RunProgram("generation_memory", app, argc, argv, [&] {
    if (model_path.empty()) model_path = kinema::bench::RandomBenchModel(random, dir, kPrompt);
    const std::unique_ptr<MotionStreamer> model =
        MotionStreamer::Load(LoadModelBundle(model_path), {threads});
    GenerationSettings settings;
    settings.pacing = ParsePacing(pacing);
    settings.max_streams = streams;
    settings.on_motion_end = OnMotionEnd::kIdle;  // the streams run until stopped
    settings.default_duration_s = 0;
    GenerationService service(*model, model->text_encoder(), settings);
    const Capacity capacity = service.capacity();
    std::fprintf(stderr, "capacity: %s %s\n", CapacityHeadline(capacity).c_str(),
                 CapacityDetail(capacity).c_str());
    int64_t frames = 0;
    PumpFor(
        service, settle, [] { return false; }, &frames);
    nlohmann::json out;
    out["model"] = {{"config", model_path}, {"name", model->config().name}};
    out["pacing"] = pacing;
    out["streams"] = streams;
    out["seconds"] = seconds;
    out["capacity"] = capacity.streams;
    out["rss_before_mib"] = ResidentMiB();
    out["rss_anon_before_mib"] = StatusMiB("RssAnon");
    out["cycles"] = nlohmann::json::array();
    for (int cycle = 0; cycle < cycles; ++cycle) {
      std::fprintf(stderr, "cycle %d/%d: %d streams for %.0f s ...\n", cycle + 1, cycles, streams,
                   seconds);
      std::vector<std::string> ids;
      for (int i = 0; i < streams; ++i) {
        const std::string id = "m" + std::to_string(i);
        if (service.HandleCommand(Command(id, msgs::CommandAction::kStart, cycle * streams + i + 1))
                .accepted) {
          ids.push_back(id);
        }
      }
      frames = 0;
      const double peak = PumpFor(
          service, seconds, [] { return false; }, &frames);
      for (const std::string& id : ids)
        service.HandleCommand(Command(id, msgs::CommandAction::kStop, 0));
      PumpFor(
          service, 60, [&] { return service.counters().streams_active == 0; }, &frames);
      PumpFor(
          service, settle, [] { return false; }, &frames);
      out["cycles"].push_back({{"admitted", ids.size()},
                               {"frames", frames},
                               {"rss_peak_mib", peak},
                               {"rss_after_mib", ResidentMiB()},
                               {"rss_anon_after_mib", StatusMiB("RssAnon")}});
    }
    out["rss_after_mib"] = out["cycles"].back()["rss_after_mib"];
    out["rss_anon_after_mib"] = out["cycles"].back()["rss_anon_after_mib"];
    out["rss_growth_mib"] =
        out["rss_after_mib"].get<double>() - out["rss_before_mib"].get<double>();
    out["rss_anon_growth_mib"] =
        out["rss_anon_after_mib"].get<double>() - out["rss_anon_before_mib"].get<double>();
    std::printf("%s\n", out.dump(2).c_str());
    return 0;
  });
}
