// generation_bench: the generation service end to end (commands in, SmplFrames out), in-process.
//
// Measures, for one model (a config file, or random weights at the small or the published
// sizes):
//  * command -> first frame latency: a start command on an idle service until its first frame
//    is handed to the publisher (p50/p95 over --starts starts; each stream stopped after);
//  * throughput in batch pacing with 1, 4 and 8 concurrent streams, each with max_batch 1 (one
//    stream per model step) and max_batch = streams (all streams' diffusion-head steps as one
//    batch), measured alternately in the same run, --repeats times: medians of the frames per
//    second in total and per stream, and the real-time factor (frames/s per stream / 30); for
//    motions within the context window (restarted every 57 latents) and for streams sliding
//    past it (see Regime);
//  * the model step alone, by stage (transformer, head, decode), for those stream counts with
//    NextBatch and with Next() on each stream, young (block_size / 4 latents) and sliding;
//  * a real-time soak: --soak-streams streams paced at 30 fps for --soak-seconds (those the
//    real-time capacity admits); underruns.
// The socket hop is not included (about 0.07 ms over ipc, bench/transport_latency).
//
//   cmake --build build --target generation_bench
//   build/bench/generation_bench --random small > generation_bench.json
//   build/bench/generation_bench --random default --starts 0 --soak-streams 0   # throughput only
// ("default": random weights at the sizes of assets/configs/kinema_default.yaml.)
#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "bench/random_bench_model.h"
#include "model/generation/generation_service.h"
#include "model/random_model.h"
#include "model/torch/blas_info.h"
#include "model/torch/motionstreamer.h"
#include "model/torch/torch_runtime.h"
#include "msgs/runtime/program.h"

namespace {

using namespace kinema::model;  // NOLINT: a benchmark main
namespace msgs = kinema::msgs;
using Clock = std::chrono::steady_clock;

const char kPrompt[] = "a person walks forward";

double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const double rank = p * (v.size() - 1);
  const size_t lo = static_cast<size_t>(rank);
  const size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (rank - lo) * (v[hi] - v[lo]);
}

Clock::duration Seconds(double s) {
  return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
}

double Ms(Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

// The 1-, 5- and 15-minute load averages (other work on the machine skews the numbers).
std::vector<double> LoadAverage() {
  std::ifstream in("/proc/loadavg");
  std::vector<double> load(3, 0.0);
  in >> load[0] >> load[1] >> load[2];
  return load;
}

msgs::MotionCommand Start(const std::string& id, uint64_t seed) {
  msgs::MotionCommand c;
  c.stream = id;
  c.action = msgs::CommandAction::kStart;
  c.text = kPrompt;
  c.seed = seed;
  return c;
}

msgs::MotionCommand Stop(const std::string& id) {
  msgs::MotionCommand c;
  c.stream = id;
  c.action = msgs::CommandAction::kStop;
  return c;
}

// Pumps `service` until `done` or `limit` passes, as a node's loop does (sleeping until the
// next frame is due, 10 ms at most).
template <typename Done>
void Pump(GenerationService& service, const GenerationService::FrameSink& sink, Done done,
          Clock::duration limit) {
  const Clock::time_point end = Clock::now() + limit;
  while (!done() && Clock::now() < end) {
    const Clock::time_point next = service.PumpFrames(Clock::now(), sink);
    std::this_thread::sleep_until(std::min(next, Clock::now() + std::chrono::milliseconds(1)));
  }
}

nlohmann::json FirstFrameLatency(const MotionStreamer& model, int starts) {
  GenerationSettings settings;  // real time, as the node runs
  GenerationService service(model, model.text_encoder(), settings);
  std::vector<double> latencies;
  for (int i = 0; i < starts; ++i) {
    const std::string id = "s" + std::to_string(i);
    bool got = false;
    const auto sink = [&](msgs::SmplFrame& f) { got = got || f.stream == id; };
    const Clock::time_point sent = Clock::now();
    if (!service.HandleCommand(Start(id, i + 1)).accepted) throw std::runtime_error("refused");
    Pump(
        service, sink, [&] { return got; }, std::chrono::seconds(120));
    latencies.push_back(Ms(Clock::now() - sent));
    service.HandleCommand(Stop(id));
    Pump(
        service, [](msgs::SmplFrame&) {}, [&] { return !service.HasStream(id); },
        std::chrono::seconds(120));
  }
  return {{"starts", starts},
          {"p50_ms", Percentile(latencies, 0.5)},
          {"p95_ms", Percentile(latencies, 0.95)},
          {"max_ms", Percentile(latencies, 1.0)}};
}

struct ThroughputRun {
  double seconds = 0;
  double frames_per_s_total = 0;
  double frames_per_s_slowest_stream = 0;
};

// Two regimes, because a stream's cost per latent depends on its age:
//  * kWithinWindow: motions of 3/4 of the context window (57 latents, 7.6 s with the default
//    block size), each followed at once by a new start of its stream: the KV cache grows by one
//    position per latent, and the diffusion head dominates;
//  * kSlidingWindow: streams that run on past the window (measured once every stream has
//    generated block_size latents): every latent recomputes the whole window, both branches.
enum class Regime { kWithinWindow, kSlidingWindow };

ThroughputRun Throughput(const MotionStreamer& model, int streams, int max_batch, double seconds,
                         Regime regime) {
  const int block = model.config().transformer.block_size;
  const int frames_per_latent = model.config().tae.frames_per_latent();
  GenerationSettings settings;
  settings.pacing = Pacing::kBatch;
  settings.max_streams = std::max(streams, 1);
  settings.max_batch = max_batch;
  settings.on_motion_end = OnMotionEnd::kEnd;
  settings.default_duration_s = 0;  // until stopped
  GenerationService service(model, model.text_encoder(), settings);
  const double motion_s = (block - 1) * 3 / 4 * frames_per_latent / settings.fps;
  std::map<std::string, int64_t> frames;
  std::vector<std::string> ended;
  const auto sink = [&](msgs::SmplFrame& f) {
    ++frames[f.stream];
    if (f.end_of_stream) ended.push_back(f.stream);
  };
  uint64_t seed = 1;
  const auto start = [&](const std::string& id) {
    msgs::MotionCommand c = Start(id, seed++);
    if (regime == Regime::kWithinWindow) c.max_duration = static_cast<float>(motion_s);
    if (!service.HandleCommand(c).accepted) throw std::runtime_error("start refused");
  };
  std::vector<std::string> ids;
  for (int i = 0; i < streams; ++i) ids.push_back("t" + std::to_string(i));
  for (const std::string& id : ids) start(id);
  // As a node's loop: pump, sleep until the next frame is due (1 ms at most); restart ended
  // motions at once.
  const auto pump = [&](const auto& done, Clock::duration limit) {
    const Clock::time_point end = Clock::now() + limit;
    while (!done() && Clock::now() < end) {
      const Clock::time_point next = service.PumpFrames(Clock::now(), sink);
      for (const std::string& id : ended) start(id);
      ended.clear();
      std::this_thread::sleep_until(std::min(next, Clock::now() + std::chrono::milliseconds(1)));
    }
  };
  // Warm-up (first latents, allocations; for kSlidingWindow, until every stream slides), then
  // a measured window.
  const int64_t sliding = static_cast<int64_t>(block) * frames_per_latent;
  pump(
      [&] {
        if (regime == Regime::kWithinWindow) return false;
        for (const std::string& id : ids) {
          if (frames[id] < sliding) return false;
        }
        return true;
      },
      regime == Regime::kWithinWindow ? Seconds(seconds * 0.2) : std::chrono::minutes(5));
  frames.clear();
  const Clock::time_point begin = Clock::now();
  pump([] { return false; }, Seconds(seconds));
  const double elapsed = std::chrono::duration<double>(Clock::now() - begin).count();
  int64_t total = 0, slowest = INT64_MAX;
  for (const std::string& id : ids) {
    total += frames[id];
    slowest = std::min(slowest, frames[id]);
  }
  return {elapsed, total / elapsed, slowest / elapsed};
}

// The model step alone (no service, no codec): milliseconds per round of one latent for each of
// `streams` streams, by stage (summed over the streams; the head's batched loop counted once),
// with NextBatch (batched) or Next() on each stream. Medians over `rounds` rounds, taken after
// each stream has `age` latents (within the window: up to its end; sliding: past it).
nlohmann::json ModelStep(const MotionStreamer& model, int streams, bool batched, int age,
                         int rounds) {
  StreamOptions options = model.DefaultStreamOptions();
  options.end_threshold = 0;
  std::vector<std::unique_ptr<MotionStream>> owned;
  std::vector<MotionStream*> all;
  std::vector<MotionChunk> chunk_store(streams);
  std::vector<MotionChunk*> chunks;
  for (int i = 0; i < streams; ++i) {
    options.seed = i + 1;
    owned.push_back(model.NewStream(options));
    owned.back()->Start(kPrompt);
    all.push_back(owned.back().get());
    chunks.push_back(&chunk_store[i]);
  }
  std::vector<StreamStatus> statuses;
  const auto round = [&] {
    if (batched) {
      model.NextBatch(all, chunks, &statuses);
    } else {
      for (int i = 0; i < streams; ++i) all[i]->Next(chunks[i]);
    }
  };
  for (int i = 0; i < age; ++i) round();
  std::vector<double> total, transformer, head, decode;
  for (int r = 0; r < rounds; ++r) {
    const Clock::time_point start = Clock::now();
    round();
    total.push_back(Ms(Clock::now() - start));
    double t = 0, h = 0, d = 0;
    for (int i = 0; i < streams; ++i) {
      const StepTimings& s = all[i]->last_timings();
      t += s.transformer_ms;
      h = batched && streams > 1 ? s.head_ms : h + s.head_ms;
      d += s.decode_ms;
    }
    transformer.push_back(t);
    head.push_back(h);
    decode.push_back(d);
  }
  return {{"streams", streams},
          {"batched", batched},
          {"age_latents", age},
          {"rounds", rounds},
          {"ms_per_round", Percentile(total, 0.5)},
          {"transformer_ms", Percentile(transformer, 0.5)},
          {"head_ms", Percentile(head, 0.5)},
          {"decode_ms", Percentile(decode, 0.5)},
          {"latents_per_s", streams / Percentile(total, 0.5) * 1000.0}};
}

// Median throughput of `repeats` runs per max_batch, the configurations alternating so that a
// change in the machine's load affects both alike.
nlohmann::json CompareBatching(const MotionStreamer& model, int streams, double seconds,
                               int repeats, Regime regime) {
  const char* regime_name = regime == Regime::kWithinWindow ? "within_window" : "sliding_window";
  std::vector<int> batches = {1};
  if (streams > 1) batches.push_back(streams);
  std::map<int, std::vector<ThroughputRun>> runs;
  for (int r = 0; r < repeats; ++r) {
    for (const int b : batches) {
      std::fprintf(stderr, "throughput (%s), %d streams, max_batch %d, run %d/%d ...\n",
                   regime_name, streams, b, r + 1, repeats);
      runs[b].push_back(Throughput(model, streams, b, seconds, regime));
    }
  }
  nlohmann::json out = nlohmann::json::array();
  for (const int b : batches) {
    std::vector<double> total, slowest, elapsed;
    for (const ThroughputRun& run : runs[b]) {
      total.push_back(run.frames_per_s_total);
      slowest.push_back(run.frames_per_s_slowest_stream);
      elapsed.push_back(run.seconds);
    }
    const double median_total = Percentile(total, 0.5);
    out.push_back({{"regime", regime_name},
                   {"streams", streams},
                   {"max_batch", b},
                   {"repeats", repeats},
                   {"seconds_per_run", Percentile(elapsed, 0.5)},
                   {"frames_per_s_total", median_total},
                   {"frames_per_s_per_stream", median_total / streams},
                   {"frames_per_s_slowest_stream", Percentile(slowest, 0.5)},
                   {"real_time_factor_per_stream", median_total / streams / 30.0},
                   {"frames_per_s_total_runs", total}});
  }
  if (batches.size() == 2) {
    out[1]["speedup_vs_max_batch_1"] =
        out[1]["frames_per_s_total"].get<double>() / out[0]["frames_per_s_total"].get<double>();
  }
  return out;
}

nlohmann::json Soak(const MotionStreamer& model, int streams, double seconds) {
  GenerationSettings settings;  // real time
  settings.max_streams = std::max(streams, 1);
  settings.default_duration_s = 0;
  GenerationService service(model, model.text_encoder(), settings);
  int64_t frames = 0;
  const auto sink = [&](msgs::SmplFrame&) { ++frames; };
  int admitted = 0;  // the real-time capacity may refuse some
  for (int i = 0; i < streams; ++i) {
    admitted += service.HandleCommand(Start("r" + std::to_string(i), i + 1)).accepted ? 1 : 0;
  }
  Pump(
      service, sink, [] { return false; }, Seconds(seconds));
  const GenerationCounters c = service.counters();
  return {{"streams", streams},
          {"admitted", admitted},
          {"capacity", c.capacity},
          {"seconds", seconds},
          {"frames", frames},
          {"expected_frames", static_cast<int64_t>(admitted * seconds * 30)},
          {"underruns", c.underruns},
          {"late_publishes", c.late_publishes},
          {"streams_failed", c.streams_failed}};
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("The generation service end to end: first-frame latency, throughput, soak (JSON).");
  std::string model_path, random = "small", dir = "/tmp/kinema-generation-bench";
  int threads = 2, starts = 20, soak_streams = 1, repeats = 3;
  double seconds = 10, soak_seconds = 60;
  std::vector<int> stream_counts = {1, 4, 8};
  app.add_option("--model", model_path, "model config file (instead of --random)");
  app.add_option("--random", random,
                 "random weights at these sizes: small, default (the project's default model) "
                 "or published")
      ->check(CLI::IsMember({"small", "default", "published"}));
  app.add_option("--dir", dir, "where random weights are written");
  app.add_option("--threads", threads, "LibTorch intra-op threads")->check(CLI::PositiveNumber);
  app.add_option("--starts", starts, "starts for the first-frame latency (0: skip)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--streams", stream_counts, "stream counts for the throughput");
  app.add_option("--seconds", seconds, "measured seconds per throughput run")
      ->check(CLI::PositiveNumber);
  app.add_option("--repeats", repeats, "throughput runs per configuration (medians reported)")
      ->check(CLI::PositiveNumber);
  bool sliding = true;
  int step_rounds = 20;
  app.add_option("--step-rounds", step_rounds,
                 "rounds of the model-step breakdown per configuration (0: skip)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--sliding", sliding,
                 "also measure streams past the context window (each latent recomputes it)");
  app.add_option("--soak-streams", soak_streams, "streams of the real-time soak (0: skip)");
  app.add_option("--soak-seconds", soak_seconds, "length of the real-time soak, s")
      ->check(CLI::PositiveNumber);
  return kinema::msgs::RunProgram("generation_bench", app, argc, argv, [&] {
    if (model_path.empty()) model_path = kinema::bench::RandomBenchModel(random, dir, kPrompt);
    const std::unique_ptr<MotionStreamer> model =
        MotionStreamer::Load(LoadModelBundle(model_path), {threads});
    nlohmann::json out;
    const BlasInfo blas = QueryLoadedBlas();
    out["model"] = {{"config", model_path}, {"name", model->config().name}};
    out["machine"] = {{"torch", TorchVersion()},
                      {"blas", std::string(BlasVendorName(blas.vendor)) + " " + blas.threading},
                      {"threads", threads},
                      {"cores", static_cast<int>(std::thread::hardware_concurrency())},
                      {"load_average_at_start", LoadAverage()}};
    out["model"]["sampling_steps"] = model->config().diffusion.sampling_steps;
    if (starts > 0) {
      std::fprintf(stderr, "first-frame latency (%d starts) ...\n", starts);
      out["first_frame_latency"] = FirstFrameLatency(*model, starts);
    }
    if (step_rounds > 0) {
      const int block = model->config().transformer.block_size;
      out["model_step"] = nlohmann::json::array();
      for (const int age : {block / 4, block + 2}) {
        for (const int n : stream_counts) {
          for (const bool batched : {false, true}) {
            if (n == 1 && batched) continue;
            std::fprintf(stderr, "model step, %d streams at latent %d, %s ...\n", n, age,
                         batched ? "NextBatch" : "Next() each");
            out["model_step"].push_back(ModelStep(*model, n, batched, age, step_rounds));
          }
        }
      }
    }
    out["throughput"] = nlohmann::json::array();
    for (const Regime regime : {Regime::kWithinWindow, Regime::kSlidingWindow}) {
      if (regime == Regime::kSlidingWindow && !sliding) continue;
      for (const int n : stream_counts) {
        for (nlohmann::json& row : CompareBatching(*model, n, seconds, repeats, regime)) {
          out["throughput"].push_back(std::move(row));
        }
      }
    }
    if (soak_streams > 0) {
      std::fprintf(stderr, "real-time soak, %d streams, %.0f s ...\n", soak_streams, soak_seconds);
      out["realtime_soak"] = Soak(*model, soak_streams, soak_seconds);
    }
    out["machine"]["load_average_at_end"] = LoadAverage();
    std::printf("%s\n", out.dump(2).c_str());
    return 0;
  });
}
