// Internal to packed_linear*.cc: the panel kernels behind PackedLinear::Apply.
#pragma once

#include <cstdint>

#include "model/kernels/packed_linear.h"

namespace kinema::model::kernels::internal {

// One Apply call's operands, already checked by PackedLinear::Apply.
struct PanelJob {
  const uint8_t* weights = nullptr;  // the packed panels (64-byte aligned)
  const float* scales = nullptr;     // kInt8: [panels * kPanelColumns]; otherwise null
  int in = 0;                        // in_features
  int out = 0;                       // out_features
  const float* x = nullptr;          // [rows, in], row stride ldx
  int rows = 0;
  int ldx = 0;
  float* y = nullptr;  // [rows, out], row stride ldy
  int ldy = 0;
  const float* bias = nullptr;  // [out] or null
  bool accumulate = false;
};

// Bytes of one input feature's row within a panel (kPanelColumns weights).
constexpr int PanelRowBytes(WeightPrecision precision) {
  return precision == WeightPrecision::kFloat32 ? 4 * kPanelColumns
         : precision == WeightPrecision::kInt8  ? kPanelColumns
                                                : 2 * kPanelColumns;  // bfloat16, float16
}

// The bfloat16 panel row stores column c (of 32) at 16-bit position Bf16Slot(c): columns 0..15
// in the low halves of the 32-bit words and 16..31 in the high halves, so that the AVX-512 path
// widens a whole row with one shift and one mask.
constexpr int Bf16Slot(int column) { return column < 16 ? 2 * column : 2 * (column - 16) + 1; }
// The float16 panel row stores its 32 columns in order (the AVX-512 path converts each half of
// the row with one instruction).

// Computes the output columns of panels [first_panel, last_panel) for all rows of the job.
void RunPanelsPortable(const PanelJob& job, WeightPrecision precision, int first_panel,
                       int last_panel);
// The same with AVX-512 F/BW/VL/DQ instructions; call only when HasAvx512().
void RunPanelsAvx512(const PanelJob& job, WeightPrecision precision, int first_panel,
                     int last_panel);

}  // namespace kinema::model::kernels::internal
