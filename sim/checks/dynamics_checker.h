// Dynamic feasibility of the reference motion itself, with no controller in the loop: could the
// ground have produced the forces this motion needs?
//
// Per frame, the motion's generalized velocities and accelerations come from central finite
// differences of the frames (MuJoCo's mj_differentiatePos, so the floating base's rotation is
// handled exactly). Newton-Euler over the whole robot (mj_rnePostConstraint with no contacts)
// gives the wrench the world must apply to the floating base for that motion: the required
// ground reaction, force F and moment about the centre of mass. It is averaged over
// dynamics.smoothing_frames frames (the same as smoothing the accelerations, which finite
// differences of 30 fps frames make noisy) and compared with what contacts can give:
//  * support: robot geoms touching the ground (kinematic.foot_contact_distance_m for feet,
//    penetration for any other body) at the judged frame or up to
//    dynamics.contact_tolerance_frames frames from it (contact onsets are threshold crossings
//    of 30 fps frames); their contact points, projected on the floor, span the support polygon
//    (convex hull);
//  * unsupported force: the distance from F to the friction cone (friction coefficient
//    dynamics.friction_coefficient): 0 when the contacts can push it, |F| in flight (nothing
//    supports the body, so it must fall ballistically) or when the motion needs pulling down;
//  * zero-moment point (centre of pressure): the floor point about which the required moment
//    has no horizontal part; a motion the feet can carry keeps it inside the support polygon.
//    Counted as outside when further than dynamics.zmp_margin_m from the polygon.
// The open-loop physics trackers (physics_tracker.h) say whether a position-servo robot without
// a balance controller replays the motion; this says whether any controller could.
//
// Frames are judged with a lag of smoothing_frames / 2 + 1 (the centred window); the first and
// the last that many frames of a stream are not judged. One checker per stream and thread; it
// owns its mjData and workspace; Process allocates nothing.
#pragma once

#include <array>
#include <vector>

#include "retarget/mujoco_model.h"
#include "sim/frame_input.h"
#include "sim/series.h"
#include "sim/sim_robot.h"

namespace kinema::sim {

// One judged frame.
struct DynamicsFrameMetrics {
  double time_s = 0.0;             // the judged frame's time (earlier than the newest frame)
  bool supported = false;          // some robot geom touches the ground (within the tolerance)
  double force_ratio = 0.0;        // |required ground force| / robot weight
  double unsupported_ratio = 0.0;  // distance of the force from the friction cone / weight
  double zmp_outside_m = 0.0;      // zero-moment point distance outside the support polygon
  double zmp[2] = {0.0, 0.0};      // zero-moment point, world x y; NaN unsupported or Fz <= 0
  int support_points = 0;          // ground contact points supporting the frame
};

struct DynamicsSummary {
  uint64_t frames = 0;            // judged frames
  uint64_t supported_frames = 0;  // of which supported
  uint64_t flight_frames = 0;     // of which nothing touched the ground
  double force_mean_ratio = 0.0;  // mean |required force| / weight (1 for standing)
  double force_max_ratio = 0.0;
  double unsupported_mean_ratio = 0.0;  // mean over judged frames
  double unsupported_max_ratio = 0.0;
  double unsupported_max_time_s = 0.0;  // NaN until a frame was judged
  uint64_t zmp_outside_frames = 0;      // supported frames with the ZMP beyond the margin
  double zmp_outside_fraction = 0.0;    // zmp_outside_frames / supported_frames (0 if none)
  double zmp_outside_mean_m = 0.0;      // mean distance outside over supported frames
  double zmp_outside_max_m = 0.0;
  double zmp_outside_max_time_s = 0.0;  // NaN until a supported frame was judged
};

class DynamicsChecker {
 public:
  explicit DynamicsChecker(const SimRobot& robot);
  DynamicsChecker(const DynamicsChecker&) = delete;
  DynamicsChecker& operator=(const DynamicsChecker&) = delete;

  // Takes the next frame (increasing times). Returns true and fills `out` (may be null) when
  // this frame completes the window of an earlier frame, which is then judged.
  bool Process(const FrameSample& sample, DynamicsFrameMetrics* out);

  const DynamicsSummary& summary() const { return summary_; }
  // Channels: unsupported_force_ratio, zmp_outside_m, required_force_ratio.
  const MetricSeries& series() const { return series_; }

 private:
  static constexpr int kMaxPointsPerFrame = 64;
  // What one frame contributes to the windows around it.
  struct FrameTerms {
    double time_s = 0.0;
    double force[3] = {0, 0, 0};   // required ground force, world, N
    double moment[3] = {0, 0, 0};  // required moment about the world origin, N·m
    int points = 0;
    std::array<double, 2 * kMaxPointsPerFrame> point{};  // ground contact points, x y
  };

  void ComputeTerms(const double* q_prev, const double* q, const double* q_next, double t_prev,
                    double t, double t_next, FrameTerms* terms);
  void Judge(DynamicsFrameMetrics* out);
  double OutsideHull(double x, double y);

  const SimRobot& robot_;
  const mjModel& model_;          // robot_.model(): inertia for Newton-Euler
  const mjModel& contact_model_;  // robot_.contact_model(): ground contacts
  retarget::UniqueMjData data_;   // Newton-Euler; never runs collision (no contact forces)
  retarget::UniqueMjData contact_data_;
  double friction_ = 0.7;
  int contact_tolerance_ = 1;  // frames either side whose contacts support the judged one
  double zmp_margin_m_ = 0.02;
  // The last three frames given (for the finite differences).
  std::vector<double> qpos_;  // [3 * nq], ring
  std::array<double, 3> time_{};
  uint64_t given_ = 0;
  // Terms of the last dynamics.smoothing_frames frames with derivatives, ring.
  std::vector<FrameTerms> terms_;
  uint64_t computed_ = 0;
  std::vector<double> qvel_, qacc_, vel_a_, vel_b_;  // [nv] workspace
  std::vector<std::array<double, 2>> points_;        // the window's contact points (reserved)
  std::vector<std::array<double, 2>> hull_;          // their convex hull (reserved)
  DynamicsSummary summary_;
  double unsupported_sum_ = 0.0, force_sum_ = 0.0, zmp_outside_sum_ = 0.0;
  MetricSeries series_;
};

}  // namespace kinema::sim
