// motionstreamer_bench: MotionStreamer at the published sizes, with random weights.
//
// Measures milliseconds per latent split into the transformer (both CFG branches, KV-cached)
// and the diffusion head (the 50-step DDPM loop) at given sequence positions and thread
// counts, the streaming decoder per latent, a continuous stream, the load time of both weight
// formats, and the peak RSS. Prints JSON; each time is a median over --repeats runs.
//
//   cmake --build build --target motionstreamer_bench
//   build/bench/motionstreamer_bench --repeats 5 > motionstreamer_bench.json
//
// Sequence position p = the transformer's sequence length for that latent: the text token and
// p - 1 latents of context (the first latent of a motion is at position 1). A step at p > 1 is
// measured after a step at p - 1 in the same stream, so it is the steady KV-cached step.
//
// The random weights (~2.6 GB: the two torch.save files as published, and one safetensors
// file) are written to --dir on the first run, by a child process, so that this process's
// peak RSS is that of loading and running the model only.
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "bench/published_model.h"
#include "model/checkpoint/state_dict.h"
#include "model/motion/npy.h"
#include "model/random_model.h"
#include "model/torch/blas_info.h"
#include "model/torch/motionstreamer.h"
#include "model/torch/torch_runtime.h"
#include "msgs/runtime/program.h"

namespace {

using namespace kinema::model;  // NOLINT: a benchmark main
using namespace kinema::bench;  // NOLINT
using Clock = std::chrono::steady_clock;

struct StepSample {
  double transformer_ms, head_ms, decode_ms;
  double cpu_ms;  // CPU time of the whole process during the step (all threads)
};

// CPU time of the process (every thread), in ms. On a machine shared with other work, wall
// time includes waiting for a core; at 1 thread this does not.
double ProcessCpuMs() {
  timespec t;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return t.tv_sec * 1e3 + t.tv_nsec / 1e6;
}

// Times the step at `position` (see the file comment) once.
StepSample TimeStep(const MotionStreamer& model, int position, uint64_t seed) {
  StreamOptions options = model.DefaultStreamOptions();
  options.end_threshold = 0;  // random weights: never stop
  options.seed = seed;
  std::unique_ptr<MotionStream> stream = model.NewStream(options);
  const int latent = model.config().tae.latent_dim;
  const int context = std::max(position - 2, 0);
  stream->Start(kPrompt, Normal(static_cast<size_t>(context) * latent, seed + 1, 1.0f));
  MotionChunk chunk;
  if (position > 1 && stream->Next(&chunk) != StreamStatus::kLatent) {
    throw std::runtime_error("stream failed: " + stream->error());
  }
  const double cpu = ProcessCpuMs();
  if (stream->Next(&chunk) != StreamStatus::kLatent) {
    throw std::runtime_error("stream failed: " + stream->error());
  }
  const StepTimings& t = stream->last_timings();
  return {t.transformer_ms, t.head_ms, t.decode_ms, ProcessCpuMs() - cpu};
}

nlohmann::json Summary(const std::vector<StepSample>& samples) {
  std::vector<double> tr, head, dec, total, cpu;
  for (const StepSample& s : samples) {
    cpu.push_back(s.cpu_ms);
    tr.push_back(s.transformer_ms);
    head.push_back(s.head_ms);
    dec.push_back(s.decode_ms);
    total.push_back(s.transformer_ms + s.head_ms + s.decode_ms);
  }
  return {{"transformer_ms", Median(tr)},
          {"head_ms", Median(head)},
          {"decode_ms", Median(dec)},
          {"total_ms", Median(total)},
          {"repeats", samples.size()}};
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("MotionStreamer at the published sizes with random weights; prints JSON.");
  std::string config_path =
      std::string(KINEMA_SOURCE_DIR) + "/assets/configs/motionstreamer_published.yaml";
  std::string dir = "/tmp/kinema-motionstreamer-bench";
  std::vector<int> threads = {1, 2};
  std::vector<int> positions = {1, 20, 77};
  int repeats = 5, load_repeats = 3, full_run = 78;
  app.add_option("--config", config_path, "model config (sizes)");
  app.add_option("--dir", dir, "where the random weights are written (once)");
  app.add_option("--threads", threads, "LibTorch intra-op thread counts to measure");
  app.add_option("--positions", positions, "sequence positions to measure");
  app.add_option("--repeats", repeats, "runs per measurement (medians are reported)")
      ->check(CLI::PositiveNumber);
  app.add_option("--load-repeats", load_repeats, "loads per weight format")
      ->check(CLI::PositiveNumber);
  app.add_option("--full-run", full_run,
                 "latents of one continuous stream per thread count (0: skip)");
  return kinema::msgs::RunProgram("motionstreamer_bench", app, argc, argv, [&] {
    const ModelConfig config = LoadModelBundle(config_path).config;
    EnsureWeights(dir, config);
    const BenchFiles files = Files(dir);
    const std::shared_ptr<const TextEncoder> table = EmbeddingTable::Load(files.table);
    nlohmann::json out;
    out["config"] = config_path;
    out["sizes"] = {{"tae_width", config.tae.width},
                    {"layers", config.transformer.layers},
                    {"heads", config.transformer.heads},
                    {"embed_dim", config.transformer.embed_dim},
                    {"head_blocks", config.head.blocks},
                    {"head_width", config.head.width},
                    {"sampling_steps", config.diffusion.sampling_steps},
                    {"cfg_scale", config.sampling.cfg_scale}};
    const BlasInfo blas = QueryLoadedBlas();
    out["machine"] = {{"torch", TorchVersion()},
                      {"blas", std::string(BlasVendorName(blas.vendor)) + " " + blas.threading},
                      {"cores", static_cast<int>(std::thread::hardware_concurrency())}};

    // Loading, both formats (threads as the first measured count).
    ApplyTorchRuntime({threads.front()});
    std::unique_ptr<MotionStreamer> model;
    for (const auto& [format, model_files] : {std::pair{"torch_save", files.torch_files},
                                              std::pair{"safetensors", files.safetensors_files}}) {
      std::vector<double> seconds;
      for (int r = 0; r < load_repeats; ++r) {
        model.reset();
        const auto start = Clock::now();
        model = MotionStreamer::Load(config, model_files, table, {-1});
        seconds.push_back(SecondsSince(start));
      }
      out["load_seconds"][format] = Median(seconds);
    }
    out["peak_rss_mib_after_load"] = ProcStatusMiB("VmHWM");

    const int latent = config.tae.latent_dim;
    for (const int n : threads) {
      ApplyTorchRuntime({n});
      const std::string key = std::to_string(n);
      TimeStep(*model, 1, 1);  // warm-up: first allocations, thread start
      for (const int p : positions) {
        std::vector<StepSample> samples;
        for (int r = 0; r < repeats; ++r) samples.push_back(TimeStep(*model, p, 100 * r + p));
        out["threads"][key]["position"][std::to_string(p)] = Summary(samples);
      }
      // The step after the window is full: every position moved, both caches are recomputed.
      std::vector<StepSample> slides;
      for (int r = 0; r < repeats; ++r)
        slides.push_back(TimeStep(*model, config.transformer.block_size + 1, 7 + r));
      out["threads"][key]["after_slide_full_recompute"] = Summary(slides);

      // The decoder: latent by latent, and the whole sequence at once.
      const int64_t n_latents = config.transformer.block_size;
      const FloatArray latents({n_latents, latent},
                               Normal(static_cast<size_t>(n_latents) * latent, 5, 1.0f));
      std::vector<double> per_latent, whole;
      for (int r = 0; r < repeats; ++r) {
        std::unique_ptr<LatentDecoder> decoder = model->NewLatentDecoder();
        for (int64_t i = 0; i < n_latents; ++i) {
          const FloatArray one({1, latent},
                               std::vector<float>(latents.values.begin() + i * latent,
                                                  latents.values.begin() + (i + 1) * latent));
          const auto start = Clock::now();
          decoder->Push(one);
          per_latent.push_back(SecondsSince(start) * 1e3);
        }
        const auto start = Clock::now();
        model->Decode(latents);
        whole.push_back(SecondsSince(start) * 1e3);
      }
      out["threads"][key]["streaming_decode_ms_per_latent"] = Median(per_latent);
      out["threads"][key]["whole_decode_ms"] = {{"latents", n_latents}, {"ms", Median(whole)}};

      if (full_run > 0) {  // one continuous motion, as the reference's 78-latent median
        StreamOptions options = model->DefaultStreamOptions();
        options.end_threshold = 0;
        std::unique_ptr<MotionStream> stream = model->NewStream(options);
        stream->Start(kPrompt);
        std::vector<StepSample> steps;
        MotionChunk chunk;
        const auto start = Clock::now();
        for (int i = 0; i < full_run; ++i) {
          const double cpu = ProcessCpuMs();
          if (stream->Next(&chunk) != StreamStatus::kLatent) {
            throw std::runtime_error(stream->error());
          }
          const StepTimings& t = stream->last_timings();
          steps.push_back({t.transformer_ms, t.head_ms, t.decode_ms, ProcessCpuMs() - cpu});
        }
        nlohmann::json s = Summary(steps);
        s["latents"] = full_run;
        s["wall_seconds"] = SecondsSince(start);
        out["threads"][key]["continuous_stream"] = s;
      }
    }
    out["peak_rss_mib"] = ProcStatusMiB("VmHWM");
    std::printf("%s\n", out.dump(2).c_str());
    return 0;
  });
}
