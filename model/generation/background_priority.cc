#include "model/generation/background_priority.h"

#include <sched.h>

namespace kinema::model {

ScopedBackgroundPriority::ScopedBackgroundPriority() {
  sched_param param{};
  policy_ = sched_getscheduler(0);
  if (policy_ < 0 || sched_getparam(0, &param) != 0) return;
  priority_ = param.sched_priority;
  const sched_param idle{};
  lowered_ = sched_setscheduler(0, SCHED_IDLE, &idle) == 0;
}

ScopedBackgroundPriority::~ScopedBackgroundPriority() {
  if (!lowered_) return;
  sched_param param{};
  param.sched_priority = priority_;
  // Leaving SCHED_IDLE for the normal class needs no privilege (Linux >= 2.6.39).
  sched_setscheduler(0, policy_, &param);
}

}  // namespace kinema::model
