// The machine's streaming read bandwidth, the bound of the small-batch kernels
// (model/kernels/packed_linear.h): the benchmarks report their GB/s against it.
#pragma once

#include <cstddef>

namespace kinema::model::kernels {

// GB/s of summing a `bytes` float buffer split into `threads` equal slices, one std::thread
// each (AVX-512 loads when the CPU has them); the median of `repeats` passes, after a first
// pass that touches every page from its reader. Throws std::invalid_argument for threads or
// repeats < 1 or fewer than 256 bytes.
double MeasureReadBandwidth(int threads, size_t bytes = size_t{1} << 30, int repeats = 5);

}  // namespace kinema::model::kernels
