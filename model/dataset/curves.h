// Smooth scalar profiles used by the motion generators: easing, cubic Hermite segments and
// C1 keyframe tracks. All are pure functions of time; none allocates after construction.
#pragma once

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

namespace kinema::model::synthesis {

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kGravity = 9.81;  // m/s^2

inline double Clamp01(double x) { return std::clamp(x, 0.0, 1.0); }

// 0 below a, 1 above b, C1 cubic in between (a < b; a > b gives the mirrored ramp).
inline double SmoothStep(double a, double b, double x) {
  const double s = Clamp01((x - a) / (b - a));
  return s * s * (3.0 - 2.0 * s);
}

// Minimum-jerk ramp 0 -> 1 on [0, 1] (zero velocity and acceleration at both ends).
inline double MinJerk(double s) {
  s = Clamp01(s);
  return s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
}

// A bump on [0, 1] that is 0 with zero slope at both ends and peaks at 1 at s = peak.
// Built from s^a (1 - s)^b with a / (a + b) = peak and a + b = 4.
inline double Bump(double s, double peak = 0.5) {
  if (s <= 0.0 || s >= 1.0) return 0.0;
  const double a = 4.0 * std::clamp(peak, 0.3, 0.7);
  const double b = 4.0 - a;
  const double top = std::pow(peak, a) * std::pow(1.0 - peak, b);
  return std::pow(s, a) * std::pow(1.0 - s, b) / top;
}

// Cubic Hermite on s in [0, 1] from p0 (slope m0) to p1 (slope m1); slopes are per unit of s.
inline double Hermite(double p0, double m0, double p1, double m1, double s) {
  const double s2 = s * s, s3 = s2 * s;
  return (2 * s3 - 3 * s2 + 1) * p0 + (s3 - 2 * s2 + s) * m0 + (-2 * s3 + 3 * s2) * p1 +
         (s3 - s2) * m1;
}

// A C1 track through keyframes (t_k, v_k), t strictly increasing. Slopes by Fritsch-Carlson
// (monotone between keys, so no overshoot), zero at the first and last key; constant outside.
class KeyTrack {
 public:
  KeyTrack() = default;
  explicit KeyTrack(std::vector<std::pair<double, double>> keys) : keys_(std::move(keys)) {
    const size_t n = keys_.size();
    slopes_.assign(n, 0.0);
    if (n < 3) return;
    std::vector<double> delta(n - 1);
    for (size_t k = 0; k + 1 < n; ++k) {
      delta[k] = (keys_[k + 1].second - keys_[k].second) / (keys_[k + 1].first - keys_[k].first);
    }
    for (size_t k = 1; k + 1 < n; ++k) {
      if (delta[k - 1] * delta[k] <= 0.0) continue;
      const double h0 = keys_[k].first - keys_[k - 1].first;
      const double h1 = keys_[k + 1].first - keys_[k].first;
      const double w0 = 2 * h1 + h0, w1 = h1 + 2 * h0;
      slopes_[k] = (w0 + w1) / (w0 / delta[k - 1] + w1 / delta[k]);
    }
  }

  bool empty() const { return keys_.empty(); }

  double operator()(double t) const {
    if (keys_.empty()) return 0.0;
    if (t <= keys_.front().first) return keys_.front().second;
    if (t >= keys_.back().first) return keys_.back().second;
    size_t k =
        static_cast<size_t>(std::upper_bound(keys_.begin(), keys_.end(), t,
                                             [](double x, const std::pair<double, double>& key) {
                                               return x < key.first;
                                             }) -
                            keys_.begin() - 1);
    const double h = keys_[k + 1].first - keys_[k].first;
    return Hermite(keys_[k].second, slopes_[k] * h, keys_[k + 1].second, slopes_[k + 1] * h,
                   (t - keys_[k].first) / h);
  }

 private:
  std::vector<std::pair<double, double>> keys_;
  std::vector<double> slopes_;
};

// An envelope 0 -> 1 -> 0: ease in over [t0, t0 + rise], hold, ease out over [t1 - fall, t1].
inline double Envelope(double t, double t0, double rise, double t1, double fall) {
  if (t <= t0 || t >= t1) return 0.0;
  return std::min(MinJerk((t - t0) / rise), MinJerk((t1 - t) / fall));
}

// Wraps an angle to (-pi, pi].
inline double WrapAngle(double a) {
  a = std::fmod(a + kPi, 2.0 * kPi);
  if (a < 0.0) a += 2.0 * kPi;
  return a - kPi;
}

}  // namespace kinema::model::synthesis
