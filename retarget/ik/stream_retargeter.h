// One stream's retargeting, with the balance filter when the mapping enables it
// (MappingConfig::balance, retarget/mapping.h).
//
//   Push(frame) ──▶ ahead: Retarget as it is ──▶ centre of mass, support polygon, ZMP excess
//                     │ preview_frames later
//                     ▼
//                  out: Retarget again, body shifted ──▶ ready frames (published)
//
// Without balance a frame is retargeted once and is ready at once. With it, frame k is ready
// when frame k + preview_frames has been pushed (or at the end of the stream, Flush). Its shift
// is the linear inverted pendulum's bounded solution of "move the centre of mass so that the ZMP
// comes back inside the support": the ZMP excess e(t) of the frames around k (how far outside
// the polygon of the sole corners on the ground the ZMP that the motion needs lies) filtered by
// (w / 2) exp(-w |t_k - t|), w = sqrt(g / centre-of-mass height), and applied to the pelvis and
// upper-body targets (RetargetData::body_shift) with the feet where they are.
#pragma once

#include <array>
#include <deque>
#include <functional>

#include "retarget/ik/retarget.h"

namespace kinema::retarget {

struct RetargetedFrame {
  msgs::RobotFrame frame;
  RetargetResult result;
  Eigen::Vector2d body_shift = Eigen::Vector2d::Zero();  // world x y, m (0 without balance)
};

class StreamRetargeter {
 public:
  // `model` must outlive the retargeter.
  explicit StreamRetargeter(const RetargetModel& model);

  // Called with each frame as it becomes ready, in frame order; data() is its workspace then.
  using Sink = std::function<void(const RetargetedFrame&)>;

  // Retargets `frame` and passes the frames that became ready to `sink` (an end-of-stream
  // frame flushes). Returns the outcome for `frame` itself: kInvalidInput means it was rejected
  // (nothing is held and the stream is unchanged).
  RetargetResult Push(const msgs::SmplFrame& frame, const Sink& sink);
  // Makes every held frame ready (a stream that ends or times out).
  void Flush(const Sink& sink);
  // Forgets the stream (held frames included).
  void Reset();

  size_t held() const;  // frames pushed but not yet ready
  // The workspace of the frames made ready (during a Sink call: that frame's state).
  const RetargetData& data() const { return out_; }

 private:
  struct Sample {
    msgs::SmplFrame frame;
    double t = 0.0;                                 // s
    double period = 0.0;                            // s, 1 / the frame's fps
    Eigen::Vector3d com = Eigen::Vector3d::Zero();  // world, m, as retargeted ahead
    std::array<Eigen::Vector2d, 8> support;         // sole corners on the ground, x y
    int support_count = 0;
    bool judged = false;                               // excess computed
    Eigen::Vector2d excess = Eigen::Vector2d::Zero();  // ZMP outside the support, m
    double omega = 0.0;                                // 1/s, pendulum rate
  };
  void Judge(size_t i);
  void Emit(const Sink& sink);

  const RetargetModel& model_;
  RetargetData ahead_, out_;
  msgs::RobotFrame scratch_;
  RetargetedFrame done_;        // reused for every ready frame
  std::deque<Sample> samples_;  // history (already ready), then the held ones
  size_t next_ = 0;             // index in samples_ of the first held frame
};

}  // namespace kinema::retarget
