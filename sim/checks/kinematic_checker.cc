#include "sim/checks/kinematic_checker.h"

#include <cmath>
#include <cstring>
#include <limits>

namespace kinema::sim {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::vector<MetricSeries::Channel> Channels() {
  using P = MetricSeries::Pool;
  return {{"max_penetration_m", P::kMax},      {"min_limit_margin_rad", P::kMin},
          {"max_joint_speed_ratio", P::kMax},  {"foot_slide_speed_mps", P::kMax},
          {"max_self_penetration_m", P::kMax}, {"min_body_height_m", P::kMin}};
}

// Records `value` and the body or joint it belongs to when it is above the record `max` (or
// below `min`); returns whether it did.
bool KeepMax(double value, int id, double* max, int* max_id) {
  if (!(value > *max)) return false;
  *max = value;
  *max_id = id;
  return true;
}

bool KeepMin(double value, int id, double* min, int* min_id) {
  if (!(value < *min)) return false;
  *min = value;
  *min_id = id;
  return true;
}

}  // namespace

KinematicChecker::KinematicChecker(const SimRobot& robot, uint64_t store_stride,
                                   size_t store_capacity)
    : robot_(robot),
      model_(robot.contact_model()),
      data_(retarget::MakeData(robot.contact_model())),
      series_(Channels()),
      store_(robot.nq(), store_stride, store_capacity) {
  previous_xpos_.resize(static_cast<size_t>(model_.nbody) * 3);
  previous_q_.resize(robot.joints().size());
  previous_qd_.resize(robot.joints().size());
  foot_distance_.resize(robot.feet().size());
  previous_contact_.resize(robot.feet().size());
  contact_point_.resize(robot.feet().size());
  previous_point_local_.resize(robot.feet().size());
  previous_point_world_.resize(robot.feet().size());
  body_penetration_.assign(model_.nbody, 0.0);
  summary_.min_limit_margin_rad = kInf;
  summary_.min_body_height_m = kInf;
  summary_.penetration_time_s = kNaN;
  summary_.tightest_time_s = kNaN;
  summary_.self_collision_time_s = kNaN;
}

void KinematicChecker::Process(const FrameSample& sample, KinematicFrameMetrics* out) {
  const mjModel& m = model_;
  mjData* d = data_.get();
  KinematicFrameMetrics f;
  std::memcpy(d->qpos, sample.qpos, sizeof(mjtNum) * m.nq);
  mj_kinematics(&m, d);
  mj_collision(&m, d);
  MeasureContacts(&f);
  const double dt = has_previous_ ? sample.time_s - previous_time_ : 0.0;
  const bool differences = has_previous_ && dt > 0.0;
  MeasureBodies(dt, differences, &f);
  MeasureJoints(sample, dt, differences, &f);
  MeasureFeet(dt, differences, &f);
  RememberFrame(sample, dt, differences);
  Summarize(sample, f);
  store_.Offer(summary_.frames - 1, sample.time_s, sample.qpos);
  if (out != nullptr) *out = f;
}

// Contacts: ground penetration, foot proximity, self-collision.
void KinematicChecker::MeasureContacts(KinematicFrameMetrics* f) {
  const mjModel& m = model_;
  const mjData* d = data_.get();
  for (double& distance : foot_distance_) distance = kInf;
  for (int i = 0; i < d->ncon; ++i) {
    const mjContact& c = d->contact[i];
    const int b1 = m.geom_bodyid[c.geom1], b2 = m.geom_bodyid[c.geom2];
    const bool ground1 = robot_.IsGroundGeom(c.geom1), ground2 = robot_.IsGroundGeom(c.geom2);
    if (ground1 != ground2) {
      const int body = ground1 ? b2 : b1;
      if (!robot_.IsRobotBody(body)) continue;
      const double penetration = -c.dist;
      KeepMax(penetration, body, &f->max_penetration_m, &f->penetration_body);
      if (penetration > body_penetration_[body]) body_penetration_[body] = penetration;
      const int foot = robot_.FootIndex(body);
      if (foot >= 0 && c.dist < foot_distance_[foot]) {
        foot_distance_[foot] = c.dist;
        for (int a = 0; a < 3; ++a) contact_point_[foot][a] = c.pos[a];
      }
    } else if (!ground1 && robot_.IsRobotBody(b1) && robot_.IsRobotBody(b2) &&
               robot_.CountsAsSelfCollision(b1, b2) && -c.dist > f->max_self_penetration_m) {
      f->max_self_penetration_m = -c.dist;
      f->self_body_a = b1;
      f->self_body_b = b2;
    }
  }
}

// Bodies: lowest origin, fastest origin.
void KinematicChecker::MeasureBodies(double dt, bool differences, KinematicFrameMetrics* f) const {
  const mjData* d = data_.get();
  f->min_body_height_m = kInf;
  for (int b : robot_.robot_bodies()) {
    const double* x = d->xpos + 3 * b;
    KeepMin(x[2], b, &f->min_body_height_m, &f->lowest_body);
    if (differences) {
      const double* p = &previous_xpos_[3 * b];
      const double speed = std::sqrt((x[0] - p[0]) * (x[0] - p[0]) + (x[1] - p[1]) * (x[1] - p[1]) +
                                     (x[2] - p[2]) * (x[2] - p[2])) /
                           dt;
      KeepMax(speed, b, &f->max_body_speed_mps, &f->fastest_body);
    }
  }
}

// Joints: limit margins, speeds, accelerations.
void KinematicChecker::MeasureJoints(const FrameSample& sample, double dt, bool differences,
                                     KinematicFrameMetrics* f) {
  const std::vector<SimJoint>& joints = robot_.joints();
  f->min_limit_margin_rad = kInf;
  for (size_t j = 0; j < joints.size(); ++j) {
    const SimJoint& joint = joints[j];
    const int index = static_cast<int>(j);
    const double q = sample.qpos[joint.qpos];
    if (joint.limited) {
      const double margin = std::min(q - joint.lower, joint.upper - q);
      KeepMin(margin, index, &f->min_limit_margin_rad, &f->tightest_joint);
    }
    if (!differences) continue;
    const double qd = (q - previous_q_[j]) / dt;
    const double speed = std::abs(qd);
    KeepMax(speed, index, &f->max_joint_speed_radps, &f->fastest_joint);
    KeepMax(speed / joint.speed_limit, index, &f->max_joint_speed_ratio, &f->speed_ratio_joint);
    if (has_previous_speed_) {
      // Velocities live at interval midpoints: divide by the distance between them.
      const double accel = std::abs(qd - previous_qd_[j]) / (0.5 * (dt + previous_dt_));
      KeepMax(accel, index, &f->max_joint_accel_radps2, &f->accel_joint);
    }
    previous_qd_[j] = qd;
  }
}

// Feet: contact, and sliding of the contact point between two frames in contact.
void KinematicChecker::MeasureFeet(double dt, bool differences, KinematicFrameMetrics* f) {
  const mjData* d = data_.get();
  const double contact_distance = robot_.settings().kinematic.foot_contact_distance_m;
  for (size_t k = 0; k < robot_.feet().size(); ++k) {
    const bool contact = foot_distance_[k] <= contact_distance;
    f->feet_in_contact += contact ? 1 : 0;
    const int b = robot_.feet()[k];
    const mjtNum* x = d->xpos + 3 * b;
    const mjtNum* r = d->xmat + 9 * b;  // foot frame -> world, row-major
    if (contact && previous_contact_[k] && differences) {
      // Where last frame's contact point of the foot (a point of the foot's sole) is now.
      const std::array<double, 3>& p = previous_point_local_[k];
      double now[3];
      for (int a = 0; a < 3; ++a)
        now[a] = x[a] + r[3 * a] * p[0] + r[3 * a + 1] * p[1] + r[3 * a + 2] * p[2];
      const double dx = now[0] - previous_point_world_[k][0];
      const double dy = now[1] - previous_point_world_[k][1];
      const double distance = std::sqrt(dx * dx + dy * dy);
      f->foot_slide_distance_m += distance;
      f->foot_slide_speed_mps = std::max(f->foot_slide_speed_mps, distance / dt);
      summary_.foot_contact_time_s += dt;
    }
    if (contact) {
      const std::array<double, 3>& c = contact_point_[k];
      const double rel[3] = {c[0] - x[0], c[1] - x[1], c[2] - x[2]};
      for (int a = 0; a < 3; ++a) {
        previous_point_local_[k][a] = r[a] * rel[0] + r[3 + a] * rel[1] + r[6 + a] * rel[2];
      }
      previous_point_world_[k] = c;
    }
    previous_contact_[k] = contact;
  }
}

// Keeps this frame for the next differences.
void KinematicChecker::RememberFrame(const FrameSample& sample, double dt, bool differences) {
  const std::vector<SimJoint>& joints = robot_.joints();
  std::memcpy(previous_xpos_.data(), data_->xpos, sizeof(double) * previous_xpos_.size());
  for (size_t j = 0; j < joints.size(); ++j) previous_q_[j] = sample.qpos[joints[j].qpos];
  if (differences) {
    has_previous_speed_ = true;
    previous_dt_ = dt;
  }
  if (!has_previous_) first_time_ = sample.time_s;
  has_previous_ = true;
  previous_time_ = sample.time_s;
}

void KinematicChecker::Summarize(const FrameSample& sample, const KinematicFrameMetrics& f) {
  const CheckThresholds& checks = robot_.settings().checks;
  KinematicSummary& s = summary_;
  ++s.frames;
  s.duration_s = sample.time_s - first_time_;
  if (KeepMax(f.max_penetration_m, f.penetration_body, &s.max_penetration_m,
              &ids_.penetration_body)) {
    s.penetration_time_s = sample.time_s;
  }
  KeepMin(f.min_body_height_m, f.lowest_body, &s.min_body_height_m, &ids_.lowest_body);
  if (f.min_body_height_m < checks.min_body_height_m) ++s.frames_below_floor;
  KeepMax(f.max_body_speed_mps, f.fastest_body, &s.max_body_speed_mps, &ids_.fastest_body);
  if (f.max_body_speed_mps > checks.max_body_speed_mps) ++s.frames_body_too_fast;
  if (f.tightest_joint >= 0 && KeepMin(f.min_limit_margin_rad, f.tightest_joint,
                                       &s.min_limit_margin_rad, &ids_.tightest_joint)) {
    s.tightest_time_s = sample.time_s;
  }
  if (f.min_limit_margin_rad < -checks.joint_limit_tolerance_rad) ++s.frames_outside_limits;
  KeepMax(f.max_joint_speed_radps, f.fastest_joint, &s.max_joint_speed_radps, &ids_.fastest_joint);
  KeepMax(f.max_joint_speed_ratio, f.speed_ratio_joint, &s.max_joint_speed_ratio,
          &ids_.speed_ratio_joint);
  if (f.max_joint_speed_ratio > 1.0) ++s.frames_joint_too_fast;
  KeepMax(f.max_joint_accel_radps2, f.accel_joint, &s.max_joint_accel_radps2, &ids_.accel_joint);
  if (KeepMax(f.max_self_penetration_m, f.self_body_a, &s.max_self_penetration_m, &ids_.self_a)) {
    ids_.self_b = f.self_body_b;
    s.self_collision_time_s = sample.time_s;
  }
  if (f.max_self_penetration_m > checks.max_self_penetration_m) ++s.frames_self_collision;
  s.foot_slide_distance_m += f.foot_slide_distance_m;
  s.foot_slide_max_mps = std::max(s.foot_slide_max_mps, f.foot_slide_speed_mps);
  s.foot_slide_mean_mps =
      s.foot_contact_time_s > 0 ? s.foot_slide_distance_m / s.foot_contact_time_s : 0.0;
  s.max_residual_m = std::max(s.max_residual_m, sample.residual);

  const double values[6] = {
      f.max_penetration_m,      f.tightest_joint >= 0 ? f.min_limit_margin_rad : kNaN,
      f.max_joint_speed_ratio,  f.foot_slide_speed_mps,
      f.max_self_penetration_m, f.min_body_height_m};
  series_.Add(sample.time_s, values);
}

KinematicSummary KinematicChecker::summary() const {
  KinematicSummary s = summary_;
  const auto body = [&](int id) { return id >= 0 ? robot_.BodyName(id) : std::string(); };
  const auto joint = [&](int id) { return id >= 0 ? robot_.joints()[id].name : std::string(); };
  s.penetration_body = body(ids_.penetration_body);
  s.lowest_body = body(ids_.lowest_body);
  s.fastest_body = body(ids_.fastest_body);
  s.tightest_joint = joint(ids_.tightest_joint);
  s.fastest_joint = joint(ids_.fastest_joint);
  s.speed_ratio_joint = joint(ids_.speed_ratio_joint);
  s.accel_joint = joint(ids_.accel_joint);
  if (ids_.self_a >= 0) s.self_collision_pair = body(ids_.self_a) + " / " + body(ids_.self_b);
  for (int b = 0; b < static_cast<int>(body_penetration_.size()); ++b) {
    if (body_penetration_[b] > 0.0)
      s.body_penetration_m.emplace_back(body(b), body_penetration_[b]);
  }
  if (s.frames == 0) {
    s.min_body_height_m = kNaN;
    s.min_limit_margin_rad = kNaN;
  }
  return s;
}

}  // namespace kinema::sim
