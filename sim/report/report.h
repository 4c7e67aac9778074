// The verdict on a stream and its written forms: the metrics map and the pass/fail checks
// (each with its metric, value, threshold and direction), the SimReport message, report.json
// and report.md.
//
// Checks (names as in SimReport::checks; thresholds from CheckThresholds):
//   has_frames      at least one frame was accepted
//   input_valid     no frame was rejected or undecodable (hash, joint count, NaN, order)
//   input_complete  input_loss_fraction <= max_input_loss_fraction (missing and late frames)
//   penetration     max_penetration_m <= max_penetration_m
//   above_floor     min_body_height_m >= min_body_height_m
//   body_speed      max_body_speed_mps <= max_body_speed_mps
//   joint_limits    min_limit_margin_rad >= -joint_limit_tolerance_rad (if any joint is limited)
//   joint_speed     max_joint_speed_ratio <= 1 (each joint against its own speed limit)
//   joint_accel     max_joint_accel_radps2 <= max_joint_accel_radps2
//   self_collision  max_self_penetration_m <= max_self_penetration_m
//   foot_sliding    foot_slide_mean_mps <= max_foot_slide_mps
//   support_force   dynamics_unsupported_force_mean_ratio <= max_unsupported_force_ratio
//   zmp             dynamics_zmp_outside_fraction <= max_zmp_outside_fraction   (dynamics)
//   no_fall         physics_falls <= max_falls                              (free physics)
//   tracking        physics_joint_rms_mean_rad <= max_tracking_rms_rad       (free physics)
//   torque          physics_torque_saturation_fraction <= max_torque_saturation_fraction
//   physics_stable  physics_instabilities + assisted_instabilities <= 0
//   assistance      assisted_force_mean_ratio <= max_assist_force_ratio      (assisted)
// With no accepted frame only the first three are judged. A NaN value fails its check. The
// checks named in checks.advisory are reported with their result but left out of the verdict.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "msgs/node_status.h"
#include "sim/sim_settings.h"
#include "sim/validation.h"

namespace kinema::sim {

struct CheckResult {
  std::string name;    // e.g. "penetration"
  std::string metric;  // the metric it judges, e.g. "max_penetration_m"
  double value = 0.0;
  double threshold = 0.0;
  bool at_most = true;  // passes when value <= threshold (false: value >= threshold)
  bool passed = false;
  bool advisory = false;    // reported, not part of the verdict (checks.advisory)
  std::string description;  // one line for people
};

struct Verdict {
  bool passed = false;  // every check not advisory passed
  std::vector<CheckResult> checks;
  std::map<std::string, double> metrics;  // every metric, units in the names
};

Verdict Judge(const ValidationResult& result, const CheckThresholds& thresholds);

// The wire form (msgs/README.md: sim_report).
msgs::SimReport MakeSimReport(const ValidationResult& result, const Verdict& verdict, bool final,
                              uint64_t seq, int64_t t_wall_ns);

// Files of the report, relative to its folder, that report.md links to (empty: not written).
struct ReportFiles {
  std::string contact_sheet;       // "contact_sheet.png"
  std::string video;               // "motion.mp4" or "motion.gif"
  std::vector<std::string> plots;  // "plot_kinematics.png", "plot_physics.png"
  std::vector<std::string> notes;  // e.g. why pictures are missing
};

// report.json: robot, stream, verdict, checks, metrics, the names and times behind the
// extremes, input counters, the thresholds and physics settings used, and the files.
// Deterministic: the same result gives the same bytes (no timestamps).
std::string ReportJson(const ValidationResult& result, const Verdict& verdict,
                       const SimSettings& settings, const ReportFiles& files);
// report.md: the verdict, a table of checks (metric, value, threshold, pass/fail), the main
// metrics per stage, and the pictures.
std::string ReportMarkdown(const ValidationResult& result, const Verdict& verdict,
                           const SimSettings& settings, const ReportFiles& files);

}  // namespace kinema::sim
