// PackedLinear (model/kernels/packed_linear.h) against LibTorch's nn::Linear on OpenBLAS, at the
// diffusion head's 1792x1792 linear (1..8 rows: the conditional + unconditional batch) and the
// modulation GEMM (1792 -> 29 * 1792 = 51968 columns at 20 and 100 rows), plus the machine's
// streaming memory bandwidth to read the GB/s against.
//
//   OMP_WAIT_POLICY=PASSIVE build/bench/packed_linear_bench --benchmark_repetitions=3
//       --benchmark_report_aggregates_only=true
//
// weights_GBps is the packed weight bytes (PackedLinear::weight_bytes; for OpenBLAS the float32
// matrix) over the time of one call. BM_PackedLinear1792 calls one matrix over and over, so
// its weights come from the L3 cache (12.8 MB in float32), like OpenBLAS's in
// BM_TorchLinear1792; BM_PackedLinear1792Cold cycles through 256 MB of copies so that every
// call reads its weights from memory, as the 9-block head does.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <tuple>
#include <vector>

#include "model/kernels/memory_bandwidth.h"
#include "model/kernels/packed_linear.h"
#include "model/torch/torch_runtime.h"

namespace {

using kinema::model::kernels::PackedLinear;
using kinema::model::kernels::WeightPrecision;

constexpr int kWidth = 1792;                      // the diffusion head's width
constexpr int kModulationOut = 29 * kWidth;       // 9 blocks x 3 x 1792 + 2 x 1792
constexpr size_t kColdBytes = size_t{256} << 20;  // copies that no cache holds

WeightPrecision PrecisionArg(int64_t index) { return static_cast<WeightPrecision>(index); }

std::vector<float> RandomValues(size_t count, uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> normal(0.0f, 0.02f);
  std::vector<float> values(count);
  for (float& v : values) v = normal(rng);
  return values;
}

// `copies` distinct packings of one random [out, in] weight; built once per process (packing
// 256 MB takes a few seconds, and Google Benchmark calls a benchmark function several times).
const std::vector<PackedLinear>& Layers(int out, int in, WeightPrecision precision, int copies) {
  static std::map<std::tuple<int, int, int, int>, std::vector<PackedLinear>> cache;
  auto& layers = cache[{out, in, static_cast<int>(precision), copies}];
  if (layers.empty()) {
    const std::vector<float> weight = RandomValues(static_cast<size_t>(out) * in, 1);
    for (int c = 0; c < copies; ++c) layers.emplace_back(weight.data(), out, in, precision);
  }
  return layers;
}

// Times one Apply per iteration, cycling through `layers`.
void RunPacked(benchmark::State& state, const std::vector<PackedLinear>& layers, int rows,
               int threads) {
  const PackedLinear& first = layers.front();
  const std::vector<float> x = RandomValues(static_cast<size_t>(rows) * first.in_features(), 2);
  const std::vector<float> bias = RandomValues(first.out_features(), 3);
  std::vector<float> y(static_cast<size_t>(rows) * first.out_features());
  size_t next = 0;
  double seconds = 0.0;
  for (auto _ : state) {
    const PackedLinear& layer = layers[next];
    next = (next + 1) % layers.size();
    const auto start = std::chrono::steady_clock::now();
    layer.Apply(x.data(), rows, first.in_features(), y.data(), first.out_features(), bias.data(),
                threads);
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    benchmark::DoNotOptimize(y.data());
    state.SetIterationTime(elapsed);
    seconds += elapsed;
  }
  const double calls = static_cast<double>(state.iterations());
  state.counters["weights_GBps"] = first.weight_bytes() * calls / 1e9 / seconds;
  state.SetLabel(std::string(WeightPrecisionName(first.precision())) +
                 (kinema::model::kernels::HasAvx512() ? " avx512" : " portable"));
}

void BM_PackedLinear1792(benchmark::State& state) {
  const WeightPrecision precision = PrecisionArg(state.range(0));
  RunPacked(state, Layers(kWidth, kWidth, precision, 1), static_cast<int>(state.range(1)),
            static_cast<int>(state.range(2)));
}
BENCHMARK(BM_PackedLinear1792)
    ->ArgsProduct({{0, 1, 2}, {1, 2, 4, 8}, {1, 2}})
    ->ArgNames({"precision", "rows", "threads"})
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond);

void BM_PackedLinear1792Cold(benchmark::State& state) {
  const WeightPrecision precision = PrecisionArg(state.range(0));
  const size_t bytes_per_weight = precision == WeightPrecision::kFloat32    ? 4
                                  : precision == WeightPrecision::kBFloat16 ? 2
                                                                            : 1;
  const int copies = static_cast<int>(kColdBytes / (bytes_per_weight * kWidth * kWidth)) + 1;
  RunPacked(state, Layers(kWidth, kWidth, precision, copies), static_cast<int>(state.range(1)),
            static_cast<int>(state.range(2)));
}
BENCHMARK(BM_PackedLinear1792Cold)
    ->ArgsProduct({{0, 1, 2}, {2, 8}, {1, 2}})
    ->ArgNames({"precision", "rows", "threads"})
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond);

// LibTorch / OpenBLAS: each iteration is RunLinearLayerCheck's median over 5 calls (its double
// precision check, untimed, makes an iteration slow, hence the fixed iteration count).
void RunTorch(benchmark::State& state, int out, int rows, int threads, int repeats) {
  kinema::model::ApplyTorchRuntime({threads});
  double milliseconds = 0.0;
  double total = 0.0;
  for (auto _ : state) {
    milliseconds = kinema::model::RunLinearLayerCheck(kWidth, out, rows, repeats).milliseconds;
    state.SetIterationTime(milliseconds / 1e3);
    total += milliseconds / 1e3;
  }
  const double calls = static_cast<double>(state.iterations());
  state.counters["weights_GBps"] = 4.0 * out * kWidth * calls / 1e9 / total;
  state.SetLabel("float32 torch");
}

void BM_TorchLinear1792(benchmark::State& state) {
  RunTorch(state, kWidth, static_cast<int>(state.range(0)), static_cast<int>(state.range(1)), 5);
}
BENCHMARK(BM_TorchLinear1792)
    ->ArgsProduct({{1, 2, 4, 8}, {1, 2}})
    ->ArgNames({"rows", "threads"})
    ->UseManualTime()
    ->Iterations(20)
    ->Unit(benchmark::kMillisecond);

void BM_PackedModulation(benchmark::State& state) {
  const WeightPrecision precision = PrecisionArg(state.range(0));
  RunPacked(state, Layers(kModulationOut, kWidth, precision, 1), static_cast<int>(state.range(1)),
            static_cast<int>(state.range(2)));
}
BENCHMARK(BM_PackedModulation)
    ->ArgsProduct({{0, 1, 2}, {20, 100}, {1, 2}})
    ->ArgNames({"precision", "rows", "threads"})
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond);

void BM_TorchModulation(benchmark::State& state) {
  RunTorch(state, kModulationOut, static_cast<int>(state.range(0)),
           static_cast<int>(state.range(1)), 3);
}
BENCHMARK(BM_TorchModulation)
    ->ArgsProduct({{20, 100}, {1, 2}})
    ->ArgNames({"rows", "threads"})
    ->UseManualTime()
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);

void BM_MemoryBandwidth(benchmark::State& state) {
  const int threads = static_cast<int>(state.range(0));
  double gbps = 0.0;
  for (auto _ : state) {
    gbps = kinema::model::kernels::MeasureReadBandwidth(threads, size_t{1} << 30, 1);
    state.SetIterationTime((size_t{1} << 30) / 1e9 / gbps);
  }
  state.counters["GBps"] = gbps;
}
BENCHMARK(BM_MemoryBandwidth)
    ->Arg(1)
    ->Arg(2)
    ->ArgNames({"threads"})
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
