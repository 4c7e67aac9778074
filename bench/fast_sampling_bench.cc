// fast_sampling_bench: MotionStreamer at the published sizes (random weights) in exact mode
// and in every sampling preset (model/sampling/sampling_presets.h), at several thread counts and
// stream counts. Prints JSON; every time is a median over --repeats rounds, all presets
// measured in the same run.
//
//   cmake --build build --target fast_sampling_bench
//   OMP_WAIT_POLICY=PASSIVE build/bench/fast_sampling_bench > fast_sampling_bench.json
//
// A round is one NextBatch over the streams: each stream's KV-cached transformer step, then
// one batched denoising loop for all of them, then each stream's decode. Every stream gets one
// latent (4 frames, 133 ms of motion) per round, so the real-time factor is 133.3 ms / round.
// The streams are at sequence position ~10 (a steady, cached step).
//
// Bytes: the linear-layer weights a round reads (LinearWeightBytes), against the machine's
// streaming read bandwidth measured here (kernels::MeasureReadBandwidth, 1 GB): "floor_ms" is the
// time those bytes take at that bandwidth, the bound no kernel can beat; "weights_GBps" the rate
// the transformer and head achieved.
#include <CLI/CLI.hpp>
#include <chrono>
#include <map>
#include <nlohmann/json.hpp>
#include <thread>

#include "bench/published_model.h"
#include "model/kernels/memory_bandwidth.h"
#include "model/kernels/packed_linear.h"
#include "model/sampling/sampling_presets.h"
#include "model/torch/blas_info.h"
#include "model/torch/torch_runtime.h"
#include "msgs/runtime/program.h"

namespace {

using namespace kinema::model;  // NOLINT: a benchmark main
using namespace kinema::bench;  // NOLINT
using Clock = std::chrono::steady_clock;

constexpr double kLatentMs = 4 * 1000.0 / 30.0;  // 4 frames at 30 fps

struct Round {
  double wall_ms, transformer_ms, head_ms, decode_ms;
};

// `repeats` timed rounds of `streams` streams of `preset` on `model`.
std::vector<Round> TimeRounds(const MotionStreamer& model, const SamplingPreset& preset,
                              int streams, int repeats) {
  std::vector<std::unique_ptr<MotionStream>> owned;
  std::vector<MotionStream*> batch;
  std::vector<MotionChunk> chunks(streams);
  std::vector<MotionChunk*> chunk_ptrs;
  for (int s = 0; s < streams; ++s) {
    StreamOptions options = model.DefaultStreamOptions();
    options.end_threshold = 0;  // random weights: never stop
    options.seed = 17 + s;
    options.sampler = preset.sampler;
    options.sampling_steps = std::min(preset.steps, model.config().diffusion.train_steps);
    owned.push_back(model.NewStream(options));
    owned.back()->Start(
        kPrompt, Normal(8 * static_cast<size_t>(model.config().tae.latent_dim), 5 + s, 1.0f));
    batch.push_back(owned.back().get());
    chunk_ptrs.push_back(&chunks[s]);
  }
  std::vector<StreamStatus> statuses;
  model.NextBatch(batch, chunk_ptrs, &statuses);  // warm-up: the prefill of the context
  std::vector<Round> rounds;
  for (int r = 0; r < repeats; ++r) {
    const auto start = Clock::now();
    model.NextBatch(batch, chunk_ptrs, &statuses);
    Round round{SecondsSince(start) * 1e3, 0, 0, 0};
    for (size_t s = 0; s < batch.size(); ++s) {
      if (statuses[s] != StreamStatus::kLatent) {
        throw std::runtime_error("stream failed: " + batch[s]->error());
      }
      const StepTimings& t = batch[s]->last_timings();
      round.transformer_ms += t.transformer_ms;
      round.decode_ms += t.decode_ms;
      round.head_ms = t.head_ms;  // the batched loop: the same for every stream
    }
    rounds.push_back(round);
  }
  return rounds;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("MotionStreamer at the published sizes: exact mode and the sampling presets.");
  std::string config_path =
      std::string(KINEMA_SOURCE_DIR) + "/assets/configs/motionstreamer_published.yaml";
  std::string dir = "/tmp/kinema-motionstreamer-bench";
  std::vector<int> threads = {1, 2};
  std::vector<int> stream_counts = {1, 4};
  std::vector<std::string> preset_names;
  int repeats = 5;
  app.add_option("--config", config_path, "model config (sizes)");
  app.add_option("--dir", dir, "where the random weights are (written once if missing)");
  app.add_option("--threads", threads, "intra-op thread counts to measure");
  app.add_option("--streams", stream_counts, "stream counts to measure");
  app.add_option("--presets", preset_names, "presets to measure (default: all)");
  app.add_option("--repeats", repeats, "timed rounds per measurement (medians are reported)")
      ->check(CLI::PositiveNumber);
  return kinema::msgs::RunProgram("fast_sampling_bench", app, argc, argv, [&] {
    std::vector<SamplingPreset> presets;
    if (preset_names.empty()) {
      presets = SamplingPresets();
    } else {
      for (const std::string& name : preset_names) presets.push_back(FindSamplingPreset(name));
    }
    const ModelConfig base = LoadModelBundle(config_path).config;
    EnsureWeights(dir, base);
    const BenchFiles files = Files(dir);
    const std::shared_ptr<const TextEncoder> table = EmbeddingTable::Load(files.table);

    nlohmann::json out;
    out["config"] = config_path;
    const BlasInfo blas = QueryLoadedBlas();
    out["machine"] = {{"torch", TorchVersion()},
                      {"blas", std::string(BlasVendorName(blas.vendor)) + " " + blas.threading},
                      {"avx512", kernels::HasAvx512()},
                      {"cores", static_cast<int>(std::thread::hardware_concurrency())}};
    std::map<int, double> bandwidth;
    for (const int n : threads) {
      bandwidth[n] = kernels::MeasureReadBandwidth(n);
      out["machine"]["read_GBps"][std::to_string(n) + "_threads"] = bandwidth[n];
    }
    out["latent_ms"] = kLatentMs;

    // One load per distinct precision; the presets that share it reuse the model.
    std::unique_ptr<MotionStreamer> model;
    std::string loaded;
    for (const SamplingPreset& preset : presets) {
      const ModelConfig config = WithPreset(base, preset);
      const std::string precision =
          std::string(kernels::WeightPrecisionName(config.precision.transformer)) + "/" +
          kernels::WeightPrecisionName(config.precision.head) + "/" +
          kernels::WeightPrecisionName(config.precision.head_modulation);
      if (precision != loaded) {
        model.reset();
        std::fprintf(stderr, "loading the model with %s weights ...\n", precision.c_str());
        model = MotionStreamer::Load(config, files.safetensors_files, table, {threads.front()});
        loaded = precision;
      }
      const LatentWeightBytes bytes = LinearWeightBytes(config);
      nlohmann::json& p = out["presets"][preset.name];
      p["description"] = preset.description;
      p["sampler"] = SamplingMethodName(preset.sampler);
      p["steps"] = preset.steps;
      p["precision"] = precision;
      p["weight_bytes"] = {{"transformer_step", bytes.transformer},
                           {"head_modulation", bytes.head_modulation},
                           {"head_step", bytes.head_step}};
      for (const int n : threads) {
        ApplyTorchRuntime({n});
        for (const int streams : stream_counts) {
          std::fprintf(stderr, "%s: %d thread(s), %d stream(s) ...\n", preset.name.c_str(), n,
                       streams);
          const std::vector<Round> rounds = TimeRounds(*model, preset, streams, repeats);
          std::vector<double> wall, tr, head, dec, rate;
          const uint64_t round_bytes = bytes.Total(preset.steps, streams);
          for (const Round& r : rounds) {
            wall.push_back(r.wall_ms);
            tr.push_back(r.transformer_ms);
            head.push_back(r.head_ms);
            dec.push_back(r.decode_ms);
            rate.push_back(round_bytes / 1e6 / (r.transformer_ms + r.head_ms));
          }
          const double ms = Median(wall);
          p["threads"][std::to_string(n)]["streams"][std::to_string(streams)] = {
              {"round_ms", ms},
              {"real_time_factor", kLatentMs / ms},
              {"transformer_ms", Median(tr)},
              {"head_ms", Median(head)},
              {"decode_ms", Median(dec)},
              {"weight_bytes_per_round", round_bytes},
              {"weights_GBps", Median(rate)},
              {"floor_ms", round_bytes / 1e6 / bandwidth[n]},
              {"repeats", repeats}};
        }
      }
    }
    out["peak_rss_mib"] = ProcStatusMiB("VmHWM");
    std::printf("%s\n", out.dump(2).c_str());
    return 0;
  });
}
