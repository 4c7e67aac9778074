// sentence_t5_bench: the sentence-T5 text encoder at sentence-t5-xxl's size (T5-11B's encoder,
// 4.9 billion weights in float16), with random weights.
//
// Measures the load time of the folder (median of --loads), the peak and steady resident
// memory, and the time to encode a prompt of 1, 16 and 64 tokens (median of --repeats after a
// warm-up), each with what bounds it: reading the weights at the machine's measured streaming
// bandwidth (the floor, weight_read_floor_s), or the multiply-adds (GFLOPs). Prints JSON.
//
//   cmake --build build --target sentence_t5_bench
//   build/bench/sentence_t5_bench > docs/benchmarks/sentence_t5_bench.json
//
// The random folder (9.7 GB) is written to --dir on the first run, by a child process, so that
// this process's peak RSS is that of loading and running the encoder only; its tokenizer is the
// fixture set's (the vocabulary does not change the cost of a prompt of a given length).
#include <sys/wait.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "bench/median.h"
#include "model/kernels/memory_bandwidth.h"
#include "model/text/random_sentence_t5.h"
#include "model/text/sentence_t5.h"

namespace {

using namespace kinema::model;  // NOLINT: a benchmark main
using kinema::bench::Median;
using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

double ProcStatusGiB(const std::string& field) {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(field + ":", 0) == 0)
      return std::stod(line.substr(field.size() + 1)) / (1024.0 * 1024.0);
  }
  return NAN;
}

// Writes the random folder in a child process; returns its exit status.
int WriteFolderInChild(const std::string& folder, const std::string& tokenizer) {
  const pid_t child = fork();
  if (child == 0) {
    try {
      RandomSentenceT5Options options;
      options.encoder = SentenceT5XxlConfig();
      options.spiece_model = tokenizer;
      WriteRandomSentenceT5(options, folder + ".partial");
      std::filesystem::rename(folder + ".partial", folder);
      _exit(0);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "sentence_t5_bench: %s\n", e.what());
      _exit(1);
    }
  }
  int status = 0;
  waitpid(child, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 1;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"sentence-T5 at sentence-t5-xxl's size, random weights: load, memory, encode"};
  std::string dir = (std::filesystem::temp_directory_path() / "kinema_bench").string();
  std::string tokenizer =
      std::string(KINEMA_SHARED_DIR) + "/fixtures/sentence_t5/model/spiece.model";
  int loads = 3;
  int repeats = 5;
  int threads = 2;
  app.add_option("--dir", dir, "where the random folder is written once and reused");
  app.add_option("--tokenizer", tokenizer, "the spiece.model copied into the folder");
  app.add_option("--loads", loads, "load time: median of this many loads")
      ->check(CLI::PositiveNumber);
  app.add_option("--repeats", repeats, "encode time: median of this many runs")
      ->check(CLI::PositiveNumber);
  app.add_option("--threads", threads, "threads of the encoder")->check(CLI::PositiveNumber);
  CLI11_PARSE(app, argc, argv);

  const std::string folder = dir + "/sentence_t5_xxl_float16";
  if (!std::filesystem::exists(folder)) {
    std::filesystem::create_directories(dir);
    std::fprintf(stderr, "writing the random sentence-t5-xxl folder to %s (9.7 GB) ...\n",
                 folder.c_str());
    const auto start = Clock::now();
    if (WriteFolderInChild(folder, tokenizer) != 0) return 1;
    std::fprintf(stderr, "written in %.0f s\n", Seconds(start));
  }

  nlohmann::ordered_json out;
  out["what"] = "sentence-T5 encoder, sentence-t5-xxl sizes, random float16 weights";
  out["threads"] = threads;

  std::vector<double> load_s;
  std::shared_ptr<const SentenceT5Encoder> encoder;
  for (int i = 0; i < loads; ++i) {
    encoder.reset();
    const auto start = Clock::now();
    encoder = SentenceT5Encoder::Load(folder, threads);
    load_s.push_back(Seconds(start));
    std::fprintf(stderr, "load %d: %.1f s\n", i + 1, load_s.back());
  }
  const T5Config& config = encoder->encoder().config();
  const double weight_gb = encoder->weight_bytes() / 1e9;
  out["weights_GB"] = weight_gb;
  out["weight_precision"] = kernels::WeightPrecisionName(encoder->encoder().precision());
  out["load_s_median"] = Median(load_s);
  out["load_s_target"] = 60;
  out["rss_GiB_after_load"] = ProcStatusGiB("VmRSS");
  out["peak_rss_GiB"] = ProcStatusGiB("VmHWM");
  out["rss_GiB_target"] = 12;

  const double bandwidth = kernels::MeasureReadBandwidth(threads);
  out["memory_read_GBps"] = bandwidth;
  const double weight_read_floor_s = weight_gb / bandwidth;
  out["weight_read_floor_s"] = weight_read_floor_s;
  // Multiply-adds per token: every linear weight once (the embedding is a lookup).
  const double linear_weights = static_cast<double>(config.num_layers) *
                                    (4.0 * config.d_model * config.inner_dim() +
                                     (config.gated ? 3.0 : 2.0) * config.d_model * config.d_ff) +
                                1024.0 * 768.0;

  const std::vector<int> vocabulary_ids = encoder->tokenizer().Encode(
      "a person walks forward, turns left and waves with the right hand, then sits down on a "
      "chair and stands up again slowly before walking back to where it started from");
  for (int tokens : {1, 16, 64}) {
    std::vector<int> ids;
    for (int t = 0; t + 1 < tokens; ++t)
      ids.push_back(vocabulary_ids[t % (vocabulary_ids.size() - 1)]);
    ids.push_back(T5Tokenizer::kEos);
    const std::vector<int> mask(ids.size(), 1);
    encoder->Run(ids, mask, 1, tokens);  // warm-up
    std::vector<double> runs;
    for (int r = 0; r < repeats; ++r) {
      const auto start = Clock::now();
      encoder->Run(ids, mask, 1, tokens);
      runs.push_back(Seconds(start));
    }
    const double median = Median(runs);
    const std::string key = "encode_" + std::to_string(tokens) + "_tokens";
    out[key + "_s_median"] = median;
    out[key + "_weights_GBps"] = weight_gb / median;
    out[key + "_GFLOPs"] = 2.0 * linear_weights * tokens / median / 1e9;
    // Within twice the time of reading the weights once, the reads bound it; beyond, the
    // multiply-adds (one per weight and token) do.
    out[key + "_bound"] = median < 2.0 * weight_read_floor_s ? "weight reads" : "arithmetic";
    std::fprintf(stderr, "%d tokens: %.3f s (median of %d)\n", tokens, median, repeats);
  }
  out["encode_16_tokens_s_target"] = 1.5;
  out["peak_rss_GiB"] = ProcStatusGiB("VmHWM");
  std::printf("%s\n", out.dump(2).c_str());
  return 0;
}
