#include "sim/report/report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <initializer_list>
#include <limits>
#include <nlohmann/json.hpp>
#include <ostream>
#include <sstream>

namespace kinema::sim {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double Finite(double v) { return std::isfinite(v) ? v : kNaN; }

void AddCheck(Verdict* v, const std::string& name, const std::string& metric, bool at_most,
              double threshold, const std::string& description) {
  CheckResult c;
  c.name = name;
  c.metric = metric;
  const auto it = v->metrics.find(metric);
  c.value = it == v->metrics.end() ? kNaN : it->second;
  c.threshold = threshold;
  c.at_most = at_most;
  c.passed = !std::isnan(c.value) && (at_most ? c.value <= threshold : c.value >= threshold);
  c.description = description;
  v->checks.push_back(c);
}

using Metrics = std::map<std::string, double>;

// A metric's name and value in a table of metrics (counts become doubles).
struct Metric {
  template <typename T>
  Metric(const char* name, T value) : name(name), value(static_cast<double>(value)) {}
  const char* name;
  double value;
};

// Sets each metric, its name prefixed with `prefix`.
void Put(Metrics* metrics, const std::string& prefix, std::initializer_list<Metric> values) {
  for (const Metric& metric : values) (*metrics)[prefix + metric.name] = metric.value;
}

void PutTracking(Metrics* m, const std::string& prefix, const TrackingSummary& t) {
  Put(m, prefix,
      {{"joint_rms_mean_rad", t.joint_rms_mean_rad},
       {"joint_rms_max_rad", t.joint_rms_max_rad},
       {"max_joint_error_rad", t.max_joint_error_rad},
       {"root_error_mean_m", t.root_position_error_mean_m},
       {"root_error_max_m", t.root_position_error_max_m},
       {"torque_ratio_max", t.torque_ratio_max},
       {"torque_ratio_mean", t.torque_ratio_mean},
       {"torque_saturation_fraction", t.saturation_fraction},
       {"falls", t.falls},
       {"first_fall_time_s", t.first_fall_time_s},
       {"instabilities", t.instabilities},
       {"steps", t.steps}});
}

void PutInputMetrics(Metrics* m, const InputCounters& in) {
  Put(m, "",
      {{"frames", in.accepted},
       {"input_frames_accepted", in.accepted},
       {"input_frames_rejected", in.rejected()},
       {"input_hash_mismatch", in.hash_mismatch},
       {"input_joint_count", in.joint_count},
       {"input_non_finite", in.non_finite},
       {"input_bad_quaternion", in.bad_quaternion},
       {"input_out_of_order", in.out_of_order},
       {"input_decode_errors", in.decode_errors},
       {"input_frames_missing", in.missing},
       {"input_frames_late", in.late},
       {"input_buffer_overflow", in.overflow},
       {"input_first_frame", in.first_frame},
       {"input_loss_fraction", in.loss_fraction()}});
}

void PutKinematicMetrics(Metrics* m, const KinematicSummary& k) {
  Put(m, "",
      {{"duration_s", k.duration_s},
       {"max_penetration_m", k.max_penetration_m},
       {"min_body_height_m", Finite(k.min_body_height_m)},
       {"frames_below_floor", k.frames_below_floor},
       {"max_body_speed_mps", k.max_body_speed_mps},
       {"frames_body_too_fast", k.frames_body_too_fast},
       {"min_limit_margin_rad", Finite(k.min_limit_margin_rad)},
       {"frames_outside_limits", k.frames_outside_limits},
       {"max_joint_speed_radps", k.max_joint_speed_radps},
       {"max_joint_speed_ratio", k.max_joint_speed_ratio},
       {"frames_joint_too_fast", k.frames_joint_too_fast},
       {"max_joint_accel_radps2", k.max_joint_accel_radps2},
       {"max_self_penetration_m", k.max_self_penetration_m},
       {"frames_self_collision", k.frames_self_collision},
       {"foot_contact_time_s", k.foot_contact_time_s},
       {"foot_slide_distance_m", k.foot_slide_distance_m},
       {"foot_slide_mean_mps", k.foot_slide_mean_mps},
       {"foot_slide_max_mps", k.foot_slide_max_mps},
       {"max_ik_residual_m", k.max_residual_m}});
}

void PutDynamicsMetrics(Metrics* m, const DynamicsSummary& d) {
  Put(m, "dynamics_",
      {{"frames", d.frames},
       {"supported_frames", d.supported_frames},
       {"flight_frames", d.flight_frames},
       {"force_mean_ratio", d.force_mean_ratio},
       {"force_max_ratio", d.force_max_ratio},
       {"unsupported_force_mean_ratio", d.unsupported_mean_ratio},
       {"unsupported_force_max_ratio", d.unsupported_max_ratio},
       {"unsupported_force_max_time_s", d.unsupported_max_time_s},
       {"zmp_outside_frames", d.zmp_outside_frames},
       {"zmp_outside_fraction", d.zmp_outside_fraction},
       {"zmp_outside_mean_m", d.zmp_outside_mean_m},
       {"zmp_outside_max_m", d.zmp_outside_max_m},
       {"zmp_outside_max_time_s", d.zmp_outside_max_time_s}});
  // Too short a stream to judge a frame (fewer than smoothing_frames + 2): the checks' values
  // are NaN and they fail, as every check without data does.
  if (d.frames == 0) {
    (*m)["dynamics_unsupported_force_mean_ratio"] = kNaN;
    (*m)["dynamics_zmp_outside_fraction"] = kNaN;
  }
}

void PutAssistedMetrics(Metrics* m, const TrackingSummary& a) {
  PutTracking(m, "assisted_", a);
  Put(m, "assisted_",
      {{"force_mean_n", a.assist_force_mean_n},
       {"force_max_n", a.assist_force_max_n},
       {"force_mean_ratio", a.assist_force_mean_ratio},
       {"force_max_ratio", a.assist_force_max_ratio},
       {"torque_mean_nm", a.assist_torque_mean_nm},
       {"torque_max_nm", a.assist_torque_max_nm}});
}

void AddInputChecks(const CheckThresholds& t, Verdict* v) {
  AddCheck(v, "has_frames", "frames", false, 1, "at least one frame was accepted");
  AddCheck(v, "input_valid", "input_frames_rejected", true, 0,
           "no frame rejected (robot hash, joint count, NaN, order) or undecodable");
  AddCheck(v, "input_complete", "input_loss_fraction", true, t.max_input_loss_fraction,
           "missing and late frames, fraction of the expected frames");
}

void AddKinematicChecks(const CheckThresholds& t, Verdict* v) {
  AddCheck(v, "penetration", "max_penetration_m", true, t.max_penetration_m,
           "deepest penetration of a robot body into the ground");
  AddCheck(v, "above_floor", "min_body_height_m", false, t.min_body_height_m,
           "lowest body origin height");
  AddCheck(v, "body_speed", "max_body_speed_mps", true, t.max_body_speed_mps,
           "fastest body origin (finite differences)");
  if (!std::isnan(v->metrics["min_limit_margin_rad"])) {
    AddCheck(v, "joint_limits", "min_limit_margin_rad", false, -t.joint_limit_tolerance_rad,
             "smallest distance to a joint limit (negative: outside the range)");
  }
  AddCheck(v, "joint_speed", "max_joint_speed_ratio", true, 1.0,
           "fastest joint relative to its speed limit");
  AddCheck(v, "joint_accel", "max_joint_accel_radps2", true, t.max_joint_accel_radps2,
           "largest joint acceleration (finite differences)");
  AddCheck(v, "self_collision", "max_self_penetration_m", true, t.max_self_penetration_m,
           "deepest contact between non-adjacent robot bodies");
  AddCheck(v, "foot_sliding", "foot_slide_mean_mps", true, t.max_foot_slide_mps,
           "mean horizontal foot speed while in contact");
}

void AddDynamicsChecks(const CheckThresholds& t, Verdict* v) {
  AddCheck(v, "support_force", "dynamics_unsupported_force_mean_ratio", true,
           t.max_unsupported_force_ratio,
           "mean ground force the motion needs that its contacts cannot give (outside the "
           "friction cone, or any force in flight), fraction of the robot's weight");
  AddCheck(v, "zmp", "dynamics_zmp_outside_fraction", true, t.max_zmp_outside_fraction,
           "fraction of supported frames whose zero-moment point lies outside the support "
           "polygon");
}

// The free and assisted physics replays' metrics and checks, those that exist.
void AddPhysics(const ValidationResult& r, const CheckThresholds& t, Verdict* v) {
  double instabilities = 0;
  if (r.free) {
    PutTracking(&v->metrics, "physics_", *r.free);
    instabilities += static_cast<double>(r.free->instabilities);
    AddCheck(v, "no_fall", "physics_falls", true, t.max_falls, "falls with a free floating base");
    AddCheck(v, "tracking", "physics_joint_rms_mean_rad", true, t.max_tracking_rms_rad,
             "mean RMS joint tracking error, free floating base");
    AddCheck(v, "torque", "physics_torque_saturation_fraction", true,
             t.max_torque_saturation_fraction,
             "fraction of frames with an actuator at its torque limit");
  }
  if (r.assisted) {
    PutAssistedMetrics(&v->metrics, *r.assisted);
    instabilities += static_cast<double>(r.assisted->instabilities);
  }
  if (r.free || r.assisted) {
    v->metrics["physics_instabilities_total"] = instabilities;
    AddCheck(v, "physics_stable", "physics_instabilities_total", true, 0,
             "MuJoCo never reported a diverging state");
  }
  if (r.assisted) {
    AddCheck(v, "assistance", "assisted_force_mean_ratio", true, t.max_assist_force_ratio,
             "mean root support force needed, fraction of the robot's weight");
  }
}

std::string Number(double v) {
  if (std::isnan(v)) return "n/a";
  if (std::abs(v) < 1e-12) return "0";  // rounding noise of "nothing", e.g. 1e-16 m slid
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char text[32];
  const double a = std::abs(v);
  if (a != 0 && (a < 1e-3 || a >= 1e5)) {
    std::snprintf(text, sizeof(text), "%.3g", v);
  } else if (a == std::floor(a) && a < 1e5) {
    std::snprintf(text, sizeof(text), "%.0f", v);
  } else {
    std::snprintf(text, sizeof(text), "%.4g", v);
  }
  return text;
}

nlohmann::json JsonNumber(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

// A metric as report.md prints it, "n/a" if there is none.
std::string MetricText(const Metrics& metrics, const std::string& name) {
  const auto it = metrics.find(name);
  return it == metrics.end() ? std::string("n/a") : Number(it->second);
}

// The title, the robot and the verdict with its counts of passed checks.
void WriteMarkdownVerdict(const ValidationResult& r, const Verdict& v, std::ostream& md) {
  md << "# Sim report: " << (r.stream.empty() ? "(unnamed stream)" : r.stream) << "\n\n";
  md << "Robot `" << r.robot << "` (model hash `" << r.model_hash << "`), " << r.input.accepted
     << " frames at " << Number(r.fps) << " fps, " << MetricText(v.metrics, "duration_s")
     << " s.\n\n";
  if (!r.end_reason.empty()) md << "The stream ended early: " << r.end_reason << ".\n\n";
  md << "**Verdict: " << (v.passed ? "PASS" : "FAIL") << "**";
  size_t judged = 0, passed = 0, advisory_failed = 0;
  for (const CheckResult& c : v.checks) {
    judged += c.advisory ? 0 : 1;
    passed += !c.advisory && c.passed ? 1 : 0;
    advisory_failed += c.advisory && !c.passed ? 1 : 0;
  }
  md << " (" << passed << " of " << judged << " checks passed";
  if (judged < v.checks.size()) {
    md << "; " << v.checks.size() - judged - advisory_failed << " of " << v.checks.size() - judged
       << " advisory checks passed";
  }
  md << ")\n\n";
}

// The table of checks and what each means.
void WriteMarkdownChecks(const Verdict& v, std::ostream& md) {
  md << "| check | metric | value | threshold | result |\n|---|---|---|---|---|\n";
  bool any_advisory = false;
  for (const CheckResult& c : v.checks) {
    md << "| " << c.name << " | `" << c.metric << "` | " << Number(c.value) << " | "
       << (c.at_most ? "≤ " : "≥ ") << Number(c.threshold) << " | "
       << (c.advisory ? (c.passed ? "pass (advisory)" : "fail (advisory)")
                      : (c.passed ? "pass" : "**FAIL**"))
       << " |\n";
    any_advisory = any_advisory || c.advisory;
  }
  md << "\nWhat each check means:\n\n";
  for (const CheckResult& c : v.checks) md << "- `" << c.name << "`: " << c.description << "\n";
  if (any_advisory) {
    md << "\nAdvisory checks are reported but not part of the verdict (`checks.advisory`). The "
          "open-loop physics replay drives position servos with no balance controller, which "
          "falls even on real motion capture; whether the motion's forces are physically "
          "possible is judged by `support_force` and `zmp`.\n";
  }
}

void WriteMarkdownInput(const InputCounters& in, std::ostream& md) {
  md << "\n## Input\n\n";
  md << "accepted " << in.accepted << ", rejected " << in.rejected() << " (hash mismatch "
     << in.hash_mismatch << ", joint count " << in.joint_count << ", NaN/Inf " << in.non_finite
     << ", bad quaternion " << in.bad_quaternion << ", out of order " << in.out_of_order
     << ", undecodable " << in.decode_errors << "), missing " << in.missing << ", late " << in.late
     << ".\n";
}

void WriteMarkdownKinematic(const KinematicSummary& k, const Metrics& metrics, std::ostream& md) {
  const auto metric = [&](const std::string& name) { return MetricText(metrics, name); };
  md << "\n## Kinematic replay\n\n";
  md << "- ground penetration: max " << metric("max_penetration_m") << " m"
     << (k.penetration_body.empty()
             ? ""
             : " (" + k.penetration_body + ", t = " + Number(k.penetration_time_s) + " s)")
     << "\n";
  md << "- lowest body origin: " << metric("min_body_height_m") << " m (" << k.lowest_body
     << "); frames below the floor limit: " << k.frames_below_floor << "\n";
  md << "- fastest body: " << metric("max_body_speed_mps") << " m/s (" << k.fastest_body << ")\n";
  md << "- joint-limit margin: min " << metric("min_limit_margin_rad") << " rad ("
     << k.tightest_joint << "); frames outside limits: " << k.frames_outside_limits << "\n";
  md << "- joint speed: max " << metric("max_joint_speed_radps") << " rad/s (" << k.fastest_joint
     << "), max " << metric("max_joint_speed_ratio") << " of its limit (" << k.speed_ratio_joint
     << ")\n";
  md << "- joint acceleration: max " << metric("max_joint_accel_radps2") << " rad/s² ("
     << k.accel_joint << ")\n";
  md << "- self-collision: max " << metric("max_self_penetration_m") << " m"
     << (k.self_collision_pair.empty() ? "" : " (" + k.self_collision_pair + ")") << "\n";
  md << "- feet: in contact " << metric("foot_contact_time_s") << " s (summed over feet), slid "
     << metric("foot_slide_distance_m") << " m, mean " << metric("foot_slide_mean_mps")
     << " m/s, max " << metric("foot_slide_max_mps") << " m/s\n";
}

void WriteMarkdownDynamics(const DynamicsSettings& ds, const Metrics& metrics, std::ostream& md) {
  const auto metric = [&](const std::string& name) { return MetricText(metrics, name); };
  md << "\n## Dynamic feasibility (the ground reaction the motion needs)\n\n";
  md << "- judged frames: " << metric("dynamics_frames") << " ("
     << metric("dynamics_supported_frames") << " supported, " << metric("dynamics_flight_frames")
     << " in flight); the required wrench is averaged "
     << "over " << ds.smoothing_frames << " frames\n";
  md << "- required ground force: mean " << metric("dynamics_force_mean_ratio") << ", max "
     << metric("dynamics_force_max_ratio") << " of the robot's weight\n";
  md << "- unsupported force (outside the friction cone, mu = " << Number(ds.friction_coefficient)
     << ", or in flight): mean " << metric("dynamics_unsupported_force_mean_ratio") << ", max "
     << metric("dynamics_unsupported_force_max_ratio")
     << " of the weight (t = " << metric("dynamics_unsupported_force_max_time_s") << " s)\n";
  md << "- zero-moment point outside the support polygon by more than " << Number(ds.zmp_margin_m)
     << " m: " << metric("dynamics_zmp_outside_frames") << " frames ("
     << metric("dynamics_zmp_outside_fraction") << " of the supported ones); distance outside mean "
     << metric("dynamics_zmp_outside_mean_m") << " m, max " << metric("dynamics_zmp_outside_max_m")
     << " m (t = " << metric("dynamics_zmp_outside_max_time_s") << " s)\n";
}

void WriteMarkdownFreePhysics(const TrackingSummary& free, const PhysicsSettings& p,
                              const Metrics& metrics, std::ostream& md) {
  const auto metric = [&](const std::string& name) { return MetricText(metrics, name); };
  md << "\n## Physics, free floating base\n\n";
  md << "- falls: " << metric("physics_falls")
     << (free.falls > 0 ? " (first at " + metric("physics_first_fall_time_s") + " s)" : "")
     << "; a fall is the root below " << Number(p.fall_min_root_height_m)
     << " m while the reference root is not, or its up axis more than "
     << Number(p.fall_max_tilt_rad) << " rad from the reference's\n";
  md << "- joint tracking RMS: mean " << metric("physics_joint_rms_mean_rad") << " rad, max "
     << metric("physics_joint_rms_max_rad") << " rad; root error mean "
     << metric("physics_root_error_mean_m") << " m\n";
  md << "- torque use: max " << metric("physics_torque_ratio_max") << " of the limit ("
     << free.torque_joint << "), mean RMS " << metric("physics_torque_ratio_mean")
     << ", saturated in " << metric("physics_torque_saturation_fraction") << " of the frames\n";
}

void WriteMarkdownAssistedPhysics(const Metrics& metrics, std::ostream& md) {
  const auto metric = [&](const std::string& name) { return MetricText(metrics, name); };
  md << "\n## Physics, assisted (root held on the reference by a spring-damper)\n\n";
  md << "- assistance force: mean " << metric("assisted_force_mean_n")
     << " N = " << metric("assisted_force_mean_ratio") << " of the robot's weight, max "
     << metric("assisted_force_max_n") << " N\n";
  md << "- assistance torque: mean " << metric("assisted_torque_mean_nm") << " N·m, max "
     << metric("assisted_torque_max_nm") << " N·m\n";
  md << "- joint tracking RMS: mean " << metric("assisted_joint_rms_mean_rad") << " rad\n";
}

// The contact sheet, plots and video that were written, and the notes about them.
void WriteMarkdownPictures(const ValidationResult& r, const RenderSettings& render,
                           const ReportFiles& files, std::ostream& md) {
  if (!files.contact_sheet.empty() || !files.plots.empty() || !files.video.empty()) {
    md << "\n## Pictures\n\n";
    if (!files.contact_sheet.empty()) {
      const bool physics = render.show_physics && r.simulated_frames;
      md << "The reference motion (grey)"
         << (!physics ? ""
             : render.physics_offset_m > 0
                 ? " and, to its right, the robot simulated with a free floating base (orange)"
                 : " and, overlaid, the robot simulated with a free floating base (orange)")
         << ":\n\n![contact sheet](" << files.contact_sheet << ")\n\n";
    }
    for (const std::string& plot : files.plots) md << "![" << plot << "](" << plot << ")\n\n";
    if (!files.video.empty()) md << "Video: [" << files.video << "](" << files.video << ")\n";
  }
  for (const std::string& note : files.notes) md << "\nNote: " << note << "\n";
}

}  // namespace

Verdict Judge(const ValidationResult& r, const CheckThresholds& t) {
  Verdict v;
  PutInputMetrics(&v.metrics, r.input);
  AddInputChecks(t, &v);
  if (r.input.accepted > 0) {
    PutKinematicMetrics(&v.metrics, r.kinematic);
    AddKinematicChecks(t, &v);
    if (r.dynamics) {
      PutDynamicsMetrics(&v.metrics, *r.dynamics);
      AddDynamicsChecks(t, &v);
    }
    AddPhysics(r, t, &v);
  }
  v.passed = true;
  for (CheckResult& c : v.checks) {
    c.advisory = std::find(t.advisory.begin(), t.advisory.end(), c.name) != t.advisory.end();
    if (!c.advisory) v.passed = v.passed && c.passed;
  }
  return v;
}

msgs::SimReport MakeSimReport(const ValidationResult& result, const Verdict& verdict, bool final,
                              uint64_t seq, int64_t t_wall_ns) {
  msgs::SimReport report;
  report.stream = result.stream;
  report.seq = seq;
  report.t_wall_ns = t_wall_ns;
  report.frames = result.input.accepted;
  report.final = final;
  report.passed = verdict.passed;
  report.metrics = verdict.metrics;
  for (const CheckResult& c : verdict.checks) {
    report.checks[c.name] = c.passed;
    if (!c.metric.empty()) {
      report.rules[c.name] = msgs::CheckRule{c.metric, c.threshold, c.at_most, c.advisory};
    }
  }
  report.end_reason = result.end_reason;
  return report;
}

std::string ReportJson(const ValidationResult& r, const Verdict& v, const SimSettings& settings,
                       const ReportFiles& files) {
  using nlohmann::json;
  json j;
  j["type"] = "kinema_sim_report";
  j["version"] = 1;
  j["robot"] = r.robot;
  j["model_hash"] = r.model_hash;
  j["stream"] = r.stream;
  j["fps"] = r.fps;
  j["end_reason"] = r.end_reason;
  j["passed"] = v.passed;
  json checks = json::array();
  for (const CheckResult& c : v.checks) {
    checks.push_back({{"name", c.name},
                      {"metric", c.metric},
                      {"value", JsonNumber(c.value)},
                      {"threshold", JsonNumber(c.threshold)},
                      {"op", c.at_most ? "<=" : ">="},
                      {"passed", c.passed},
                      {"advisory", c.advisory},
                      {"description", c.description}});
  }
  j["checks"] = checks;
  json metrics = json::object();
  for (const auto& [name, value] : v.metrics) metrics[name] = JsonNumber(value);
  j["metrics"] = metrics;

  const KinematicSummary& k = r.kinematic;
  json details;
  details["penetration_body"] = k.penetration_body;
  details["penetration_time_s"] = JsonNumber(k.penetration_time_s);
  json per_body = json::object();
  for (const auto& [body, depth] : k.body_penetration_m) per_body[body] = depth;
  details["body_penetration_m"] = per_body;
  details["lowest_body"] = k.lowest_body;
  details["fastest_body"] = k.fastest_body;
  details["tightest_joint"] = k.tightest_joint;
  details["tightest_time_s"] = JsonNumber(k.tightest_time_s);
  details["fastest_joint"] = k.fastest_joint;
  details["speed_ratio_joint"] = k.speed_ratio_joint;
  details["accel_joint"] = k.accel_joint;
  details["self_collision_pair"] = k.self_collision_pair;
  details["self_collision_time_s"] = JsonNumber(k.self_collision_time_s);
  const auto tracking = [](const TrackingSummary& t) {
    json fall_times = json::array();
    for (double f : t.fall_times_s) fall_times.push_back(f);
    return json{{"worst_joint", t.worst_joint},
                {"torque_joint", t.torque_joint},
                {"fall_times_s", fall_times},
                {"joints_without_torque_limit", t.joints_without_torque_limit}};
  };
  if (r.free) details["physics"] = tracking(*r.free);
  if (r.assisted) details["assisted"] = tracking(*r.assisted);
  j["details"] = details;

  const PhysicsSettings& p = settings.physics;
  j["settings"] = {{"feet", settings.robot.feet},
                   {"foot_contact_distance_m", settings.kinematic.foot_contact_distance_m},
                   {"fall_min_root_height_m", p.fall_min_root_height_m},
                   {"fall_max_tilt_rad", p.fall_max_tilt_rad},
                   {"reset_after_fall", p.reset_after_fall},
                   {"saturation_ratio", p.saturation_ratio},
                   {"assist_frequency_hz", p.assist_frequency_hz},
                   {"assist_damping_ratio", p.assist_damping_ratio}};
  json out_files = json::object();
  if (!files.contact_sheet.empty()) out_files["contact_sheet"] = files.contact_sheet;
  if (!files.video.empty()) out_files["video"] = files.video;
  out_files["plots"] = files.plots;
  if (!files.notes.empty()) out_files["notes"] = files.notes;
  j["files"] = out_files;
  return j.dump(2) + "\n";
}

std::string ReportMarkdown(const ValidationResult& r, const Verdict& v, const SimSettings& settings,
                           const ReportFiles& files) {
  std::ostringstream md;
  WriteMarkdownVerdict(r, v, md);
  WriteMarkdownChecks(v, md);
  WriteMarkdownInput(r.input, md);
  if (r.input.accepted > 0) {
    WriteMarkdownKinematic(r.kinematic, v.metrics, md);
    if (r.dynamics) WriteMarkdownDynamics(settings.dynamics, v.metrics, md);
    if (r.free) WriteMarkdownFreePhysics(*r.free, settings.physics, v.metrics, md);
    if (r.assisted) WriteMarkdownAssistedPhysics(v.metrics, md);
  }
  WriteMarkdownPictures(r, settings.render, files, md);
  return md.str();
}

}  // namespace kinema::sim
