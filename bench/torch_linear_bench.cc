// The diffusion head's building block, a 1792x1792 linear layer, at the batch sizes sampling
// uses (2 = conditional + unconditional). Shows the BLAS trap: with the reference BLAS this is
// many times slower than with OpenBLAS.
//
//   build/bench/torch_linear_bench --benchmark_format=json --benchmark_repetitions=5
//       --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include "model/torch/blas_info.h"
#include "model/torch/torch_runtime.h"

namespace {

void BM_Linear1792(benchmark::State& state) {
  const int threads = static_cast<int>(state.range(0));
  const int batch = static_cast<int>(state.range(1));
  kinema::model::ApplyTorchRuntime({threads});
  double milliseconds = 0.0;
  for (auto _ : state) {
    // One timed call per iteration; the helper's own median over 5 calls is what is reported.
    milliseconds = kinema::model::RunLinearLayerCheck(1792, 1792, batch, 5).milliseconds;
    state.SetIterationTime(milliseconds / 1e3);
  }
  const kinema::model::BlasInfo blas = kinema::model::QueryLoadedBlas();
  state.SetLabel(std::string(kinema::model::BlasVendorName(blas.vendor)) + " " + blas.threading);
  state.counters["weights_GBps"] = 4.0 * 1792 * 1792 / 1e9 / (milliseconds / 1e3);
}
BENCHMARK(BM_Linear1792)
    ->ArgsProduct({{1, 2}, {1, 2, 8}})
    ->ArgNames({"threads", "batch"})
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
