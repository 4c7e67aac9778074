// The calling thread at the background scheduling class (SCHED_IDLE) for the lifetime of the
// object, then back at what it was: for work that must not take CPU time any other thread of the
// machine wants, such as encoding a prompt while streams are generated. Threads it starts
// meanwhile (OpenMP's workers of a parallel region, which keep serving that thread's regions)
// inherit the class for good. A thread at SCHED_IDLE gives up its core at once to any other
// that wakes, which is what keeps OpenMP's barriers in the other threads' loops short.
#pragma once

namespace kinema::model {

class ScopedBackgroundPriority {
 public:
  ScopedBackgroundPriority();
  ~ScopedBackgroundPriority();
  ScopedBackgroundPriority(const ScopedBackgroundPriority&) = delete;
  ScopedBackgroundPriority& operator=(const ScopedBackgroundPriority&) = delete;

  bool lowered() const { return lowered_; }  // false if the system refused

 private:
  int policy_ = 0;
  int priority_ = 0;
  bool lowered_ = false;
};

}  // namespace kinema::model
