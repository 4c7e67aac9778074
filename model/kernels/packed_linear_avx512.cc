// The AVX-512 panel kernels. Every function here carries the AVX-512 target attribute (never
// a file-wide -mavx512f or target pragma), so the rest of the binary, including the standard
// library templates this file instantiates, still runs on CPUs without AVX-512; the caller
// picks this path only when HasAvx512().
#include <immintrin.h>

#include <algorithm>
#include <cstddef>

#include "model/kernels/packed_linear_kernels.h"

// GCC 12 reports the `_mm512_undefined_*()` pass-through operand inside its own unmasked
// intrinsics (shift, widen, convert) as maybe-uninitialized once they are inlined here.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"

#define KINEMA_AVX512 __attribute__((target("avx512f,avx512bw,avx512vl,avx512dq")))
#define KINEMA_AVX512_INLINE \
  __attribute__((target("avx512f,avx512bw,avx512vl,avx512dq"), always_inline)) inline

namespace kinema::model::kernels::internal {
namespace {

constexpr int kMaxTileRows = 8;  // rows per register tile: 8 x 2 accumulators of 16 floats

// Software prefetch of the panel ahead of the loads. The hardware prefetcher alone leaves the
// FMA loop well short of the memory bandwidth that a plain streaming sum reaches.
enum class Prefetch {
  kNone,  // the panel is already in cache (second and later row tiles)
  // Read once (a single row tile): into L2, not L1. The panel of one call passes through L1
  // once, so it need not displace what is there; it stays in L2 and the L3 behind it for the
  // next step when a step's layers fit there (the default model's head: 3.5 MB of float32 per
  // step), and a panel from memory arrives sooner than with NTA too. Measured on a 2-core Xeon
  // VM (AVX-512, 2 MB of L2 per core), 1792x1792 at 2 rows on 1 thread, hot / cold: this hint
  // (T1) 0.44 / 0.65 ms in float32, 0.22 / 0.34 in bfloat16; non-temporal (NTA), which an
  // earlier VM had measured fastest for cold weights, 1.70 / 1.85 and 0.76 / 0.78 here; T0 as
  // T1; no prefetch 0.44 / 1.01 in float32. The default model's latent: 31.9 ms with NTA, 9.7
  // with T1.
  kStream,
  kKeep,  // first of several row tiles: into L1 and L2, where the next tiles find it
};
constexpr int kPrefetchBytes = 4096;  // how far ahead of the loads (measured: 2..8 KB all good)

// Widens one panel row (the 32 weights of one input feature) to two vectors: columns 0..15
// and 16..31.
template <WeightPrecision P>
struct Avx512Row;

template <>
struct Avx512Row<WeightPrecision::kFloat32> {
  KINEMA_AVX512_INLINE static void Load(const uint8_t* row, __m512* lo, __m512* hi) {
    *lo = _mm512_load_ps(row);
    *hi = _mm512_load_ps(row + 64);
  }
};

template <>
struct Avx512Row<WeightPrecision::kBFloat16> {
  // Each 32-bit word holds column j in its low half and column 16 + j in its high half
  // (Bf16Slot); a bfloat16 is the high half of the float it stands for.
  KINEMA_AVX512_INLINE static void Load(const uint8_t* row, __m512* lo, __m512* hi) {
    const __m512i words = _mm512_load_si512(row);
    *lo = _mm512_castsi512_ps(_mm512_slli_epi32(words, 16));
    *hi = _mm512_castsi512_ps(_mm512_and_si512(words, _mm512_set1_epi32(-65536)));
  }
};

template <>
struct Avx512Row<WeightPrecision::kInt8> {
  KINEMA_AVX512_INLINE static void Load(const uint8_t* row, __m512* lo, __m512* hi) {
    // Two 16-byte loads that the widening instruction takes as its memory operand (one 32-byte
    // load would need an extra cross-lane extract; the int8 path is bound by these µops).
    const __m128i* bytes = reinterpret_cast<const __m128i*>(row);
    *lo = _mm512_cvtepi32_ps(_mm512_cvtepi8_epi32(_mm_load_si128(bytes)));
    *hi = _mm512_cvtepi32_ps(_mm512_cvtepi8_epi32(_mm_load_si128(bytes + 1)));
  }
};

// Columns of the panel that exist (the last panel may be partial), as two 16-lane masks.
struct PanelColumns {
  int first = 0;  // index of the panel's first output column
  __mmask16 lo = 0xffff;
  __mmask16 hi = 0xffff;
};

// Independent accumulator sets for an R-row tile: a fused multiply-add has a latency of 4
// cycles and two issue each cycle, so at least 8 independent chains are needed to keep the FMA
// units busy. R rows x 2 vectors give 2R chains; fewer rows split the input features between U
// sets (k mod U) instead, which is what keeps 1..5-row tiles from being latency bound
// (measured at 1792x1792, int8: 1 row 0.076 -> 0.053 ms with U = 4, 4 rows 0.13 -> 0.11 with
// U = 2).
constexpr int AccumulatorSets(int rows) { return rows >= 6 ? 1 : (rows == 1 ? 4 : 2); }

// rows [row0, row0 + R) x the panel's 32 columns: accumulates the R x 32 tile in registers over
// all input features, then scales (int8), adds bias and the old y (accumulate) and stores.
template <WeightPrecision P, int R, Prefetch kPrefetch>
KINEMA_AVX512 void Tile(const PanelJob& job, const uint8_t* panel, const PanelColumns& columns,
                        int row0) {
  constexpr int kRowBytes = PanelRowBytes(P);
  constexpr int U = AccumulatorSets(R);
  __m512 lo[U][R];
  __m512 hi[U][R];
#pragma GCC unroll 4
  for (int u = 0; u < U; ++u) {
#pragma GCC unroll 8
    for (int r = 0; r < R; ++r) {
      lo[u][r] = _mm512_setzero_ps();
      hi[u][r] = _mm512_setzero_ps();
    }
  }
  const ptrdiff_t ldx = job.ldx;
  const float* x = job.x + row0 * ldx;
  const uint8_t* row = panel;
  int k = 0;
  for (; k + U <= job.in; k += U) {
    if constexpr (kPrefetch != Prefetch::kNone) {
      // One prefetch per cache line of this step (for int8 with U = 1, a step is half a line).
      constexpr int kLines = std::max(1, U * kRowBytes / 64);
      const char* ahead = reinterpret_cast<const char*>(row) + kPrefetchBytes;
#pragma GCC unroll 8
      for (int l = 0; l < kLines; ++l) {
        if constexpr (kPrefetch == Prefetch::kStream) {
          _mm_prefetch(ahead + 64 * l, _MM_HINT_T1);
        } else {
          _mm_prefetch(ahead + 64 * l, _MM_HINT_T0);
        }
      }
    }
#pragma GCC unroll 4
    for (int u = 0; u < U; ++u, row += kRowBytes) {
      __m512 w_lo;
      __m512 w_hi;
      Avx512Row<P>::Load(row, &w_lo, &w_hi);
#pragma GCC unroll 8
      for (int r = 0; r < R; ++r) {
        const __m512 xv = _mm512_set1_ps(x[r * ldx + k + u]);
        lo[u][r] = _mm512_fmadd_ps(xv, w_lo, lo[u][r]);
        hi[u][r] = _mm512_fmadd_ps(xv, w_hi, hi[u][r]);
      }
    }
  }
  for (; k < job.in; ++k, row += kRowBytes) {
    __m512 w_lo;
    __m512 w_hi;
    Avx512Row<P>::Load(row, &w_lo, &w_hi);
#pragma GCC unroll 8
    for (int r = 0; r < R; ++r) {
      const __m512 xv = _mm512_set1_ps(x[r * ldx + k]);
      lo[0][r] = _mm512_fmadd_ps(xv, w_lo, lo[0][r]);
      hi[0][r] = _mm512_fmadd_ps(xv, w_hi, hi[0][r]);
    }
  }
  // Sum the sets pairwise: (0 + 1) + (2 + 3).
#pragma GCC unroll 4
  for (int step = 1; step < U; step *= 2) {
#pragma GCC unroll 4
    for (int u = 0; u + step < U; u += 2 * step) {
#pragma GCC unroll 8
      for (int r = 0; r < R; ++r) {
        lo[u][r] = _mm512_add_ps(lo[u][r], lo[u + step][r]);
        hi[u][r] = _mm512_add_ps(hi[u][r], hi[u + step][r]);
      }
    }
  }

  const int c = columns.first;
  __m512 scale_lo = _mm512_setzero_ps();
  __m512 scale_hi = _mm512_setzero_ps();
  if constexpr (P == WeightPrecision::kInt8) {
    scale_lo = _mm512_loadu_ps(job.scales + c);
    scale_hi = _mm512_loadu_ps(job.scales + c + 16);
  }
  __m512 bias_lo = _mm512_setzero_ps();
  __m512 bias_hi = _mm512_setzero_ps();
  if (job.bias != nullptr) {
    bias_lo = _mm512_maskz_loadu_ps(columns.lo, job.bias + c);
    bias_hi = _mm512_maskz_loadu_ps(columns.hi, job.bias + c + 16);
  }
#pragma GCC unroll 8
  for (int r = 0; r < R; ++r) {
    float* y = job.y + static_cast<ptrdiff_t>(row0 + r) * job.ldy + c;
    __m512 a = lo[0][r];
    __m512 b = hi[0][r];
    if constexpr (P == WeightPrecision::kInt8) {
      a = _mm512_mul_ps(a, scale_lo);
      b = _mm512_mul_ps(b, scale_hi);
    }
    a = _mm512_add_ps(a, bias_lo);
    b = _mm512_add_ps(b, bias_hi);
    if (job.accumulate) {
      a = _mm512_add_ps(a, _mm512_maskz_loadu_ps(columns.lo, y));
      b = _mm512_add_ps(b, _mm512_maskz_loadu_ps(columns.hi, y + 16));
    }
    _mm512_mask_storeu_ps(y, columns.lo, a);
    _mm512_mask_storeu_ps(y + 16, columns.hi, b);
  }
}

// Tile<P, rows, M> for a run-time rows in 1..kMaxTileRows.
template <WeightPrecision P, Prefetch M>
KINEMA_AVX512 void TileOf(int rows, const PanelJob& job, const uint8_t* panel,
                          const PanelColumns& columns, int row0) {
  switch (rows) {
    case 1:
      return Tile<P, 1, M>(job, panel, columns, row0);
    case 2:
      return Tile<P, 2, M>(job, panel, columns, row0);
    case 3:
      return Tile<P, 3, M>(job, panel, columns, row0);
    case 4:
      return Tile<P, 4, M>(job, panel, columns, row0);
    case 5:
      return Tile<P, 5, M>(job, panel, columns, row0);
    case 6:
      return Tile<P, 6, M>(job, panel, columns, row0);
    case 7:
      return Tile<P, 7, M>(job, panel, columns, row0);
    default:
      return Tile<P, 8, M>(job, panel, columns, row0);
  }
}

template <WeightPrecision P>
KINEMA_AVX512 void Panels(const PanelJob& job, int first_panel, int last_panel) {
  const size_t panel_bytes = static_cast<size_t>(job.in) * PanelRowBytes(P);
  for (int p = first_panel; p < last_panel; ++p) {
    const uint8_t* panel = job.weights + p * panel_bytes;
    PanelColumns columns;
    columns.first = p * kPanelColumns;
    const int width = std::min(kPanelColumns, job.out - columns.first);
    if (width < 16) {
      columns.lo = static_cast<__mmask16>((1u << width) - 1);
      columns.hi = 0;
    } else if (width < 32) {
      columns.hi = static_cast<__mmask16>((1u << (width - 16)) - 1);
    }
    if (job.rows <= kMaxTileRows) {
      // One tile: the panel is read once, straight from memory.
      TileOf<P, Prefetch::kStream>(job.rows, job, panel, columns, 0);
      continue;
    }
    // Several tiles: the first reads the panel from memory into cache, the others reuse it.
    Tile<P, kMaxTileRows, Prefetch::kKeep>(job, panel, columns, 0);
    for (int row = kMaxTileRows; row < job.rows; row += kMaxTileRows) {
      TileOf<P, Prefetch::kNone>(std::min(kMaxTileRows, job.rows - row), job, panel, columns, row);
    }
  }
}

}  // namespace

KINEMA_AVX512 void RunPanelsAvx512(const PanelJob& job, WeightPrecision precision, int first_panel,
                                   int last_panel) {
  switch (precision) {
    case WeightPrecision::kFloat32:
      Panels<WeightPrecision::kFloat32>(job, first_panel, last_panel);
      break;
    case WeightPrecision::kBFloat16:
      Panels<WeightPrecision::kBFloat16>(job, first_panel, last_panel);
      break;
    case WeightPrecision::kInt8:
      Panels<WeightPrecision::kInt8>(job, first_panel, last_panel);
      break;
  }
}

}  // namespace kinema::model::kernels::internal
