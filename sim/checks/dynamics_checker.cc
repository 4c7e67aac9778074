#include "sim/checks/dynamics_checker.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

namespace kinema::sim {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::vector<MetricSeries::Channel> Channels() {
  using P = MetricSeries::Pool;
  return {{"unsupported_force_ratio", P::kMax},
          {"zmp_outside_m", P::kMax},
          {"required_force_ratio", P::kMax}};
}

// Distance from a force to the friction cone {|F_xy| <= mu F_z}: what no contact can supply.
double DistanceToFrictionCone(const double* f, double mu) {
  const double tangential = std::hypot(f[0], f[1]);
  if (tangential <= mu * f[2]) return 0.0;
  if (f[2] <= -mu * tangential) return std::sqrt(tangential * tangential + f[2] * f[2]);
  return (tangential - mu * f[2]) / std::sqrt(1.0 + mu * mu);
}

double Cross(const std::array<double, 2>& o, const std::array<double, 2>& a,
             const std::array<double, 2>& b) {
  return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
}

double SegmentDistance(double x, double y, const std::array<double, 2>& a,
                       const std::array<double, 2>& b) {
  const double dx = b[0] - a[0], dy = b[1] - a[1];
  const double length2 = dx * dx + dy * dy;
  double s = length2 > 0 ? ((x - a[0]) * dx + (y - a[1]) * dy) / length2 : 0.0;
  s = std::clamp(s, 0.0, 1.0);
  return std::hypot(x - a[0] - s * dx, y - a[1] - s * dy);
}

}  // namespace

DynamicsChecker::DynamicsChecker(const SimRobot& robot)
    : robot_(robot),
      model_(robot.model()),
      contact_model_(robot.contact_model()),
      data_(retarget::MakeData(robot.model())),
      contact_data_(retarget::MakeData(robot.contact_model())),
      friction_(robot.settings().dynamics.friction_coefficient),
      contact_tolerance_(robot.settings().dynamics.contact_tolerance_frames),
      zmp_margin_m_(robot.settings().dynamics.zmp_margin_m),
      series_(Channels()) {
  const size_t nq = static_cast<size_t>(model_.nq), nv = static_cast<size_t>(model_.nv);
  qpos_.resize(3 * nq);
  terms_.resize(static_cast<size_t>(robot.settings().dynamics.smoothing_frames));
  qvel_.resize(nv);
  qacc_.resize(nv);
  vel_a_.resize(nv);
  vel_b_.resize(nv);
  const size_t points = static_cast<size_t>(2 * contact_tolerance_ + 1) * kMaxPointsPerFrame;
  points_.reserve(points);
  hull_.reserve(2 * points + 1);
  summary_.unsupported_max_time_s = kNaN;
  summary_.zmp_outside_max_time_s = kNaN;
}

bool DynamicsChecker::Process(const FrameSample& sample, DynamicsFrameMetrics* out) {
  const size_t nq = static_cast<size_t>(model_.nq);
  const size_t slot = given_ % 3;
  std::memcpy(&qpos_[slot * nq], sample.qpos, sizeof(double) * nq);
  time_[slot] = sample.time_s;
  ++given_;
  if (given_ < 3) return false;
  // The middle one of the last three frames now has both neighbours.
  const size_t next = (given_ - 1) % 3, middle = (given_ - 2) % 3, previous = (given_ - 3) % 3;
  ComputeTerms(&qpos_[previous * nq], &qpos_[middle * nq], &qpos_[next * nq], time_[previous],
               time_[middle], time_[next], &terms_[computed_ % terms_.size()]);
  ++computed_;
  if (computed_ < terms_.size()) return false;
  DynamicsFrameMetrics f;
  Judge(&f);
  if (out != nullptr) *out = f;
  return true;
}

void DynamicsChecker::ComputeTerms(const double* q_prev, const double* q, const double* q_next,
                                   double t_prev, double t, double t_next, FrameTerms* terms) {
  const mjModel& m = model_;
  mjData* d = data_.get();
  const double dt_a = t - t_prev, dt_b = t_next - t;
  mj_differentiatePos(&m, vel_a_.data(), dt_a, q_prev, q);
  mj_differentiatePos(&m, vel_b_.data(), dt_b, q, q_next);
  for (int i = 0; i < m.nv; ++i) {
    // The velocity at t, interpolated between the two half-step velocities; the acceleration
    // is their change over the half-steps' distance.
    qvel_[i] = (vel_a_[i] * dt_b + vel_b_[i] * dt_a) / (dt_a + dt_b);
    qacc_[i] = (vel_b_[i] - vel_a_[i]) / (0.5 * (dt_a + dt_b));
  }
  std::memcpy(d->qpos, q, sizeof(double) * m.nq);
  std::memcpy(d->qvel, qvel_.data(), sizeof(double) * m.nv);
  std::memcpy(d->qacc, qacc_.data(), sizeof(double) * m.nv);
  mj_kinematics(&m, d);
  mj_comPos(&m, d);
  mj_comVel(&m, d);
  // With no contacts in this mjData (collision never runs on it), the floating base's
  // interaction wrench with the world is all the motion needs from outside: [moment about
  // the subtree centre of mass, force], world axes, gravity included.
  mj_rnePostConstraint(&m, d);
  const int root = robot_.root_body();
  const double* wrench = d->cfrc_int + 6 * root;
  const double* com = d->subtree_com + 3 * m.body_rootid[root];
  const double* force = wrench + 3;
  terms->time_s = t;
  for (int a = 0; a < 3; ++a) terms->force[a] = force[a];
  // Moment about the world origin = moment about the centre of mass + com x F.
  terms->moment[0] = wrench[0] + com[1] * force[2] - com[2] * force[1];
  terms->moment[1] = wrench[1] + com[2] * force[0] - com[0] * force[2];
  terms->moment[2] = wrench[2] + com[0] * force[1] - com[1] * force[0];

  // Ground contacts of robot geoms at this frame.
  const mjModel& cm = contact_model_;
  mjData* cd = contact_data_.get();
  std::memcpy(cd->qpos, q, sizeof(double) * cm.nq);
  mj_kinematics(&cm, cd);
  mj_collision(&cm, cd);
  terms->points = 0;
  for (int i = 0; i < cd->ncon && terms->points < kMaxPointsPerFrame; ++i) {
    const mjContact& c = cd->contact[i];
    const bool ground1 = robot_.IsGroundGeom(c.geom1), ground2 = robot_.IsGroundGeom(c.geom2);
    if (ground1 == ground2) continue;
    const int body = cm.geom_bodyid[ground1 ? c.geom2 : c.geom1];
    if (!robot_.IsRobotBody(body)) continue;
    terms->point[2 * terms->points] = c.pos[0];
    terms->point[2 * terms->points + 1] = c.pos[1];
    ++terms->points;
  }
}

void DynamicsChecker::Judge(DynamicsFrameMetrics* f) {
  const size_t n = terms_.size();
  // The window's centre: the term computed window/2 before the newest.
  const FrameTerms& centre = terms_[(computed_ - 1 - n / 2) % n];
  double force[3] = {0, 0, 0}, moment[3] = {0, 0, 0};
  for (const FrameTerms& t : terms_) {
    for (int a = 0; a < 3; ++a) {
      force[a] += t.force[a] / static_cast<double>(n);
      moment[a] += t.moment[a] / static_cast<double>(n);
    }
  }
  // Support: the centre frame's contacts and those of contact_tolerance frames either side.
  points_.clear();
  for (int k = -contact_tolerance_; k <= contact_tolerance_; ++k) {
    const FrameTerms& t = terms_[(computed_ - 1 - n / 2 + k) % n];
    for (int p = 0; p < t.points; ++p) points_.push_back({t.point[2 * p], t.point[2 * p + 1]});
  }
  const double weight = robot_.weight();
  f->time_s = centre.time_s;
  f->support_points = static_cast<int>(points_.size());
  f->supported = !points_.empty();
  f->force_ratio =
      std::sqrt(force[0] * force[0] + force[1] * force[1] + force[2] * force[2]) / weight;
  f->unsupported_ratio =
      f->supported ? DistanceToFrictionCone(force, friction_) / weight : f->force_ratio;
  f->zmp_outside_m = 0.0;
  f->zmp[0] = f->zmp[1] = kNaN;
  // The zero-moment point on the floor (z = 0): moment about p = moment about the origin
  // - p x F, whose horizontal part vanishes at p = (-M_y, M_x) / F_z. Without upward force
  // there is none; that frame is already counted in full by the unsupported force.
  if (f->supported && force[2] > 1e-6 * weight) {
    f->zmp[0] = -moment[1] / force[2];
    f->zmp[1] = moment[0] / force[2];
    f->zmp_outside_m = OutsideHull(f->zmp[0], f->zmp[1]);
  }

  DynamicsSummary& s = summary_;
  ++s.frames;
  if (f->supported) {
    ++s.supported_frames;
  } else {
    ++s.flight_frames;
  }
  force_sum_ += f->force_ratio;
  s.force_mean_ratio = force_sum_ / static_cast<double>(s.frames);
  s.force_max_ratio = std::max(s.force_max_ratio, f->force_ratio);
  unsupported_sum_ += f->unsupported_ratio;
  s.unsupported_mean_ratio = unsupported_sum_ / static_cast<double>(s.frames);
  if (std::isnan(s.unsupported_max_time_s) || f->unsupported_ratio > s.unsupported_max_ratio) {
    s.unsupported_max_ratio = f->unsupported_ratio;
    s.unsupported_max_time_s = f->time_s;
  }
  if (f->supported) {
    if (f->zmp_outside_m > zmp_margin_m_) ++s.zmp_outside_frames;
    zmp_outside_sum_ += f->zmp_outside_m;
    const double supported = static_cast<double>(s.supported_frames);
    s.zmp_outside_fraction = static_cast<double>(s.zmp_outside_frames) / supported;
    s.zmp_outside_mean_m = zmp_outside_sum_ / supported;
    if (std::isnan(s.zmp_outside_max_time_s) || f->zmp_outside_m > s.zmp_outside_max_m) {
      s.zmp_outside_max_m = f->zmp_outside_m;
      s.zmp_outside_max_time_s = f->time_s;
    }
  }
  const double values[3] = {f->unsupported_ratio, f->zmp_outside_m, f->force_ratio};
  series_.Add(f->time_s, values);
}

double DynamicsChecker::OutsideHull(double x, double y) {
  // Convex hull of points_ (Andrew's monotone chain), counter-clockwise, in hull_.
  std::sort(points_.begin(), points_.end());
  hull_.clear();
  for (int pass = 0; pass < 2; ++pass) {
    const size_t start = hull_.size();
    for (size_t k = 0; k < points_.size(); ++k) {
      const std::array<double, 2>& p = pass == 0 ? points_[k] : points_[points_.size() - 1 - k];
      while (hull_.size() >= start + 2 && Cross(hull_[hull_.size() - 2], hull_.back(), p) <= 0) {
        hull_.pop_back();
      }
      hull_.push_back(p);
    }
    hull_.pop_back();  // the last point of each chain starts the other
  }
  if (hull_.empty()) hull_.push_back(points_.front());  // all points equal
  bool inside = hull_.size() >= 3;
  double distance = std::numeric_limits<double>::infinity();
  for (size_t k = 0; k < hull_.size(); ++k) {
    const std::array<double, 2>& a = hull_[k];
    const std::array<double, 2>& b = hull_[(k + 1) % hull_.size()];
    if (Cross(a, b, {x, y}) < 0) inside = false;
    distance = std::min(distance, SegmentDistance(x, y, a, b));
  }
  return inside ? 0.0 : distance;
}

}  // namespace kinema::sim
