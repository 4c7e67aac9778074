#include "retarget/metrics.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <nlohmann/json.hpp>

namespace kinema::retarget {
namespace {

constexpr double kMm = 1000.0;
constexpr double kDeg = 180.0 / M_PI;

bool Pinned(const FootState& foot, int k) {
  return foot.anchored && (k < 2 ? foot.heel_planted : foot.toe_planted);
}

// Adds `value` to the sum and count of a mean, and to the running maximum `max`.
void Accumulate(double value, double* sum, int64_t* count, double* max) {
  *sum += value;
  ++*count;
  *max = std::max(*max, value);
}

// RMS of third differences of each series (samples per second `fps`).
double RmsJerk(const std::vector<std::vector<Eigen::Vector3d>>& series, double fps) {
  double sum = 0.0;
  int64_t n = 0;
  for (const auto& s : series) {
    for (size_t t = 3; t < s.size(); ++t) {
      sum += ((s[t] - 3.0 * s[t - 1] + 3.0 * s[t - 2] - s[t - 3]) * fps * fps * fps).squaredNorm();
      ++n;
    }
  }
  return n > 0 ? std::sqrt(sum / n) : 0.0;
}

}  // namespace

MetricsRecorder::MetricsRecorder(const RetargetModel& model, double fps)
    : model_(model),
      fps_(fps > 0 ? fps : 30.0),
      description_(model.robot().Describe()),
      collision_(MakeData(model.mj())),
      qpos_(model.initial_qpos()) {
  reached_.resize(model.targets().size());
  targets_.resize(model.targets().size());
}

void MetricsRecorder::Add(const RetargetResult& result, const RetargetData& data,
                          const msgs::RobotFrame& frame) {
  if (result.status == RetargetStatus::kInvalidInput) {
    ++m_.rejected_frames;
    return;
  }
  ++m_.frames;
  iteration_sum_ += result.iterations;
  residual_sum_ += result.residual * kMm;
  AddTargetErrors(data);
  AddJointLimitViolations(frame);
  joints_.emplace_back(frame.joint_positions.begin(), frame.joint_positions.end());
  if (model_.has_feet()) AddFootMetrics(data);
  previous_feet_ = data.feet;
  have_previous_ = true;
  AddSelfCollisions(frame);
}

void MetricsRecorder::AddTargetErrors(const RetargetData& data) {
  const std::vector<TargetSpec>& targets = model_.targets();
  for (size_t i = 0; i < targets.size(); ++i) {
    if (targets[i].position_weight > 0.0) {
      const double e = (data.target_positions[i] - data.reached_positions[i]).norm() * kMm;
      const int j = targets[i].smpl_joint;
      const double scaled =
          (data.scaled_positions[j] - data.chain_corrections[j] - data.reached_positions[i])
              .norm() *
          kMm;
      position_sum_ += e;
      scaled_sum_ += scaled;
      ++position_count_;
      m_.position_error_max_mm = std::max(m_.position_error_max_mm, e);
      m_.scaled_error_max_mm = std::max(m_.scaled_error_max_mm, scaled);
      reached_[i].push_back(data.reached_positions[i]);
      targets_[i].push_back(data.target_positions[i]);
    }
    if (targets[i].orientation_weight > 0.0) {
      Accumulate(data.orientation_errors[i] * kDeg, &orientation_sum_, &orientation_count_,
                 &m_.orientation_error_max_deg);
    }
  }
}

void MetricsRecorder::AddJointLimitViolations(const msgs::RobotFrame& frame) {
  for (size_t i = 0; i < frame.joint_positions.size(); ++i) {
    const float q = frame.joint_positions[i];
    if (!(q >= description_.lower_limits[i] && q <= description_.upper_limits[i])) {
      ++m_.joint_limit_violations;
    }
  }
}

// Per sole corner: depth below the ground, height of planted corners, and (from the second
// frame) the slide of held plants; per foot, the sim node's sliding (contact_slide_*).
void MetricsRecorder::AddFootMetrics(const RetargetData& data) {
  const ContactConfig& contact = model_.mapping().contact;
  const double ground = contact.ground_height;
  const double dt = 1.0 / fps_;
  for (int side = 0; side < 2; ++side) {
    const FootState& foot = data.feet[side];
    const FootState& before = previous_feet_[side];
    int lowest = 0;
    for (int k = 0; k < 4; ++k) {
      const double height = foot.corners[k].z() - ground;
      if (height < foot.corners[lowest].z() - ground) lowest = k;
      m_.penetration_max_mm = std::max(m_.penetration_max_mm, -height * kMm);
      if (Pinned(foot, k)) {
        Accumulate(std::max(0.0, height) * kMm, &float_sum_, &float_count_, &m_.float_max_mm);
      }
      if (!have_previous_) continue;
      const double slide = (foot.corners[k] - before.corners[k]).head<2>().norm() * kMm;
      // A held plant (a pivot turns the anchor: its corners' motion counts as slide).
      if (Pinned(foot, k) && Pinned(before, k)) {
        Accumulate(slide, &slide_sum_, &m_.planted_corner_frames, &m_.foot_slide_max_mm);
      }
    }
    const bool in_contact = foot.corners[lowest].z() - ground <= contact.contact_distance;
    const int previous = contact_corner_[side];
    if (in_contact && previous >= 0 && have_previous_) {
      const double slid = (foot.corners[previous] - before.corners[previous]).head<2>().norm();
      contact_slid_m_ += slid;
      contact_time_s_ += dt;
      m_.contact_slide_max_mps = std::max(m_.contact_slide_max_mps, slid / dt);
    }
    contact_corner_[side] = in_contact ? lowest : -1;
  }
}

// Contacts of the published pose between bodies that do not touch in the initial pose.
void MetricsRecorder::AddSelfCollisions(const msgs::RobotFrame& frame) {
  const mjModel& m = model_.mj();
  model_.robot().FrameToQpos(frame, collision_->qpos);
  mj_kinematics(&m, collision_.get());
  mj_collision(&m, collision_.get());
  int contacts = 0;
  for (int i = 0; i < collision_->ncon; ++i) {
    const mjContact& c = collision_->contact[i];
    if (c.dist >= 0 ||
        !model_.self_collision_pairs().Counts(m.geom_bodyid[c.geom1], m.geom_bodyid[c.geom2])) {
      continue;
    }
    ++contacts;
    m_.self_penetration_max_mm = std::max(m_.self_penetration_max_mm, -c.dist * kMm);
  }
  m_.self_collision_contacts += contacts;
  m_.self_collision_frames += contacts > 0 ? 1 : 0;
}

QualityMetrics MetricsRecorder::Result() const {
  QualityMetrics r = m_;
  const auto mean = [](double sum, int64_t n) {
    return n > 0 ? sum / static_cast<double>(n) : 0.0;
  };
  r.position_error_mean_mm = mean(position_sum_, position_count_);
  r.scaled_error_mean_mm = mean(scaled_sum_, position_count_);
  r.orientation_error_mean_deg = mean(orientation_sum_, orientation_count_);
  r.foot_slide_mean_mm = mean(slide_sum_, m_.planted_corner_frames);
  r.contact_slide_mean_mps = contact_time_s_ > 0 ? contact_slid_m_ / contact_time_s_ : 0.0;
  r.float_mean_mm = mean(float_sum_, float_count_);
  r.iterations_mean = mean(iteration_sum_, m_.frames);
  r.residual_mean_mm = mean(residual_sum_, m_.frames);
  const double target_jerk = RmsJerk(targets_, fps_);
  r.jerk_ratio = target_jerk > 0 ? RmsJerk(reached_, fps_) / target_jerk : 0.0;
  double sum = 0.0;
  int64_t n = 0;
  for (size_t t = 3; t < joints_.size(); ++t) {
    for (size_t i = 0; i < joints_[t].size(); ++i) {
      const double j =
          (joints_[t][i] - 3.0 * joints_[t - 1][i] + 3.0 * joints_[t - 2][i] - joints_[t - 3][i]) *
          fps_ * fps_ * fps_;
      sum += j * j;
      ++n;
    }
  }
  r.joint_jerk_rms = n > 0 ? std::sqrt(sum / n) : 0.0;
  return r;
}

namespace {

// One metric as printed: a count, or a value with three decimals.
struct Field {
  Field(const char* name, int64_t count) : name(name), count(count), integer(true) {}
  Field(const char* name, double value) : name(name), value(value), integer(false) {}
  const char* name;
  int64_t count = 0;
  double value = 0.0;
  bool integer;
};

std::vector<Field> Fields(const QualityMetrics& m) {
  return {
      {"frames", m.frames},
      {"rejected_frames", m.rejected_frames},
      {"position_error_mean_mm", m.position_error_mean_mm},
      {"position_error_max_mm", m.position_error_max_mm},
      {"scaled_error_mean_mm", m.scaled_error_mean_mm},
      {"scaled_error_max_mm", m.scaled_error_max_mm},
      {"orientation_error_mean_deg", m.orientation_error_mean_deg},
      {"orientation_error_max_deg", m.orientation_error_max_deg},
      {"joint_limit_violations", m.joint_limit_violations},
      {"planted_corner_frames", m.planted_corner_frames},
      {"foot_slide_mean_mm", m.foot_slide_mean_mm},
      {"foot_slide_max_mm", m.foot_slide_max_mm},
      {"contact_slide_mean_mps", m.contact_slide_mean_mps},
      {"contact_slide_max_mps", m.contact_slide_max_mps},
      {"penetration_max_mm", m.penetration_max_mm},
      {"float_mean_mm", m.float_mean_mm},
      {"float_max_mm", m.float_max_mm},
      {"jerk_ratio", m.jerk_ratio},
      {"joint_jerk_rms", m.joint_jerk_rms},
      {"self_collision_frames", m.self_collision_frames},
      {"self_collision_contacts", m.self_collision_contacts},
      {"self_penetration_max_mm", m.self_penetration_max_mm},
      {"iterations_mean", m.iterations_mean},
      {"residual_mean_mm", m.residual_mean_mm},
  };
}

std::string Format(const Field& f) {
  char text[64];
  if (f.integer) {
    std::snprintf(text, sizeof(text), "%lld", static_cast<long long>(f.count));
  } else {
    std::snprintf(text, sizeof(text), "%.3f", f.value);
  }
  return text;
}

// The field as a JSON number with the table's rounding: a count, or the double nearest to the
// printed three decimals (written in the shortest form that reads back as it: 0.64, 0.0).
// NaN and infinity become null.
nlohmann::ordered_json JsonValue(const Field& f) {
  if (f.integer) return f.count;
  return std::strtod(Format(f).c_str(), nullptr);
}

}  // namespace

std::string MetricsTable(const QualityMetrics& metrics) {
  std::string out;
  for (const Field& f : Fields(metrics)) {
    char line[128];
    std::snprintf(line, sizeof(line), "%-28s %12s\n", f.name, Format(f).c_str());
    out += line;
  }
  return out;
}

std::string MetricsJson(const QualityMetrics& metrics) {
  nlohmann::ordered_json json = nlohmann::ordered_json::object();
  for (const Field& f : Fields(metrics)) json[f.name] = JsonValue(f);
  return json.dump(2);
}

}  // namespace kinema::retarget
