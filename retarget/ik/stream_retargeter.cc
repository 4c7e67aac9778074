#include "retarget/ik/stream_retargeter.h"

#include <algorithm>
#include <cmath>

namespace kinema::retarget {
namespace {

using Point = Eigen::Vector2d;

double Cross(const Point& o, const Point& a, const Point& b) {
  return (a - o).x() * (b - o).y() - (a - o).y() * (b - o).x();
}

// Convex hull, counter-clockwise (Andrew's monotone chain); fewer than 3 points are returned as
// they are (a point or a segment of support).
std::vector<Point> ConvexHull(std::vector<Point> points) {
  std::sort(points.begin(), points.end(), [](const Point& a, const Point& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  if (points.size() < 3) return points;
  std::vector<Point> hull(2 * points.size());
  size_t k = 0;
  for (const Point& p : points) {
    while (k >= 2 && Cross(hull[k - 2], hull[k - 1], p) <= 0.0) --k;
    hull[k++] = p;
  }
  for (size_t i = points.size() - 1, lower = k + 1; i > 0; --i) {
    while (k >= lower && Cross(hull[k - 2], hull[k - 1], points[i - 1]) <= 0.0) --k;
    hull[k++] = points[i - 1];
  }
  hull.resize(k - 1);
  return hull;
}

// How far `p` lies outside the convex polygon `hull` (counter-clockwise): p minus its nearest
// point of the polygon, zero inside.
Point Outside(const Point& p, const std::vector<Point>& hull) {
  if (hull.size() == 1) return p - hull[0];
  bool inside = hull.size() >= 3;
  Point nearest = hull[0];
  double best = INFINITY;
  for (size_t i = 0; i < hull.size(); ++i) {
    const Point& a = hull[i];
    const Point& b = hull[(i + 1) % hull.size()];
    if (Cross(a, b, p) < 0.0) inside = false;
    const Point ab = b - a;
    const double length2 = ab.squaredNorm();
    const double s = length2 > 0.0 ? std::clamp((p - a).dot(ab) / length2, 0.0, 1.0) : 0.0;
    const Point on = a + s * ab;
    if ((p - on).squaredNorm() < best) {
      best = (p - on).squaredNorm();
      nearest = on;
    }
  }
  return inside ? Point::Zero() : Point(p - nearest);
}

// Second derivative at the middle of three samples of unequal spacing.
Eigen::Vector3d SecondDerivative(const Eigen::Vector3d& x0, double t0, const Eigen::Vector3d& x1,
                                 double t1, const Eigen::Vector3d& x2, double t2) {
  return 2.0 * ((x2 - x1) / (t2 - t1) - (x1 - x0) / (t1 - t0)) / (t2 - t0);
}

}  // namespace

StreamRetargeter::StreamRetargeter(const RetargetModel& model)
    : model_(model), ahead_(model), out_(model) {}

size_t StreamRetargeter::held() const { return samples_.size() - next_; }

void StreamRetargeter::Reset() {
  ahead_.Reset();
  out_.Reset();
  samples_.clear();
  next_ = 0;
}

RetargetResult StreamRetargeter::Push(const msgs::SmplFrame& frame, const Sink& sink) {
  const BalanceConfig& b = model_.mapping().balance;
  if (!b.enabled) {
    done_.result = Retarget(model_, out_, frame, &done_.frame);
    if (done_.result.status != RetargetStatus::kInvalidInput) sink(done_);
    return done_.result;
  }
  const RetargetResult result = Retarget(model_, ahead_, frame, &scratch_);
  if (result.status == RetargetStatus::kInvalidInput) return result;

  Sample sample;
  sample.frame = frame;
  const double fps = std::isfinite(frame.fps) && frame.fps > 0.0f ? frame.fps : 30.0;
  sample.period = 1.0 / fps;
  sample.t = static_cast<double>(frame.frame) / fps;
  if (!samples_.empty() && !(sample.t > samples_.back().t)) {
    sample.t = samples_.back().t + sample.period;  // a repeated or older index: keep time moving
  }
  mj_comPos(&model_.mj(), ahead_.mj.get());  // the solve left its kinematics current
  sample.com = Eigen::Vector3d(ahead_.mj->subtree_com + 3 * model_.robot().root_body_id());
  const double ground = model_.mapping().contact.ground_height;
  for (const FootState& foot : ahead_.feet) {
    for (const Eigen::Vector3d& corner : foot.corners) {
      if (model_.has_feet() && corner.z() < ground + b.contact_height) {
        sample.support[sample.support_count++] = corner.head<2>();
      }
    }
  }
  samples_.push_back(std::move(sample));
  const size_t newest = samples_.size() - 1;
  const size_t reach = static_cast<size_t>(b.acceleration_frames) + 1;
  if (newest >= reach) Judge(newest - reach);
  while (held() > static_cast<size_t>(b.preview_frames)) Emit(sink);
  if (frame.end_of_stream) Flush(sink);
  return result;
}

void StreamRetargeter::Flush(const Sink& sink) {
  for (size_t i = 0; i < samples_.size(); ++i) {
    if (!samples_[i].judged) Judge(i);
  }
  while (held() > 0) Emit(sink);
}

// The ZMP excess of sample i from the samples around it (fewer at the edges of what is known).
void StreamRetargeter::Judge(size_t i) {
  const BalanceConfig& b = model_.mapping().balance;
  Sample& s = samples_[i];
  s.judged = true;
  const int a = b.acceleration_frames;
  const int last = static_cast<int>(samples_.size()) - 2;
  Eigen::Vector3d acceleration = Eigen::Vector3d::Zero();
  int count = 0;
  for (int m = std::max(1, static_cast<int>(i) - a); m <= std::min(last, static_cast<int>(i) + a);
       ++m) {
    const Sample& p = samples_[m - 1];
    const Sample& c = samples_[m];
    const Sample& n = samples_[m + 1];
    acceleration += SecondDerivative(p.com, p.t, c.com, c.t, n.com, n.t);
    ++count;
  }
  const double gravity = -model_.mj().opt.gravity[2];
  const double height = s.com.z() - model_.mapping().contact.ground_height;
  if (count == 0 || !(gravity > 0.0) || !(height > 0.0)) return;
  acceleration /= count;
  s.omega = std::sqrt(gravity / height);
  // In flight (the motion needs less than a tenth of its weight) no ZMP exists to correct.
  if (!(gravity + acceleration.z() > 0.1 * gravity)) return;
  const Point zmp =
      s.com.head<2>() - height / (gravity + acceleration.z()) * acceleration.head<2>();
  // Support: this frame's corners and those of the frames either side (a touchdown falls
  // between two frames).
  std::vector<Point> support;
  for (size_t k = i > 0 ? i - 1 : 0; k <= std::min(i + 1, samples_.size() - 1); ++k) {
    support.insert(support.end(), samples_[k].support.begin(),
                   samples_[k].support.begin() + samples_[k].support_count);
  }
  if (support.empty()) return;
  s.excess = Outside(zmp, ConvexHull(std::move(support)));
}

void StreamRetargeter::Emit(const Sink& sink) {
  const BalanceConfig& b = model_.mapping().balance;
  const Sample& s = samples_[next_];
  Point correction = Point::Zero();
  for (const Sample& other : samples_) {
    if (!other.judged || other.omega <= 0.0) continue;
    correction += 0.5 * other.omega * other.period *
                  std::exp(-other.omega * std::abs(s.t - other.t)) * other.excess;
  }
  Point shift = -b.gain * correction;
  if (shift.norm() > b.max_shift) shift *= b.max_shift / shift.norm();
  out_.body_shift = shift;
  done_.body_shift = shift;
  done_.result = Retarget(model_, out_, s.frame, &done_.frame);
  out_.body_shift.setZero();
  ++next_;
  sink(done_);
  // Keep history_frames of the ready ones, and enough for the next acceleration estimates.
  const size_t keep = static_cast<size_t>(std::max(b.history_frames, b.acceleration_frames + 2));
  while (next_ > keep) {
    samples_.pop_front();
    --next_;
  }
}

}  // namespace kinema::retarget
