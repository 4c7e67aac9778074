// Packing, argument checks, threading and the portable kernel of PackedLinear (the AVX-512
// kernel is in packed_linear_avx512.cc).
#include "model/kernels/packed_linear.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <string>

#include "model/kernels/packed_linear_kernels.h"

namespace kinema::model::kernels {
namespace {

using internal::PanelJob;
using internal::PanelRowBytes;

// A call's work in "bytes": weight bytes + multiply-adds (a core streams weight bytes from L3
// about as fast as it does multiply-adds, so both count about the same). Below this a call on
// one thread takes about as long as waking a sleeping OpenMP worker (OMP_WAIT_POLICY=PASSIVE),
// so a second thread makes it no faster; above it, a second thread does.
constexpr int64_t kMinParallelWork = int64_t{4} << 20;

// Padded columns' worth of scales, 4 bytes each, after the panels (kInt8 only).
size_t ScaleBytes(WeightPrecision precision, int panels) {
  return precision == WeightPrecision::kInt8 ? sizeof(float) * panels * kPanelColumns : 0;
}

size_t PanelBytes(WeightPrecision precision, int in_features) {
  return static_cast<size_t>(in_features) * PanelRowBytes(precision);
}

// Reads the weight of column `column` (of kPanelColumns) for input `k` from a panel.
float PanelWeight(WeightPrecision precision, const uint8_t* panel, int k, int column) {
  const uint8_t* row = panel + static_cast<size_t>(k) * PanelRowBytes(precision);
  switch (precision) {
    case WeightPrecision::kFloat32: {
      float value;
      std::memcpy(&value, row + sizeof(float) * column, sizeof(float));
      return value;
    }
    case WeightPrecision::kBFloat16: {
      uint16_t bits;
      std::memcpy(&bits, row + sizeof(uint16_t) * internal::Bf16Slot(column), sizeof(bits));
      return BFloat16ToFloat(bits);
    }
    case WeightPrecision::kInt8:
      return static_cast<float>(static_cast<int8_t>(row[column]));
    case WeightPrecision::kFloat16: {
      uint16_t bits;
      std::memcpy(&bits, row + sizeof(uint16_t) * column, sizeof(bits));
      return Float16ToFloat(bits);
    }
  }
  return 0.0f;
}

// ---- The portable kernel: the same walk over panels and row tiles as the AVX-512 one (one
// partial sum per output, k in order), in plain C++ that the compiler vectorises for the
// baseline instruction set. ----

constexpr int kPortableTileRows = 4;

// Widens one panel row to kPanelColumns floats (unscaled for kInt8).
void WidenRow(WeightPrecision precision, const uint8_t* row, float* out) {
  switch (precision) {
    case WeightPrecision::kFloat32:
      std::memcpy(out, row, sizeof(float) * kPanelColumns);
      break;
    case WeightPrecision::kBFloat16:
      for (int c = 0; c < kPanelColumns; ++c) {
        uint16_t bits;
        std::memcpy(&bits, row + sizeof(uint16_t) * internal::Bf16Slot(c), sizeof(bits));
        out[c] = BFloat16ToFloat(bits);
      }
      break;
    case WeightPrecision::kInt8:
      for (int c = 0; c < kPanelColumns; ++c) {
        out[c] = static_cast<float>(static_cast<int8_t>(row[c]));
      }
      break;
    case WeightPrecision::kFloat16:
      for (int c = 0; c < kPanelColumns; ++c) {
        uint16_t bits;
        std::memcpy(&bits, row + sizeof(uint16_t) * c, sizeof(bits));
        out[c] = Float16ToFloat(bits);
      }
      break;
  }
}

void PortableTile(const PanelJob& job, WeightPrecision precision, const uint8_t* panel,
                  int first_column, int width, int row0, int tile_rows) {
  float acc[kPortableTileRows][kPanelColumns] = {};
  float w[kPanelColumns];
  const size_t row_bytes = PanelRowBytes(precision);
  for (int k = 0; k < job.in; ++k) {
    WidenRow(precision, panel + k * row_bytes, w);
    for (int r = 0; r < tile_rows; ++r) {
      const float xv = job.x[static_cast<ptrdiff_t>(row0 + r) * job.ldx + k];
      for (int c = 0; c < kPanelColumns; ++c) acc[r][c] += xv * w[c];
    }
  }
  for (int r = 0; r < tile_rows; ++r) {
    float* y = job.y + static_cast<ptrdiff_t>(row0 + r) * job.ldy + first_column;
    for (int c = 0; c < width; ++c) {
      float value = acc[r][c];
      if (precision == WeightPrecision::kInt8) value *= job.scales[first_column + c];
      if (job.bias != nullptr) value += job.bias[first_column + c];
      if (job.accumulate) value += y[c];
      y[c] = value;
    }
  }
}

}  // namespace

namespace internal {

void RunPanelsPortable(const PanelJob& job, WeightPrecision precision, int first_panel,
                       int last_panel) {
  const size_t panel_bytes = PanelBytes(precision, job.in);
  for (int p = first_panel; p < last_panel; ++p) {
    const int first_column = p * kPanelColumns;
    const int width = std::min(kPanelColumns, job.out - first_column);
    for (int row = 0; row < job.rows; row += kPortableTileRows) {
      PortableTile(job, precision, job.weights + p * panel_bytes, first_column, width, row,
                   std::min(kPortableTileRows, job.rows - row));
    }
  }
}

}  // namespace internal

const char* WeightPrecisionName(WeightPrecision precision) {
  switch (precision) {
    case WeightPrecision::kFloat32:
      return "float32";
    case WeightPrecision::kBFloat16:
      return "bfloat16";
    case WeightPrecision::kInt8:
      return "int8";
    case WeightPrecision::kFloat16:
      return "float16";
  }
  return "unknown";
}

WeightPrecision ParseWeightPrecision(const std::string& name) {
  for (WeightPrecision p : {WeightPrecision::kFloat32, WeightPrecision::kBFloat16,
                            WeightPrecision::kInt8, WeightPrecision::kFloat16}) {
    if (name == WeightPrecisionName(p)) return p;
  }
  throw std::invalid_argument("unknown weight precision '" + name +
                              "' (expected float32, bfloat16, int8 or float16)");
}

uint16_t FloatToBFloat16(float value) {
  uint32_t bits;
  std::memcpy(&bits, &value, sizeof(bits));
  if (std::isnan(value)) return static_cast<uint16_t>((bits >> 16) | 0x0040);  // quiet NaN
  // Adding 0x7fff rounds up exactly the values above the halfway point; the low bit of the
  // kept half makes a tie round to the even neighbour. Overflow carries into the exponent
  // (up to infinity), as rounding should.
  const uint32_t lsb = (bits >> 16) & 1u;
  return static_cast<uint16_t>((bits + 0x7fffu + lsb) >> 16);
}

float BFloat16ToFloat(uint16_t bits) {
  const uint32_t wide = static_cast<uint32_t>(bits) << 16;
  float value;
  std::memcpy(&value, &wide, sizeof(value));
  return value;
}

uint16_t FloatToFloat16(float value) {
  uint32_t bits;
  std::memcpy(&bits, &value, sizeof(bits));
  const uint32_t sign = (bits >> 16) & 0x8000u;
  uint32_t magnitude = bits & 0x7fffffffu;
  if (magnitude > 0x7f800000u) {  // NaN: keep the top payload bits, set the quiet bit
    return static_cast<uint16_t>(sign | 0x7e00u | ((magnitude >> 13) & 0x3ffu));
  }
  // 65520 (halfway between the largest half, 65504, and 2^16) and above round to infinity.
  if (magnitude >= 0x477ff000u) return static_cast<uint16_t>(sign | 0x7c00u);
  if (magnitude < 0x38800000u) {  // below 2^-14: a subnormal half, in units of 2^-24
    float scaled;
    std::memcpy(&scaled, &magnitude, sizeof(scaled));
    // Exact scaling by a power of two, then the current (nearest-even) rounding mode.
    return static_cast<uint16_t>(sign |
                                 static_cast<uint32_t>(std::nearbyint(scaled * 16777216.0f)));
  }
  // Normal: rebias the exponent (127 -> 15) and round the 13 dropped mantissa bits to even; a
  // carry out of the mantissa moves to the next binade, as it should.
  magnitude += 0xfffu + ((magnitude >> 13) & 1u);
  return static_cast<uint16_t>(sign | ((magnitude - (uint32_t{112} << 23)) >> 13));
}

float Float16ToFloat(uint16_t bits) {
  const uint32_t sign = static_cast<uint32_t>(bits & 0x8000u) << 16;
  const uint32_t exponent = (bits >> 10) & 0x1fu;
  const uint32_t mantissa = bits & 0x3ffu;
  if (exponent == 0) {  // zero or subnormal: mantissa * 2^-24
    const float value = std::ldexp(static_cast<float>(mantissa), -24);
    return sign ? -value : value;
  }
  const uint32_t wide = exponent == 31 ? sign | 0x7f800000u | (mantissa << 13)
                                       : sign | ((exponent + 112) << 23) | (mantissa << 13);
  float value;
  std::memcpy(&value, &wide, sizeof(value));
  return value;
}

bool HasAvx512() {
  return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
         __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("avx512dq");
}

PackedLinear::PackedLinear(const float* weight, int out_features, int in_features,
                           WeightPrecision precision)
    : PackedLinear(WeightView{weight, WeightPrecision::kFloat32}, out_features, in_features,
                   precision) {}

PackedLinear::PackedLinear(WeightView weight, int out_features, int in_features,
                           WeightPrecision precision)
    : in_features_(in_features), out_features_(out_features), precision_(precision) {
  if (weight.data == nullptr) throw std::invalid_argument("PackedLinear: weight is null");
  if (weight.element == WeightPrecision::kInt8) {
    throw std::invalid_argument("PackedLinear: a weight to pack is float32, float16 or bfloat16");
  }
  if (out_features <= 0) {
    throw std::invalid_argument("PackedLinear: out_features must be positive, got " +
                                std::to_string(out_features));
  }
  if (in_features <= 0) {
    throw std::invalid_argument("PackedLinear: in_features must be positive, got " +
                                std::to_string(in_features));
  }

  const int n_panels = panels();
  const size_t panel_bytes = PanelBytes(precision, in_features);
  const size_t weights_bytes = panel_bytes * n_panels;
  const size_t total = weights_bytes + ScaleBytes(precision, n_panels);
  const size_t allocated = (total + 63) / 64 * 64;  // aligned_alloc wants a multiple
  uint8_t* data = static_cast<uint8_t*>(std::aligned_alloc(64, allocated));
  if (data == nullptr) throw std::bad_alloc();
  packed_ = std::shared_ptr<const uint8_t>(
      data, [](const uint8_t* p) { std::free(const_cast<uint8_t*>(p)); });

  // Element i of the weight as float, and (16-bit elements) as its bits.
  const WeightPrecision element = weight.element;
  const auto bits_at = [&weight](size_t i) {
    uint16_t bits;
    std::memcpy(&bits, static_cast<const uint8_t*>(weight.data) + 2 * i, sizeof(bits));
    return bits;
  };
  const auto value_at = [&weight, element, &bits_at](size_t i) {
    switch (element) {
      case WeightPrecision::kFloat16:
        return Float16ToFloat(bits_at(i));
      case WeightPrecision::kBFloat16:
        return BFloat16ToFloat(bits_at(i));
      default: {
        float value;
        std::memcpy(&value, static_cast<const uint8_t*>(weight.data) + 4 * i, sizeof(value));
        return value;
      }
    }
  };

  std::vector<float> scales;
  if (precision == WeightPrecision::kInt8) {
    scales.assign(static_cast<size_t>(n_panels) * kPanelColumns, 0.0f);
    for (int o = 0; o < out_features; ++o) {
      float max_abs = 0.0f;
      for (int k = 0; k < in_features; ++k) {
        const float w = value_at(static_cast<size_t>(o) * in_features + k);
        if (!std::isfinite(w)) {  // (packed_ frees the buffer)
          throw std::invalid_argument("PackedLinear: int8 needs finite weights, got " +
                                      std::to_string(w) + " at [" + std::to_string(o) + ", " +
                                      std::to_string(k) + "]");
        }
        max_abs = std::max(max_abs, std::abs(w));
      }
      scales[o] = max_abs / 127.0f;
    }
    std::memcpy(data + weights_bytes, scales.data(), sizeof(float) * scales.size());
    scales_ = reinterpret_cast<const float*>(data + weights_bytes);
  }

  const size_t row_bytes = PanelRowBytes(precision);
  const bool copy_bits = precision == element && precision != WeightPrecision::kFloat32;
  const int64_t work = static_cast<int64_t>(out_features) * in_features;
#pragma omp parallel for schedule(static) if (work >= (int64_t{1} << 22))
  for (int p = 0; p < n_panels; ++p) {
    uint8_t* panel = data + p * panel_bytes;
    std::memset(panel, 0, panel_bytes);  // the padding columns of a partial panel
    const int width = std::min(kPanelColumns, out_features - p * kPanelColumns);
    for (int c = 0; c < width; ++c) {
      const int o = p * kPanelColumns + c;
      const size_t first = static_cast<size_t>(o) * in_features;
      const size_t slot = precision == WeightPrecision::kBFloat16
                              ? sizeof(uint16_t) * internal::Bf16Slot(c)
                              : static_cast<size_t>(c) * (row_bytes / kPanelColumns);
      for (int k = 0; k < in_features; ++k) {
        uint8_t* cell = panel + k * row_bytes + slot;
        if (copy_bits) {
          const uint16_t bits = bits_at(first + k);
          std::memcpy(cell, &bits, sizeof(bits));
          continue;
        }
        const float w = value_at(first + k);
        switch (precision) {
          case WeightPrecision::kFloat32:
            std::memcpy(cell, &w, sizeof(float));
            break;
          case WeightPrecision::kBFloat16: {
            const uint16_t bits = FloatToBFloat16(w);
            std::memcpy(cell, &bits, sizeof(bits));
            break;
          }
          case WeightPrecision::kFloat16: {
            const uint16_t bits = FloatToFloat16(w);
            std::memcpy(cell, &bits, sizeof(bits));
            break;
          }
          case WeightPrecision::kInt8: {
            const float scale = scales[o];
            const float q =
                scale > 0.0f ? std::clamp(std::round(w / scale), -127.0f, 127.0f) : 0.0f;
            *cell = static_cast<uint8_t>(static_cast<int8_t>(q));
            break;
          }
        }
      }
    }
  }
  // The bytes after the panels that no panel covers (the allocation's rounding, int8's scales
  // are written above).
  const size_t covered = weights_bytes + ScaleBytes(precision, n_panels);
  std::memset(data + covered, 0, allocated - covered);
}

size_t PackedLinear::weight_bytes() const {
  if (in_features_ == 0) return 0;
  return PanelBytes(precision_, in_features_) * panels() + ScaleBytes(precision_, panels());
}

void PackedLinear::Apply(const float* x, int rows, int ldx, float* y, int ldy, const float* bias,
                         int threads, bool accumulate) const {
  Run(/*allow_avx512=*/true, x, rows, ldx, y, ldy, bias, threads, accumulate);
}

void PackedLinear::Run(bool allow_avx512, const float* x, int rows, int ldx, float* y, int ldy,
                       const float* bias, int threads, bool accumulate) const {
  if (in_features_ == 0) {
    throw std::logic_error("PackedLinear::Apply: the layer is empty (default-constructed)");
  }
  // (Messages are built only on failure: a call allocates nothing.)
  if (x == nullptr) throw std::invalid_argument("PackedLinear::Apply: x is null");
  if (y == nullptr) throw std::invalid_argument("PackedLinear::Apply: y is null");
  if (rows <= 0) {
    throw std::invalid_argument("PackedLinear::Apply: rows must be positive, got " +
                                std::to_string(rows));
  }
  if (ldx < in_features_) {
    throw std::invalid_argument("PackedLinear::Apply: ldx must be >= in_features (" +
                                std::to_string(in_features_) + "), got " + std::to_string(ldx));
  }
  if (ldy < out_features_) {
    throw std::invalid_argument("PackedLinear::Apply: ldy must be >= out_features (" +
                                std::to_string(out_features_) + "), got " + std::to_string(ldy));
  }

  PanelJob job;
  job.weights = packed_.get();
  job.scales = scales_;
  job.in = in_features_;
  job.out = out_features_;
  job.x = x;
  job.rows = rows;
  job.ldx = ldx;
  job.y = y;
  job.ldy = ldy;
  job.bias = bias;
  job.accumulate = accumulate;

  const bool avx512 = allow_avx512 && HasAvx512();
  const WeightPrecision precision = precision_;
  const auto run = [&job, avx512, precision](int first, int last) {
    if (avx512) {
      internal::RunPanelsAvx512(job, precision, first, last);
    } else {
      internal::RunPanelsPortable(job, precision, first, last);
    }
  };

  const int n_panels = panels();
  const int64_t work = static_cast<int64_t>(weight_bytes()) +
                       static_cast<int64_t>(rows) * in_features_ * out_features_;
  const int team = work < kMinParallelWork ? 1 : std::min(threads, n_panels);
  if (team <= 1) {
    run(0, n_panels);
    return;
  }
  // Panels handed out by OpenMP's guided schedule: each thread first takes a large contiguous
  // block (so that it streams memory sequentially), then smaller ones. Against a static split
  // (or a dynamic one with small chunks) it is as fast when all threads start at once, and faster
  // when a sleeping worker wakes late (OMP_WAIT_POLICY=PASSIVE), which would otherwise hold up
  // the end of a call that lasts not much longer than the wake-up: the threads already running
  // take over its share. Each panel's columns are computed by one thread with the same code, so
  // the result does not depend on the thread count.
#pragma omp parallel for num_threads(team) schedule(guided)
  for (int p = 0; p < n_panels; ++p) run(p, p + 1);
}

std::vector<float> PackedLinear::Dequantized() const {
  std::vector<float> weight(static_cast<size_t>(out_features_) * in_features_);
  const size_t panel_bytes = PanelBytes(precision_, in_features_);
  for (int o = 0; o < out_features_; ++o) {
    const uint8_t* panel = packed_.get() + (o / kPanelColumns) * panel_bytes;
    const float scale = precision_ == WeightPrecision::kInt8 ? scales_[o] : 1.0f;
    for (int k = 0; k < in_features_; ++k) {
      weight[static_cast<size_t>(o) * in_features_ + k] =
          PanelWeight(precision_, panel, k, o % kPanelColumns) * scale;
    }
  }
  return weight;
}

std::vector<float> PackedLinear::Scales() const {
  if (precision_ != WeightPrecision::kInt8 || scales_ == nullptr) return {};
  return std::vector<float>(scales_, scales_ + out_features_);
}

namespace detail {

void ApplyPortable(const PackedLinear& linear, const float* x, int rows, int ldx, float* y, int ldy,
                   const float* bias, int threads, bool accumulate) {
  linear.Run(/*allow_avx512=*/false, x, rows, ldx, y, ldy, bias, threads, accumulate);
}

}  // namespace detail

}  // namespace kinema::model::kernels
