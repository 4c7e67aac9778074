// The realism report of the procedural data set: the generator's jumps against the real clip in
// ../shared/data (a person hopping and jumping, 60 fps), and its walking against published gait
// measurements. Both sides are measured by the same functions (model/dataset/motion_quality.h) from
// joint positions, so the comparison does not depend on the generator's own labels.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "model/dataset/motion_quality.h"

namespace kinema::model {

// Summary of one measured quantity.
struct Distribution {
  int n = 0;
  double mean = 0.0, sd = 0.0, min = 0.0, median = 0.0, max = 0.0;
};
Distribution Summarize(std::vector<double> values);

struct JumpStatistics {
  int clips = 0;
  std::vector<JumpEvent> events;         // every jump found
  std::vector<double> standing_heights;  // m, one per clip
  Distribution flight_time;              // s
  Distribution pelvis_rise;              // m above standing
  Distribution foot_clearance;           // m
  Distribution crouch_depth;             // m below standing
  Distribution hop_length;               // m
  Distribution landing_knee;             // deg
  Distribution standing_height;          // m, pelvis standing height per clip
  int forward = 0, backward = 0, left = 0, right = 0, in_place = 0;  // hop directions (< 10 cm)
};

// Accumulates the jumps of one motion (positions at `fps`) and updates the summaries.
void AddJumps(const std::vector<SmplPose>& poses, double fps, JumpStatistics* stats);

struct GaitStatistics {
  std::string label;  // "slow", "normal", "fast"
  int clips = 0;
  Distribution speed;               // m/s
  Distribution cadence;             // steps/min
  Distribution stride_length;       // m
  Distribution stride_per_leg;      // stride length / leg length (hip joint height standing)
  Distribution step_per_height;     // step length / stature (head joint + 0.1 m)
  Distribution pelvis_oscillation;  // m, peak-to-peak per stride
  Distribution duty_factor;         // stance fraction
};

struct RealismReport {
  JumpStatistics real;               // the real clip
  JumpStatistics generated;          // the generator's jump families
  std::vector<GaitStatistics> gait;  // steady walking by pace
  std::string real_clip_path;
  double generated_seconds = 0.0;  // motion measured, s
};

struct RealismConfig {
  std::string real_clip;  // a 272-dim .npy at real_fps (empty: skip the real side)
  double real_fps = 60.0;
  int jump_clips = 400;  // generated clips of the jump families
  int gait_clips = 150;  // generated steady walking clips per pace
  uint64_t seed = 1;
};

// Measures both sides. Throws what ReadFeatures / DecodeSequence throw for the real clip.
RealismReport BuildRealismReport(const RealismConfig& config);

// The report as Markdown tables (jumps: real vs generated; gait: generated vs published values
// with their sources).
std::string FormatRealismReport(const RealismReport& report);

}  // namespace kinema::model
