// LibTorch's runtime settings (model/torch/torch_runtime.h), applied and checked.
#include "model/torch/torch_runtime.h"

#include <ATen/Parallel.h>
#include <torch/nn/modules/linear.h>
#include <torch/torch.h>
#include <torch/version.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <mutex>
#include <set>
#include <stdexcept>
#include <thread>
#include <vector>

namespace kinema::model {

int ApplyTorchRuntime(const TorchRuntimeConfig& config) {
  if (config.intra_op_threads < 0) {
    throw std::invalid_argument("intra_op_threads must be >= 0 (0 = all cores), got " +
                                std::to_string(config.intra_op_threads));
  }
  int threads = config.intra_op_threads;
  if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency());
  torch::set_num_threads(threads);  // also sets OpenMP's count, which OpenBLAS follows
  return torch::get_num_threads();
}

int IntraOpThreads() { return torch::get_num_threads(); }

int MeasureParallelWorkers() {
  std::mutex mutex;
  std::set<int> workers;
  // One item per chunk and enough items that every worker gets some; each item does a little
  // work so that one fast worker cannot drain the whole range before the others start.
  const int64_t items = 64 * std::max(1, torch::get_num_threads());
  at::parallel_for(0, items, /*grain_size=*/1, [&](int64_t begin, int64_t end) {
    volatile double sink = 0.0;
    for (int64_t i = begin; i < end; ++i) {
      for (int k = 0; k < 20000; ++k) sink = sink + std::sqrt(static_cast<double>(k + i));
    }
    std::lock_guard<std::mutex> lock(mutex);
    workers.insert(at::get_thread_num());
  });
  return static_cast<int>(workers.size());
}

std::string TorchVersion() { return TORCH_VERSION; }

LinearLayerCheck RunLinearLayerCheck(int in_features, int out_features, int batch, int repeats) {
  if (in_features <= 0 || out_features <= 0 || batch <= 0 || repeats <= 0) {
    throw std::invalid_argument(
        "RunLinearLayerCheck: sizes must be positive, got in=" + std::to_string(in_features) +
        " out=" + std::to_string(out_features) + " batch=" + std::to_string(batch) +
        " repeats=" + std::to_string(repeats));
  }
  torch::InferenceMode inference;
  torch::manual_seed(0);
  torch::nn::Linear linear(torch::nn::LinearOptions(in_features, out_features).bias(true));
  const torch::Tensor input = torch::randn({batch, in_features});

  torch::Tensor output = linear->forward(input);  // warm-up (allocations, thread start)
  std::vector<double> times;
  for (int r = 0; r < repeats; ++r) {
    const auto start = std::chrono::steady_clock::now();
    output = linear->forward(input);
    times.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
            .count());
  }
  std::nth_element(times.begin(), times.begin() + times.size() / 2, times.end());

  const auto w = linear->weight.accessor<float, 2>();
  const auto b = linear->bias.accessor<float, 1>();
  const auto x = input.accessor<float, 2>();
  const auto y = output.accessor<float, 2>();
  double max_error = 0.0;
  for (int n = 0; n < batch; ++n) {
    for (int o = 0; o < out_features; ++o) {
      double expected = b[o];
      for (int i = 0; i < in_features; ++i) expected += static_cast<double>(w[o][i]) * x[n][i];
      max_error = std::max(max_error, std::abs(expected - static_cast<double>(y[n][o])));
    }
  }
  return {max_error, times[times.size() / 2]};
}

}  // namespace kinema::model
