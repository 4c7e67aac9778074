// LibTorch runtime settings and the checks that they took effect.
//
// Two traps on Debian 12 motivate this header:
//  * LibTorch starts with a single intra-op thread on these machines, so the thread count is
//    always set explicitly from configuration (default: all cores).
//  * Debian's LibTorch calls whatever libblas.so.3 the alternatives system selects; the reference
//    BLAS is many times slower than OpenBLAS. QueryLoadedBlas() tells which one is in use.
//
// No LibTorch type appears here: translation units that include torch headers are slow to
// compile, so they stay inside model/.
#pragma once

#include <string>

namespace kinema::model {

struct TorchRuntimeConfig {
  int intra_op_threads = 0;  // threads for one operator; 0 = all cores of this machine
};

// Applies `config` to the process-wide LibTorch thread pool (and OpenMP, which OpenBLAS uses).
// Returns the intra-op thread count in effect afterwards.
// Throws std::invalid_argument if intra_op_threads is negative.
// Call from the main thread before inference starts.
int ApplyTorchRuntime(const TorchRuntimeConfig& config);

// Intra-op thread count LibTorch currently reports.
int IntraOpThreads();

// Runs a parallel loop through LibTorch and returns how many distinct workers executed part of
// it: the proof that the configured thread count is actually used, not only stored.
int MeasureParallelWorkers();

// LibTorch's version, e.g. "1.13.0".
std::string TorchVersion();

// Outcome of RunLinearLayerCheck.
struct LinearLayerCheck {
  double max_abs_error = 0.0;  // vs a double-precision loop over the same weights
  double milliseconds = 0.0;   // median time of one forward call
};

// Times a bias-carrying torch::nn::Linear(in_features -> out_features) on a [batch, in_features]
// input (median over `repeats` calls, after one warm-up) and checks its result against a plain
// double-precision computation. This is the operation the diffusion head is made of.
// Throws std::invalid_argument for non-positive sizes.
LinearLayerCheck RunLinearLayerCheck(int in_features, int out_features, int batch, int repeats);

}  // namespace kinema::model
