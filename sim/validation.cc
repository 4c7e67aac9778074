#include "sim/validation.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <functional>
#include <thread>

namespace kinema::sim {
namespace {

uint64_t StoreStride(const SimSettings& s) {
  return std::max<uint64_t>(1,
                            static_cast<uint64_t>(std::lround(s.robot.fps / s.render.video_fps)));
}

}  // namespace

Validation::Validation(const SimRobot& robot, std::string stream, Mode mode)
    : robot_(robot), stream_(std::move(stream)), mode_(mode), converter_(robot) {
  const SimSettings& s = robot.settings();
  const uint64_t stride = StoreStride(s);
  const size_t capacity = static_cast<size_t>(s.render.max_video_frames);
  qpos_.resize(robot.nq());
  kinematic_ = std::make_unique<KinematicChecker>(robot, stride, capacity);
  if (s.dynamics.enabled) dynamics_ = std::make_unique<DynamicsChecker>(robot);
  if (s.physics.free) {
    free_ = std::make_unique<PhysicsTracker>(robot, TrackingMode::kFree, stride, capacity);
  }
  if (s.physics.assisted) {
    assisted_ = std::make_unique<PhysicsTracker>(robot, TrackingMode::kAssisted, stride, capacity);
  }
}

Validation::~Validation() = default;

std::optional<Rejection> Validation::Add(const msgs::RobotFrame& frame) {
  // Missing: indices nobody sent (a rejected frame arrived, it is counted as rejected only).
  if (!has_seen_ || frame.frame > last_seen_) {
    if (has_seen_) input_.missing += frame.frame - last_seen_ - 1;
    if (!has_seen_) input_.first_frame = frame.frame;
    has_seen_ = true;
    last_seen_ = frame.frame;
  }
  if (std::optional<Rejection> r = converter_.ToQpos(frame, qpos_.data())) {
    input_.Count(*r);
    return r;
  }
  if (has_frame_ && frame.frame <= last_index_) {
    input_.Count(Rejection::kOutOfOrder);
    return Rejection::kOutOfOrder;
  }
  if (!has_frame_) first_index_ = frame.frame;
  const double time_s =
      static_cast<double>(frame.frame - first_index_) / robot_.settings().robot.fps;
  last_index_ = frame.frame;
  return Accept(frame.frame, time_s, frame.residual);
}

std::optional<Rejection> Validation::AddTimed(double time_s, const double* root_position,
                                              const double* root_quaternion, const double* joints,
                                              size_t joint_count, double residual) {
  if (std::optional<Rejection> r =
          converter_.ToQpos(root_position, root_quaternion, joints, joint_count, qpos_.data())) {
    input_.Count(*r);
    return r;
  }
  if (!std::isfinite(time_s)) {
    input_.Count(Rejection::kNonFinite);
    return Rejection::kNonFinite;
  }
  if (has_frame_ && !(time_s - first_time_ > last_time_)) {
    input_.Count(Rejection::kOutOfOrder);
    return Rejection::kOutOfOrder;
  }
  if (!has_frame_) first_time_ = time_s;
  const uint64_t index = has_frame_ ? last_index_ + 1 : 0;
  last_index_ = index;
  return Accept(index, time_s - first_time_, residual);
}

std::optional<Rejection> Validation::Accept(uint64_t index, double time_s, double residual) {
  has_frame_ = true;
  last_time_ = time_s;
  ++input_.accepted;
  if (mode_ == Mode::kDeferred) {
    motion_qpos_.insert(motion_qpos_.end(), qpos_.begin(), qpos_.end());
    motion_time_.push_back(time_s);
    motion_index_.push_back(index);
    motion_residual_.push_back(residual);
  } else {
    FrameSample sample;
    sample.index = index;
    sample.time_s = time_s;
    sample.qpos = qpos_.data();
    sample.residual = residual;
    Feed(sample);
  }
  return std::nullopt;
}

void Validation::Feed(const FrameSample& sample) {
  kinematic_->Process(sample, nullptr);
  if (dynamics_) dynamics_->Process(sample, nullptr);
  if (free_) free_->Process(sample, nullptr);
  if (assisted_) assisted_->Process(sample, nullptr);
}

void Validation::Run(int threads) {
  if (mode_ != Mode::kDeferred) return;
  const size_t n = motion_time_.size();
  const int nq = robot_.nq();
  const auto sample = [&](size_t i) {
    FrameSample s;
    s.index = motion_index_[i];
    s.time_s = motion_time_[i];
    s.qpos = &motion_qpos_[i * nq];
    s.residual = motion_residual_[i];
    return s;
  };
  // The costly stages first, so that with two threads the two physics runs go in parallel and
  // the kinematic and dynamics checks (cheap, one pass each) follow on whichever finishes
  // first.
  std::vector<std::function<void()>> jobs;
  if (free_) {
    jobs.emplace_back([&] {
      for (size_t i = 0; i < n; ++i) free_->Process(sample(i), nullptr);
    });
  }
  if (assisted_) {
    jobs.emplace_back([&] {
      for (size_t i = 0; i < n; ++i) assisted_->Process(sample(i), nullptr);
    });
  }
  jobs.emplace_back([&] {
    for (size_t i = 0; i < n; ++i) kinematic_->Process(sample(i), nullptr);
    if (dynamics_) {
      for (size_t i = 0; i < n; ++i) dynamics_->Process(sample(i), nullptr);
    }
  });
  std::atomic<size_t> next{0};
  const auto worker = [&] {
    for (size_t j = next++; j < jobs.size(); j = next++) jobs[j]();
  };
  const int helpers = std::clamp(threads, 1, static_cast<int>(jobs.size())) - 1;
  std::vector<std::thread> pool;
  for (int t = 0; t < helpers; ++t) pool.emplace_back(worker);
  worker();
  for (std::thread& t : pool) t.join();
  // The frames were consumed; keep nothing twice.
  motion_qpos_.clear();
  motion_qpos_.shrink_to_fit();
  motion_time_.clear();
  motion_index_.clear();
  motion_residual_.clear();
}

ValidationResult Validation::Result() const {
  ValidationResult r;
  r.stream = stream_;
  r.robot = robot_.robot().name();
  r.model_hash = robot_.robot().hash();
  r.fps = robot_.settings().robot.fps;
  r.input = input_;
  r.kinematic = kinematic_->summary();
  r.kinematic_series = kinematic_->series();
  r.reference_frames = kinematic_->reference_frames();
  if (dynamics_) {
    r.dynamics = dynamics_->summary();
    r.dynamics_series = dynamics_->series();
  }
  if (free_) {
    r.free = free_->summary();
    r.free_series = free_->series();
    r.simulated_frames = free_->simulated_frames();
  }
  if (assisted_) {
    r.assisted = assisted_->summary();
    r.assisted_series = assisted_->series();
  }
  return r;
}

}  // namespace kinema::sim
