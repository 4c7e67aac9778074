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
  // next step when a step's layers fit there (as the default model's head does), and a panel
  // from memory arrives sooner than with a non-temporal hint (NTA) too. T1 is as fast as T0 on
  // weights in cache and faster than no prefetch on weights from memory; NTA, which keeps the
  // panel out of the caches, is several times slower on both, and so is a whole latent with it.
  kStream,
  kKeep,  // first of several row tiles: into L1 and L2, where the next tiles find it
};
constexpr int kPrefetchBytes = 4096;  // how far ahead of the loads (2 to 8 KB work alike)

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
struct Avx512Row<WeightPrecision::kFloat16> {
  KINEMA_AVX512_INLINE static void Load(const uint8_t* row, __m512* lo, __m512* hi) {
    *lo = _mm512_cvtph_ps(_mm256_load_si256(reinterpret_cast<const __m256i*>(row)));
    *hi = _mm512_cvtph_ps(_mm256_load_si256(reinterpret_cast<const __m256i*>(row + 32)));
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
// sets (k mod U) instead, which is what keeps 1..5-row tiles from being latency bound (a single
// row needs 4 sets to reach 8 chains, 2 to 5 rows need 2).
constexpr int AccumulatorSets(int rows) { return rows >= 6 ? 1 : (rows == 1 ? 4 : 2); }

// The register tile of an R-row tile: U sets of R x 2 vectors of 16 floats (columns 0..15 and
// 16..31). Every helper below is inlined into Tile, so the tile never leaves the registers.
template <int U, int R>
struct Accumulators {
  __m512 lo[U][R];
  __m512 hi[U][R];
};

template <int U, int R>
KINEMA_AVX512_INLINE void ZeroAccumulators(Accumulators<U, R>* acc) {
#pragma GCC unroll 4
  for (int u = 0; u < U; ++u) {
#pragma GCC unroll 8
    for (int r = 0; r < R; ++r) {
      acc->lo[u][r] = _mm512_setzero_ps();
      acc->hi[u][r] = _mm512_setzero_ps();
    }
  }
}

// Prefetches the panel kPrefetchBytes ahead of `row`: one prefetch per cache line of a step of
// kStepBytes (for int8 with U = 1, a step is half a line).
template <Prefetch kPrefetch, int kStepBytes>
KINEMA_AVX512_INLINE void PrefetchAhead(const uint8_t* row) {
  if constexpr (kPrefetch != Prefetch::kNone) {
    constexpr int kLines = std::max(1, kStepBytes / 64);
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
}

// Adds one input feature's term to one set: x[r * ldx] (the feature's value in row r) times
// the panel row `row` (its 32 weights), for the R rows.
template <WeightPrecision P, int R>
KINEMA_AVX512_INLINE void AccumulateFeature(const uint8_t* row, const float* x, ptrdiff_t ldx,
                                            __m512 (&lo)[R], __m512 (&hi)[R]) {
  __m512 w_lo;
  __m512 w_hi;
  Avx512Row<P>::Load(row, &w_lo, &w_hi);
#pragma GCC unroll 8
  for (int r = 0; r < R; ++r) {
    const __m512 xv = _mm512_set1_ps(x[r * ldx]);
    lo[r] = _mm512_fmadd_ps(xv, w_lo, lo[r]);
    hi[r] = _mm512_fmadd_ps(xv, w_hi, hi[r]);
  }
}

// Sums the sets into set 0, pairwise: (0 + 1) + (2 + 3).
template <int U, int R>
KINEMA_AVX512_INLINE void SumSets(Accumulators<U, R>* acc) {
#pragma GCC unroll 4
  for (int step = 1; step < U; step *= 2) {
#pragma GCC unroll 4
    for (int u = 0; u + step < U; u += 2 * step) {
#pragma GCC unroll 8
      for (int r = 0; r < R; ++r) {
        acc->lo[u][r] = _mm512_add_ps(acc->lo[u][r], acc->lo[u + step][r]);
        acc->hi[u][r] = _mm512_add_ps(acc->hi[u][r], acc->hi[u + step][r]);
      }
    }
  }
}

// Scales the sums (int8), adds the bias and the old y (accumulate) and stores rows
// [row0, row0 + R) of the panel's existing columns.
template <WeightPrecision P, int R>
KINEMA_AVX512_INLINE void StoreTile(const PanelJob& job, const PanelColumns& columns, int row0,
                                    const __m512 (&lo)[R], const __m512 (&hi)[R]) {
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
    __m512 a = lo[r];
    __m512 b = hi[r];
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

// rows [row0, row0 + R) x the panel's 32 columns: accumulates the R x 32 tile in registers over
// all input features (feature k into set k mod U, the features after the last whole step of U
// into set 0), then sums the sets and stores the tile.
template <WeightPrecision P, int R, Prefetch kPrefetch>
KINEMA_AVX512 void Tile(const PanelJob& job, const uint8_t* panel, const PanelColumns& columns,
                        int row0) {
  constexpr int kRowBytes = PanelRowBytes(P);
  constexpr int U = AccumulatorSets(R);
  Accumulators<U, R> acc;
  ZeroAccumulators(&acc);
  const ptrdiff_t ldx = job.ldx;
  const float* x = job.x + row0 * ldx;
  const uint8_t* row = panel;
  int k = 0;
  for (; k + U <= job.in; k += U) {
    PrefetchAhead<kPrefetch, U * kRowBytes>(row);
#pragma GCC unroll 4
    for (int u = 0; u < U; ++u, row += kRowBytes) {
      AccumulateFeature<P, R>(row, x + k + u, ldx, acc.lo[u], acc.hi[u]);
    }
  }
  for (; k < job.in; ++k, row += kRowBytes) {
    AccumulateFeature<P, R>(row, x + k, ldx, acc.lo[0], acc.hi[0]);
  }
  SumSets(&acc);
  StoreTile<P, R>(job, columns, row0, acc.lo[0], acc.hi[0]);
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
    case WeightPrecision::kFloat16:
      Panels<WeightPrecision::kFloat16>(job, first_panel, last_panel);
      break;
  }
}

}  // namespace kinema::model::kernels::internal
