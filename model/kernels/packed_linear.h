// Linear layers for small batches, read at memory bandwidth (plain C++, no LibTorch).
//
// At 1..8 rows a linear layer is a matrix-vector product: each weight is used once per row, so
// the time is the time to stream the weights from memory. BLAS sgemm is tuned for large
// products and reads the weights several times slower than the memory allows at these sizes.
// PackedLinear repacks a weight once, at load, into column panels that one call streams
// strictly sequentially, optionally stored as bfloat16, float16 or int8: half / a quarter of the
// bytes, so up to 2x / 4x faster while a call is memory bound (int8 at 1..2 rows is soon bound by
// the multiply-adds instead: one per weight and row). Activations and accumulation stay float32.
//
// Layout: the output columns are cut into panels of kPanelColumns; a panel holds, for every
// input feature k in order, the kPanelColumns weights of its columns for that k (the last panel
// is padded with zero columns). A call walks each panel once from memory, applying it to all
// rows (in tiles of up to 8 rows held in registers; the panel is re-read from cache for the
// further tiles), so even a 400-row call reads the matrix from memory once.
//
// The fast path uses AVX-512 (chosen at run time, see HasAvx512); other CPUs get a portable
// path with the same results up to float rounding.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace kinema::model::kernels {

enum class WeightPrecision {
  kFloat32,   // exact
  kBFloat16,  // round-to-nearest-even of each weight (8 significant bits)
  kInt8,      // symmetric per output channel: w ~ q * scale, q in [-127, 127]
  kFloat16,   // IEEE half, round-to-nearest-even (11 significant bits; exact for float16 files)
};

// "float32", "bfloat16", "int8", "float16".
const char* WeightPrecisionName(WeightPrecision precision);
// The inverse of WeightPrecisionName. Throws std::invalid_argument naming the bad value and the
// accepted ones.
WeightPrecision ParseWeightPrecision(const std::string& name);

// Output columns per packed panel.
inline constexpr int kPanelColumns = 32;

// float -> bfloat16 bits, rounding to nearest, ties to even (NaN stays a quiet NaN).
uint16_t FloatToBFloat16(float value);
// bfloat16 bits -> float (exact).
float BFloat16ToFloat(uint16_t bits);
// float -> IEEE half bits, rounding to nearest, ties to even (beyond the half range: infinity;
// NaN stays a quiet NaN).
uint16_t FloatToFloat16(float value);
// IEEE half bits -> float (exact, subnormals included).
float Float16ToFloat(uint16_t bits);

class PackedLinear;

// A row-major [out_features, in_features] weight as a file stores it: `data` holds float32
// (kFloat32), IEEE half (kFloat16) or bfloat16 (kBFloat16) elements.
struct WeightView {
  const void* data = nullptr;
  WeightPrecision element = WeightPrecision::kFloat32;
};

namespace detail {
// PackedLinear::Apply with the portable kernel whatever the CPU: for tests that check the
// AVX-512 path against it, and for benchmarks.
void ApplyPortable(const PackedLinear& linear, const float* x, int rows, int ldx, float* y, int ldy,
                   const float* bias, int threads, bool accumulate);
}  // namespace detail

// A Linear layer's weight, packed once at load for reading at memory bandwidth by small
// batches: y[r, :] = x[r, :] . W^T + bias. Immutable once built; copies share the packed
// weights (cheap, and safe to use from several threads at once).
class PackedLinear {
 public:
  PackedLinear() = default;  // empty: in_features() == 0; Apply throws std::logic_error

  // weight: [out_features, in_features] row-major float32, as nn.Linear stores it; only read
  // during the constructor.
  //   kFloat32:  the weights as given.
  //   kBFloat16: each weight rounded to nearest-even bfloat16.
  //   kFloat16:  each weight rounded to nearest-even IEEE half (weights read from a float16
  //              file are held exactly).
  //   kInt8:     per output channel (row of `weight`): scale = max|w| / 127,
  //              q = round(w / scale) clamped to [-127, 127]; an all-zero row gets scale 0
  //              and q = 0 (and so gives exact zeros).
  // Throws std::invalid_argument for a null weight, non-positive sizes, or (kInt8) a
  // non-finite weight.
  PackedLinear(const float* weight, int out_features, int in_features, WeightPrecision precision);
  // The same from a weight in any element type (a 16-bit weight packed at its own precision is
  // copied bit for bit). Large weights are packed by all of OpenMP's threads. Throws
  // std::invalid_argument also for an element type other than float32, float16, bfloat16.
  PackedLinear(WeightView weight, int out_features, int in_features, WeightPrecision precision);

  int in_features() const { return in_features_; }
  int out_features() const { return out_features_; }
  WeightPrecision precision() const { return precision_; }
  // Bytes one Apply reads from the packed weights (the last panel's zero padding included)
  // plus, for kInt8, the per-column scales (4 bytes per padded column):
  //   ceil(out / kPanelColumns) * kPanelColumns * (in * {4, 2, 1, 2} + {0, 0, 4, 0})
  // for float32, bfloat16, int8, float16.
  size_t weight_bytes() const;

  // y = x . W^T (+ bias) (+ y if accumulate):
  //   x    [rows, in_features], row r at x + r * ldx (ldx >= in_features)
  //   y    [rows, out_features], row r at y + r * ldy (ldy >= out_features); must not overlap x
  //   bias [out_features] or null
  // accumulate = false overwrites y; true adds the result into y. Float32 activations and
  // accumulation (weights are widened in registers; for 1..5 rows the sum over k is split into
  // 2 or 4 interleaved partial sums, so results differ from a sequential loop by rounding).
  // Uses up to `threads` OpenMP threads, each computing whole panels of output columns, so the
  // result is the same bits for any thread count (threads <= 1, or a call too small to gain
  // from a second thread: the calling thread only, no parallel region).
  // Allocates nothing. Throws std::invalid_argument for null x/y, rows <= 0 or a short
  // stride, std::logic_error on an empty PackedLinear.
  void Apply(const float* x, int rows, int ldx, float* y, int ldy, const float* bias, int threads,
             bool accumulate = false) const;

  // The weight as this packing holds it, dequantised: [out_features, in_features] row-major.
  std::vector<float> Dequantized() const;
  // kInt8: the per-output-channel scales [out_features]; empty for the other precisions.
  std::vector<float> Scales() const;

 private:
  friend void detail::ApplyPortable(const PackedLinear& linear, const float* x, int rows, int ldx,
                                    float* y, int ldy, const float* bias, int threads,
                                    bool accumulate);
  void Run(bool allow_avx512, const float* x, int rows, int ldx, float* y, int ldy,
           const float* bias, int threads, bool accumulate) const;
  int panels() const { return (out_features_ + kPanelColumns - 1) / kPanelColumns; }

  int in_features_ = 0;
  int out_features_ = 0;
  WeightPrecision precision_ = WeightPrecision::kFloat32;
  // 64-byte aligned, immutable: the panels one after another, then (kInt8) the scales of the
  // padded columns.
  std::shared_ptr<const uint8_t> packed_;
  const float* scales_ = nullptr;  // into packed_; kInt8 only
};

// Whether this CPU runs the AVX-512 path (AVX-512 F, BW, VL and DQ; checked at run time).
bool HasAvx512();

}  // namespace kinema::model::kernels
