#include "model/kernels/memory_bandwidth.h"

#include <immintrin.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <memory>
#include <stdexcept>
#include <thread>
#include <vector>

#include "model/kernels/packed_linear.h"

namespace kinema::model::kernels {
namespace {

// The sum of a slice, with AVX-512 loads when the CPU has them (as the kernels use), otherwise
// a plain loop the compiler vectorises.
float SumSliceBaseline(const float* data, size_t count) {
  float partial[8] = {};
  size_t i = 0;
  for (; i + 8 <= count; i += 8) {
    for (int j = 0; j < 8; ++j) partial[j] += data[i + j];
  }
  for (; i < count; ++i) partial[0] += data[i];
  float sum = 0.0f;
  for (float p : partial) sum += p;
  return sum;
}

__attribute__((target("avx512f"))) float SumSliceAvx512(const float* data, size_t count) {
  __m512 a = _mm512_setzero_ps();
  __m512 b = _mm512_setzero_ps();
  __m512 c = _mm512_setzero_ps();
  __m512 d = _mm512_setzero_ps();
  size_t i = 0;
  for (; i + 64 <= count; i += 64) {  // 4 independent chains of 16 floats (one cache line)
    a = _mm512_add_ps(a, _mm512_loadu_ps(data + i));
    b = _mm512_add_ps(b, _mm512_loadu_ps(data + i + 16));
    c = _mm512_add_ps(c, _mm512_loadu_ps(data + i + 32));
    d = _mm512_add_ps(d, _mm512_loadu_ps(data + i + 48));
  }
  alignas(64) float lanes[16];
  _mm512_store_ps(lanes, _mm512_add_ps(_mm512_add_ps(a, b), _mm512_add_ps(c, d)));
  float sum = 0.0f;
  for (float lane : lanes) sum += lane;
  for (; i < count; ++i) sum += data[i];
  return sum;
}

float SumSlice(const float* data, size_t count) {
  return kinema::model::kernels::HasAvx512() ? SumSliceAvx512(data, count)
                                             : SumSliceBaseline(data, count);
}

// Runs task(slice, begin, end) on `threads` threads, one equal slice of [0, count) each.
template <typename Task>
void ForSlices(int threads, size_t count, Task task) {
  std::vector<std::thread> workers;
  for (int t = 1; t < threads; ++t) {
    workers.emplace_back(task, t, count * t / threads, count * (t + 1) / threads);
  }
  task(0, 0, count / threads);
  for (std::thread& worker : workers) worker.join();
}

}  // namespace

double MeasureReadBandwidth(int threads, size_t bytes, int repeats) {
  if (threads < 1 || repeats < 1 || bytes < 64 * sizeof(float)) {
    throw std::invalid_argument(
        "MeasureReadBandwidth: needs threads >= 1, repeats >= 1 and "
        "at least 256 bytes");
  }
  const size_t count = bytes / sizeof(float);
  std::unique_ptr<float, decltype(&std::free)> data(
      static_cast<float*>(std::aligned_alloc(64, (count * sizeof(float) + 63) / 64 * 64)),
      &std::free);
  if (!data) throw std::bad_alloc();
  float* values = data.get();
  ForSlices(threads, count, [values](int, size_t begin, size_t end) {
    std::fill(values + begin, values + end, 1.0f);  // touch each page from its reader
  });
  std::vector<float> totals(threads);
  std::vector<double> rates;
  for (int r = 0; r < repeats; ++r) {
    const auto start = std::chrono::steady_clock::now();
    ForSlices(threads, count, [values, &totals](int slice, size_t begin, size_t end) {
      totals[slice] = SumSlice(values + begin, end - begin);
    });
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    volatile float sink = totals[0];  // the sums are used: the loads cannot be dropped
    (void)sink;
    rates.push_back(count * sizeof(float) / 1e9 / seconds);
  }
  std::sort(rates.begin(), rates.end());
  return rates[rates.size() / 2];
}

}  // namespace kinema::model::kernels
