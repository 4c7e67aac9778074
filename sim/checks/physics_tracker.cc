#include "sim/checks/physics_tracker.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

namespace kinema::sim {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kPi = 3.14159265358979323846;

std::vector<MetricSeries::Channel> Channels() {
  using P = MetricSeries::Pool;
  return {{"joint_rms_error_rad", P::kMax}, {"torque_ratio_max", P::kMax},
          {"root_height_m", P::kMin},       {"reference_root_height_m", P::kMin},
          {"assist_force_ratio", P::kMax},  {"root_position_error_m", P::kMax}};
}

double AngleBetweenUpAxes(const double* up_local, const mjtNum* qa, const mjtNum* qb) {
  mjtNum a[3], b[3], u[3] = {up_local[0], up_local[1], up_local[2]};
  mju_rotVecQuat(a, u, qa);
  mju_rotVecQuat(b, u, qb);
  const double c = std::clamp(a[0] * b[0] + a[1] * b[1] + a[2] * b[2], -1.0, 1.0);
  return std::acos(c);
}

}  // namespace

const char* TrackingModeName(TrackingMode mode) {
  return mode == TrackingMode::kFree ? "free" : "assisted";
}

PhysicsTracker::PhysicsTracker(const SimRobot& robot, TrackingMode mode, uint64_t store_stride,
                               size_t store_capacity)
    : robot_(robot),
      model_(robot.model()),
      mode_(mode),
      data_(retarget::MakeData(robot.model())),
      series_(Channels()),
      store_(robot.nq(), store_stride, store_capacity) {
  previous_.resize(model_.nq);
  target_.resize(model_.nq);
  ref_qvel_.resize(model_.nv);
  summary_.mode = mode;
  summary_.first_fall_time_s = kNaN;
  summary_.fall_times_s.reserve(kMaxFallTimes);
  for (const SimJoint& joint : robot.joints()) {
    if (!std::isfinite(joint.torque_limit)) ++summary_.joints_without_torque_limit;
  }
}

int PhysicsTracker::WarningCount() const {
  const mjData& d = *data_;
  return d.warning[mjWARN_BADQPOS].number + d.warning[mjWARN_BADQVEL].number +
         d.warning[mjWARN_BADQACC].number + d.warning[mjWARN_BADCTRL].number;
}

void PhysicsTracker::Reset(const double* qpos, const double* qvel) {
  mjData* d = data_.get();
  mj_resetData(&model_, d);
  std::memcpy(d->qpos, qpos, sizeof(mjtNum) * model_.nq);
  if (qvel != nullptr) std::memcpy(d->qvel, qvel, sizeof(mjtNum) * model_.nv);
  for (const SimJoint& joint : robot_.joints()) {
    if (joint.drive == JointDrive::kServo) d->ctrl[joint.actuator] = joint.gear * qpos[joint.qpos];
  }
  mj_forward(&model_, d);
  warnings_ = WarningCount();
}

void PhysicsTracker::Step(double step_end_time, TrackingFrameMetrics* f, double* force_sum,
                          double* torque_sum, double* rms_sum) {
  const mjModel& m = model_;
  // The reference at the end of this step.
  const double alpha =
      frame_dt_ > 0 ? std::clamp((step_end_time - previous_time_) / frame_dt_, 0.0, 1.0) : 1.0;
  std::memcpy(target_.data(), previous_.data(), sizeof(double) * m.nq);
  mj_integratePos(&m, target_.data(), ref_qvel_.data(), alpha * frame_dt_);
  DriveJoints();
  if (mode_ == TrackingMode::kAssisted) ApplyAssistWrench(force_sum, torque_sum);
  mj_step(&m, data_.get());
  MeasureTorqueUse(f, rms_sum);
  ++f->steps;
}

void PhysicsTracker::DriveJoints() {
  mjData* d = data_.get();
  for (const SimJoint& joint : robot_.joints()) {
    const double q_ref = target_[joint.qpos];
    if (joint.drive == JointDrive::kServo) {
      d->ctrl[joint.actuator] = joint.gear * q_ref;
      continue;
    }
    double tau = joint.kp * (q_ref - d->qpos[joint.qpos]) +
                 joint.kd * (ref_qvel_[joint.dof] - d->qvel[joint.dof]);
    if (std::isfinite(joint.torque_limit)) {
      tau = std::clamp(tau, -joint.torque_limit, joint.torque_limit);
    }
    if (joint.drive == JointDrive::kMotor) {
      d->ctrl[joint.actuator] = tau / (joint.gain * joint.gear);
    } else {
      d->qfrc_applied[joint.dof] = tau;
    }
  }
}

void PhysicsTracker::ApplyAssistWrench(double* force_sum, double* torque_sum) {
  mjData* d = data_.get();
  const int qa = robot_.root_qpos(), va = robot_.root_dof();
  mjtNum force[3], torque[3], error[3], omega_ref_world[3], omega_ref[3], inverse[4];
  for (int k = 0; k < 3; ++k) {
    force[k] = assist_kp_[k] * (target_[qa + k] - d->qpos[qa + k]) +
               assist_kd_[k] * (ref_qvel_[va + k] - d->qvel[va + k]);
  }
  // Orientation error and reference angular velocity, both in the current root frame.
  mju_subQuat(error, target_.data() + qa + 3, d->qpos + qa + 3);
  mju_rotVecQuat(omega_ref_world, ref_qvel_.data() + va + 3, target_.data() + qa + 3);
  mju_negQuat(inverse, d->qpos + qa + 3);
  mju_rotVecQuat(omega_ref, omega_ref_world, inverse);
  for (int k = 0; k < 3; ++k) {
    torque[k] =
        assist_kp_[3 + k] * error[k] + assist_kd_[3 + k] * (omega_ref[k] - d->qvel[va + 3 + k]);
    d->qfrc_applied[va + k] = force[k];
    d->qfrc_applied[va + 3 + k] = torque[k];
  }
  *force_sum += mju_norm3(force);
  *torque_sum += mju_norm3(torque);
}

// Torque use at the joints with a torque limit after a step.
void PhysicsTracker::MeasureTorqueUse(TrackingFrameMetrics* f, double* rms_sum) const {
  const mjData* d = data_.get();
  double sum2 = 0.0;
  int limited = 0;
  const std::vector<SimJoint>& joints = robot_.joints();
  for (size_t j = 0; j < joints.size(); ++j) {
    const SimJoint& joint = joints[j];
    if (!std::isfinite(joint.torque_limit)) continue;
    const double tau = joint.drive == JointDrive::kApplied
                           ? d->qfrc_applied[joint.dof]
                           : d->actuator_force[joint.actuator] * joint.gear;
    const double ratio = std::abs(tau) / joint.torque_limit;
    sum2 += ratio * ratio;
    ++limited;
    if (ratio > f->torque_ratio_max) {
      f->torque_ratio_max = ratio;
      f->torque_joint = static_cast<int>(j);
    }
  }
  if (limited > 0) *rms_sum += std::sqrt(sum2 / limited);
}

void PhysicsTracker::Process(const FrameSample& sample, TrackingFrameMetrics* out) {
  TrackingFrameMetrics f;
  if (!started_) {
    Start(sample);
  } else {
    SimulateTo(sample, &f);
  }
  std::memcpy(previous_.data(), sample.qpos, sizeof(double) * model_.nq);
  previous_time_ = sample.time_s;
  MeasureErrors(sample, &f);
  DetectFall(sample, &f);
  Summarize(sample, f);
  if (f.fell && robot_.settings().physics.reset_after_fall) {
    Reset(sample.qpos, ref_qvel_.data());
    fallen_ = false;
  }
  if (out != nullptr) *out = f;
}

// The first frame: the robot at rest on it, and in assisted mode the wrench's gains from the
// robot's mass and the whole-body inertia about the root's axes.
void PhysicsTracker::Start(const FrameSample& sample) {
  std::fill(ref_qvel_.begin(), ref_qvel_.end(), 0.0);
  Reset(sample.qpos, nullptr);
  time_ = sample.time_s;
  if (mode_ == TrackingMode::kAssisted) {
    const PhysicsSettings& settings = robot_.settings().physics;
    const double w = 2.0 * kPi * settings.assist_frequency_hz;
    const double zeta = settings.assist_damping_ratio;
    for (int k = 0; k < 6; ++k) {
      const double inertia =
          k < 3 ? robot_.total_mass() : data_->qM[model_.dof_Madr[robot_.root_dof() + k]];
      assist_kp_[k] = inertia * w * w;
      assist_kd_[k] = 2.0 * zeta * inertia * w;
    }
  }
  started_ = true;
}

// Physics steps from the previous frame up to this one, tracking the reference between them.
void PhysicsTracker::SimulateTo(const FrameSample& sample, TrackingFrameMetrics* f) {
  const mjModel& m = model_;
  frame_dt_ = sample.time_s - previous_time_;
  if (frame_dt_ > 0) {
    mj_differentiatePos(&m, ref_qvel_.data(), frame_dt_, previous_.data(), sample.qpos);
  } else {
    std::fill(ref_qvel_.begin(), ref_qvel_.end(), 0.0);
  }
  double force_sum = 0.0, torque_sum = 0.0, rms_sum = 0.0;
  const double h = m.opt.timestep;
  while (time_ + 0.5 * h < sample.time_s) {
    Step(time_ + h, f, &force_sum, &torque_sum, &rms_sum);
    time_ += h;
    if (WarningCount() != warnings_) {
      // MuJoCo found a bad state and reset its data: put the robot back on the reference.
      ++summary_.instabilities;
      Reset(target_.data(), ref_qvel_.data());
    }
  }
  if (f->steps > 0) {
    f->assist_force_n = force_sum / f->steps;
    f->assist_torque_nm = torque_sum / f->steps;
    f->torque_ratio_rms = rms_sum / f->steps;
  }
}

// Errors against the frame itself.
void PhysicsTracker::MeasureErrors(const FrameSample& sample, TrackingFrameMetrics* f) const {
  const mjData* d = data_.get();
  const std::vector<SimJoint>& joints = robot_.joints();
  double sum2 = 0.0;
  for (size_t j = 0; j < joints.size(); ++j) {
    const double e = std::abs(d->qpos[joints[j].qpos] - sample.qpos[joints[j].qpos]);
    sum2 += e * e;
    if (e > f->max_joint_error_rad) {
      f->max_joint_error_rad = e;
      f->worst_joint = static_cast<int>(j);
    }
  }
  f->joint_rms_error_rad = joints.empty() ? 0.0 : std::sqrt(sum2 / joints.size());
  const int qa = robot_.root_qpos();
  const double dx = d->qpos[qa] - sample.qpos[qa], dy = d->qpos[qa + 1] - sample.qpos[qa + 1],
               dz = d->qpos[qa + 2] - sample.qpos[qa + 2];
  f->root_position_error_m = std::sqrt(dx * dx + dy * dy + dz * dz);
  f->root_height_m = d->qpos[qa + 2];
  f->reference_root_height_m = sample.qpos[qa + 2];
  f->tilt_error_rad =
      AngleBetweenUpAxes(robot_.root_up_local(), d->qpos + qa + 3, sample.qpos + qa + 3);
  f->saturated = f->torque_ratio_max >= robot_.settings().physics.saturation_ratio;
}

// A fall: the root low while the reference's is not, or tilted too far; counted once per fall.
void PhysicsTracker::DetectFall(const FrameSample& sample, TrackingFrameMetrics* f) {
  const PhysicsSettings& settings = robot_.settings().physics;
  const bool low = f->root_height_m < settings.fall_min_root_height_m &&
                   f->reference_root_height_m >= settings.fall_min_root_height_m;
  const bool down = low || f->tilt_error_rad > settings.fall_max_tilt_rad;
  if (down && !fallen_) {
    f->fell = true;
    ++summary_.falls;
    if (summary_.falls == 1) summary_.first_fall_time_s = sample.time_s;
    if (summary_.fall_times_s.size() < kMaxFallTimes)
      summary_.fall_times_s.push_back(sample.time_s);
  }
  fallen_ = down;
}

// Summary and history (the picture shows the state before any reset).
void PhysicsTracker::Summarize(const FrameSample& sample, const TrackingFrameMetrics& f) {
  TrackingSummary& s = summary_;
  ++s.frames;
  s.steps += static_cast<uint64_t>(f.steps);
  rms_sum_ += f.joint_rms_error_rad;
  root_error_sum_ += f.root_position_error_m;
  torque_rms_sum_ += f.torque_ratio_rms;
  force_sum_ += f.assist_force_n;
  torque_sum_ += f.assist_torque_nm;
  s.joint_rms_max_rad = std::max(s.joint_rms_max_rad, f.joint_rms_error_rad);
  if (f.max_joint_error_rad > s.max_joint_error_rad) {
    s.max_joint_error_rad = f.max_joint_error_rad;
    worst_joint_ = f.worst_joint;
  }
  s.root_position_error_max_m = std::max(s.root_position_error_max_m, f.root_position_error_m);
  if (f.torque_ratio_max > s.torque_ratio_max) {
    s.torque_ratio_max = f.torque_ratio_max;
    torque_joint_ = f.torque_joint;
  }
  if (f.saturated) ++s.saturated_frames;
  s.assist_force_max_n = std::max(s.assist_force_max_n, f.assist_force_n);
  s.assist_torque_max_nm = std::max(s.assist_torque_max_nm, f.assist_torque_nm);
  const double weight = robot_.weight() > 0 ? robot_.weight() : 1.0;
  const double values[6] = {f.joint_rms_error_rad,     f.torque_ratio_max,
                            f.root_height_m,           f.reference_root_height_m,
                            f.assist_force_n / weight, f.root_position_error_m};
  series_.Add(sample.time_s, values);
  store_.Offer(s.frames - 1, sample.time_s, data_->qpos);
}

TrackingSummary PhysicsTracker::summary() const {
  TrackingSummary s = summary_;
  if (s.frames > 0) {
    const double n = static_cast<double>(s.frames);
    s.joint_rms_mean_rad = rms_sum_ / n;
    s.root_position_error_mean_m = root_error_sum_ / n;
    s.torque_ratio_mean = torque_rms_sum_ / n;
    s.saturation_fraction = s.saturated_frames / n;
    s.assist_force_mean_n = force_sum_ / n;
    s.assist_torque_mean_nm = torque_sum_ / n;
  }
  const double weight = robot_.weight() > 0 ? robot_.weight() : 1.0;
  s.assist_force_mean_ratio = s.assist_force_mean_n / weight;
  s.assist_force_max_ratio = s.assist_force_max_n / weight;
  if (worst_joint_ >= 0) s.worst_joint = robot_.joints()[worst_joint_].name;
  if (torque_joint_ >= 0) s.torque_joint = robot_.joints()[torque_joint_].name;
  return s;
}

}  // namespace kinema::sim
